//! The accelerator on a ≥ 1M-triangle mesh, on 2 threads (the CI machine's core count):
//! - `build/{fast,medium,slow}`: `Accel::build_with` (expansion, deduplication, boxes, PLOC,
//!   reinsertion, CWBVH conversion, reordering) — the whole cost a render pays;
//! - `{primary,random,shadow}/…`: rays per second (criterion throughput) of illum's query path
//!   (`Accel::closest_hit` with its full `SurfaceHit`, `Accel::occluded`) next to the raw obvhs
//!   traversal of the *same rays on the same tree* ([`RawTraversal`]): obvhs's own ray
//!   (`Ray::new`), `ray_traverse` / `ray_traverse_miss`, and a closure that only runs
//!   obvhs's `Triangle::intersect` (Möller–Trumbore) on a contiguous leaf-order array (`raw`),
//!   or illum's watertight test on the same array (`raw_watertight`). Raw = traversal alone: no
//!   scene-box clip, no ray frame, no tie ordering, no hit record.
//! - `quality/{fast,medium,slow}/primary|random`: closest-hit throughput of each preset's tree,
//!   which with the build time decides the default quality.
//!
//! The mesh is a (2,3) torus knot tube (as `scripts/gen-knot`) with 2500 × 200 quads =
//! 1,000,000 triangles, generated in memory (nothing large is committed). Rays are split into
//! chunks of 256 over a 2-thread rayon pool. Set `ILLUM_BENCH_TRIS` (a multiple of 400) to
//! change the triangle count.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
mod common;

use illum_geometry::{Accel, BuildSettings, BvhQuality, Primitive, Shape};
use illum_math::{Ray, Vec3A};
use rayon::prelude::*;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

const CHUNK: usize = 256;

/// xorshift64*: deterministic rays without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
    }
}

struct Rays {
    rays: Vec<Ray>,
    t_max: Vec<f32>,
}

/// 512 × 384 pinhole rays from (0, 1.2, 4) at the knot: coherent.
fn primary() -> Rays {
    let (w, h) = (512, 384);
    let eye = Vec3A::new(0.0, 1.2, 4.0);
    let fwd = (Vec3A::ZERO - eye).normalize();
    let right = fwd.cross(Vec3A::Y).normalize();
    let up = right.cross(fwd);
    let mut rays = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let sx = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
            let sy = 1.0 - (y as f32 + 0.5) / h as f32 * 2.0;
            let d = fwd + right * (sx * 0.45) + up * (sy * 0.45 * 0.75);
            rays.push(Ray::new(eye, d).unwrap());
        }
    }
    let n = rays.len();
    Rays {
        rays,
        t_max: vec![f32::INFINITY; n],
    }
}

/// Random origins in the knot's box, random directions: incoherent.
fn random(n: usize) -> Rays {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let rays = (0..n)
        .map(|_| {
            let o = Vec3A::new(
                rng.next() * 3.4 - 1.7,
                rng.next() * 1.4 - 0.7,
                rng.next() * 3.4 - 1.7,
            );
            loop {
                let d = Vec3A::new(rng.next(), rng.next(), rng.next()) * 2.0 - 1.0;
                if d.length_squared() <= 1.0 && d.length_squared() > 1e-4 {
                    break Ray::new(o, d).unwrap();
                }
            }
        })
        .collect();
    Rays {
        rays,
        t_max: vec![f32::INFINITY; n],
    }
}

/// From each primary hit (offset 1e-3 along the normal to the light's side) to a point light.
fn shadow(accel: &Accel, prim: &Rays) -> Rays {
    let light = Vec3A::new(3.0, 5.0, 4.0);
    let (mut rays, mut t_max) = (Vec::new(), Vec::new());
    for r in &prim.rays {
        if let Some(h) = accel.closest_hit(r, f32::INFINITY) {
            let n = if h.geom_normal.dot(light - h.point) > 0.0 {
                h.geom_normal
            } else {
                -h.geom_normal
            };
            let o = h.point + n * 1e-3;
            let to = light - o;
            rays.push(Ray::new(o, to).unwrap());
            t_max.push(to.length() * (1.0 - 1e-4));
        }
    }
    Rays { rays, t_max }
}

