"""Where scripts/compare-mitsuba and scripts/bench-peers find a Python that imports Mitsuba 3.

A venv in ${XDG_CACHE_HOME:-~/.cache}/illum/mitsuba-venv (or the directory given), made with
`python3 -m venv` and `pip install mitsuba==3.9.1 numpy` the first time it is needed. The
scalar_rgb variant needs nothing else; the llvm_* variants need LLVM 19 as well (Debian:
`apt-get install libllvm19`): Debian's LLVM 15 is found first otherwise and aborts in Dr.Jit's
kernels, so `llvm19_library()` names the library for DRJIT_LIBLLVM_PATH.
"""
import glob, os, subprocess, sys

MITSUBA_VERSION = "3.9.1"


def default_venv():
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return os.path.join(cache, "illum", "mitsuba-venv")


def python_with_mitsuba(venv, install=True):
    """The venv's interpreter, after creating the venv and installing Mitsuba when needed."""
    py = os.path.join(venv, "bin", "python")
    if not os.path.exists(py):
        if not install:
            sys.exit(f"no venv in {venv} (python3 -m venv {venv} && "
                     f"{venv}/bin/pip install mitsuba=={MITSUBA_VERSION} numpy)")
        print(f"creating {venv} with mitsuba=={MITSUBA_VERSION} and numpy", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    if subprocess.run([py, "-c", "import mitsuba, numpy"], capture_output=True).returncode != 0:
        if not install:
            sys.exit(f"{py} cannot import mitsuba and numpy")
        subprocess.run([py, "-m", "pip", "install", "--quiet", f"mitsuba=={MITSUBA_VERSION}", "numpy"],
                       check=True)
    return py


def llvm19_library():
    """The LLVM 19 shared library Dr.Jit's llvm_* variants need, or None."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for pattern in ("/usr/lib/llvm-19/lib/libLLVM*.so*", "/usr/lib/*/libLLVM-19*.so*",
                    "/usr/lib/*/libLLVM.so.19*"):
        found = sorted(glob.glob(pattern))
        if found:
            return found[0]
    return None
