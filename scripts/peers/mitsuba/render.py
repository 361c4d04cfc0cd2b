#!/usr/bin/env python3
"""Render a Mitsuba 3 scene from Python with a fixed thread count and report the render times.

    PYTHON render.py SCENE.xml [--variant scalar_rgb] [--threads 2] [--spp 16] [--repeat 1]
                     [-D key=value ...] [--out IMAGE.exr]

PYTHON is an interpreter that imports mitsuba (scripts/compare-mitsuba and scripts/bench-peers
make a venv for it). Prints one JSON object: the variant, the Mitsuba version, the thread
count, import and load seconds and `render_seconds`, one per render (mi.render followed by
dr.eval and dr.sync_thread, so the image is complete). With --repeat N the scene is rendered
N times in this process, seeds 0..N-1; the first render of an llvm_* variant also traces and
compiles its kernel (or loads it from Dr.Jit's on-disk cache), so callers time from the second.

Driven from Python rather than the `mitsuba` executable: on the 3.9.1 wheel that executable
hangs after rendering with one or two render threads, while writing the image.
"""
import argparse, json, time

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("--variant", default="scalar_rgb")
ap.add_argument("--threads", type=int, default=2, help="Dr.Jit worker threads")
ap.add_argument("--spp", type=int, default=1)
ap.add_argument("--repeat", type=int, default=1)
ap.add_argument("-D", action="append", default=[], metavar="KEY=VALUE", help="scene parameter")
ap.add_argument("--out", help="write the last render (.exr linear, .png sRGB)")
a = ap.parse_args()

t0 = time.perf_counter()
import drjit as dr
import mitsuba as mi

mi.set_variant(a.variant)
# The render work runs on Dr.Jit's pool; the calling thread only waits for it, so a pool of N
# keeps N cores busy (Mitsuba's log then reports N + 1 threads).
dr.set_thread_count(a.threads)
params = {"spp": str(a.spp)}
for kv in a.D:
    k, v = kv.split("=", 1)
    params[k] = v
t1 = time.perf_counter()
scene = mi.load_file(a.scene, **params)
t2 = time.perf_counter()
renders = []
img = None
for seed in range(a.repeat):
    t3 = time.perf_counter()
    img = mi.render(scene, spp=a.spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    renders.append(time.perf_counter() - t3)
if a.out:
    bmp = mi.Bitmap(img)
    if a.out.endswith(".png"):
        bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
    # On the 3.9.1 wheel writing a file waits forever when the pool has a single thread.
    dr.set_thread_count(max(a.threads, 2))
    bmp.write(a.out)
print(json.dumps({"variant": a.variant, "mitsuba": mi.__version__, "threads": a.threads,
                  "spp": a.spp, "params": params, "import_seconds": t1 - t0,
                  "load_seconds": t2 - t1, "render_seconds": renders}))