fn par_count(rays: &Rays, f: impl Fn(&Ray, f32) -> bool + Sync) -> usize {
    rays.rays
        .par_chunks(CHUNK)
        .zip(rays.t_max.par_chunks(CHUNK))
        .map(|(rs, ts)| rs.iter().zip(ts).filter(|(r, t)| f(r, **t)).count())
        .sum()
}

fn bench(c: &mut Criterion) {
    let (seg, sides) = common::knot_size();
    let mesh = Arc::new(common::knot(seg, sides, false));
    let prims = vec![Primitive {
        shape: Shape::Mesh(mesh.clone()),
        material: 0,
    }];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let build = |q| {
        pool.install(|| {
            Accel::build_with(
                &prims,
                BuildSettings {
                    quality: q,
                    ..Default::default()
                },
            )
        })
    };

    let qualities = [BvhQuality::Fast, BvhQuality::Medium, BvhQuality::Slow];
    let mut g = c.benchmark_group("build");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(mesh.len() as u64));
    for q in qualities {
        g.bench_function(BenchmarkId::new(q.name(), mesh.len()), |b| {
            b.iter(|| black_box(build(q)))
        });
    }
    g.finish();

    let primary = primary();
    let random = random(1 << 17);
    let accels: Vec<(BvhQuality, Accel)> = qualities.iter().map(|&q| (q, build(q))).collect();
    for (q, a) in &accels {
        let s = a.stats();
        eprintln!(
            "{}: {} nodes, depth {}, {:?}, built in {:.3} s",
            q.name(),
            s.node_count,
            s.tree_depth,
            s.layout,
            s.build_seconds
        );
    }

    let mut g = c.benchmark_group("quality");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (q, accel) in &accels {
        for (name, rays) in [("primary", &primary), ("random", &random)] {
            g.throughput(Throughput::Elements(rays.rays.len() as u64));
            g.bench_function(BenchmarkId::new(q.name(), name), |b| {
                b.iter(|| {
                    pool.install(|| par_count(rays, |r, t| accel.closest_hit(r, t).is_some()))
                })
            });
        }
    }
    g.finish();

    let accel = &accels[1].1;
    let raw = accel.raw_traversal();
    let shadow = shadow(accel, &primary);
    // Sanity: the raw ceiling and the query path see the same hits (up to Möller–Trumbore's
    // cracks, which are rare on rays not aimed at edges).
    for (name, rays) in [("primary", &primary), ("random", &random)] {
        let ours = pool.install(|| par_count(rays, |r, t| accel.closest_hit(r, t).is_some()));
        let theirs =
            pool.install(|| par_count(rays, |r, t| raw.closest(r.origin, r.dir, t).is_finite()));
        eprintln!(
            "{name}: {} rays, {ours} hits (illum), {theirs} (raw obvhs)",
            rays.rays.len()
        );
    }
    let ours = pool.install(|| par_count(&shadow, |r, t| accel.occluded(r, t)));
    let theirs = pool.install(|| par_count(&shadow, |r, t| raw.occluded(r.origin, r.dir, t)));
    eprintln!(
        "shadow: {} rays, {ours} occluded (illum), {theirs} (raw obvhs)",
        shadow.rays.len()
    );

    for (name, rays) in [("primary", &primary), ("random", &random)] {
        let mut g = c.benchmark_group(name);
        g.sample_size(20)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        g.throughput(Throughput::Elements(rays.rays.len() as u64));
        g.bench_function("illum_closest_hit", |b| {
            b.iter(|| pool.install(|| par_count(rays, |r, t| accel.closest_hit(r, t).is_some())))
        });
        g.bench_function("raw_obvhs", |b| {
            b.iter(|| {
                pool.install(|| par_count(rays, |r, t| raw.closest(r.origin, r.dir, t).is_finite()))
            })
        });
        g.bench_function("raw_watertight", |b| {
            b.iter(|| {
                pool.install(|| {
                    par_count(rays, |r, t| {
                        raw.closest_watertight(r.origin, r.dir, t).is_finite()
                    })
                })
            })
        });
        g.finish();
    }
    let mut g = c.benchmark_group("shadow");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(shadow.rays.len() as u64));
    g.bench_function("illum_occluded", |b| {
        b.iter(|| pool.install(|| par_count(&shadow, |r, t| accel.occluded(r, t))))
    });
    g.bench_function("raw_obvhs", |b| {
        b.iter(|| pool.install(|| par_count(&shadow, |r, t| raw.occluded(r.origin, r.dir, t))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
