//! What robustness costs: the robust primitive paths against the naive f32 forms they replace
//! (docs/robustness.md quotes the ratios). Same inputs for both, generated once.

#[path = "../crates/geometry/src/test_support/naive.rs"]
mod naive;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use illum_geometry::{Sphere, Triangle};
use illum_math::spawn::spawn_ray;
use illum_math::{Ray, Vec3A};
use std::hint::black_box;

const N: usize = 4096;

struct Lcg(u64);
impl Lcg {
    fn f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3A {
        loop {
            let v = Vec3A::new(
                self.f32() * 2.0 - 1.0,
                self.f32() * 2.0 - 1.0,
                self.f32() * 2.0 - 1.0,
            );
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn rays_at(target: Vec3A, spread: f32, rng: &mut Lcg) -> Vec<Ray> {
    (0..N)
        .map(|_| {
            let o = target + rng.unit() * 10.0;
            Ray::new(o, target + rng.unit() * spread - o).unwrap()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = Lcg(42);
    let mut g = c.benchmark_group("primitives");
    g.throughput(Throughput::Elements(N as u64));

    let sphere = Sphere::new(Vec3A::new(0.3, -0.2, 0.1), 1.0).unwrap();
    let rays = rays_at(sphere.center, 1.2, &mut rng);
    g.bench_function(BenchmarkId::new("sphere", "robust"), |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| sphere.intersect(black_box(r), f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function(BenchmarkId::new("sphere", "naive"), |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| {
                    naive::sphere_hit(
                        black_box(r.origin),
                        r.dir,
                        sphere.center,
                        sphere.radius,
                        0.0,
                    )
                    .is_some()
                })
                .count()
        })
    });

    let tri = Triangle::new(
        Vec3A::new(-1.0, -1.0, 0.0),
        Vec3A::new(1.0, -1.0, 0.2),
        Vec3A::new(0.0, 1.0, -0.1),
    )
    .unwrap();
    let rays = rays_at(Vec3A::ZERO, 1.0, &mut rng);
    g.bench_function(BenchmarkId::new("triangle", "watertight"), |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| tri.intersect(black_box(r), f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function(BenchmarkId::new("triangle", "moller_trumbore"), |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| {
                    naive::moller_trumbore(
                        black_box(r.origin),
                        r.dir,
                        tri.p0,
                        tri.p1,
                        tri.p2,
                        0.0,
                        f32::INFINITY,
                    )
                    .is_some()
                })
                .count()
        })
    });

    let points: Vec<(Vec3A, Vec3A, Vec3A, Vec3A)> = (0..N)
        .map(|_| {
            let n = rng.unit();
            let p = rng.unit() * 100.0;
            (
                p,
                illum_math::float::gamma(5) * p.abs(),
                n,
                (n + rng.unit()).normalize(),
            )
        })
        .collect();
    g.bench_function(BenchmarkId::new("spawn", "error_bound"), |b| {
        b.iter(|| {
            points
                .iter()
                .map(|&(p, e, n, w)| spawn_ray(black_box(p), e, n, w).map_or(0.0, |r| r.origin.x))
                .sum::<f32>()
        })
    });
    g.bench_function(BenchmarkId::new("spawn", "fixed_epsilon"), |b| {
        b.iter(|| {
            points
                .iter()
                .map(|&(p, _, n, w)| {
                    Ray::new(naive::spawn_fixed(black_box(p), n, w), w).map_or(0.0, |r| r.origin.x)
                })
                .sum::<f32>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
