//! Test support shared by the crate's unit tests: deterministic random streams, the icosphere
//! meshes, f64 references, and the naive f32 forms the robust code replaces (`naive.rs`, also
//! read by `benches/robust_vs_naive.rs`).

pub(crate) mod naive;

use glam::DVec3;
use illum_math::{Ray, Vec3A};
use proptest::test_runner::{Config, RngSeed};
use std::collections::HashMap;

/// A deterministic stream of random numbers: each generator supplies `next_u64`, and every
/// derived draw is made from it the same way.
pub(crate) trait Stream {
    fn next_u64(&mut self) -> u64;

    /// Uniform in [0, 1).
    fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f32()
    }

    /// A uniform unit direction (rejection sampling in the unit ball).
    fn unit(&mut self) -> Vec3A {
        loop {
            let v = Vec3A::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }

    /// A unit direction in the hemisphere around `n`.
    fn hemisphere(&mut self, n: Vec3A) -> Vec3A {
        let d = self.unit();
        if d.dot(n) < 0.0 { -d } else { d }
    }
}

/// xorshift64* (Vigna 2016): cheap enough for a million rays.
pub(crate) struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
}

impl Stream for Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

/// SplitMix64, the stream of the hard-case tests (docs/robustness.md): the sample sets, and so
/// the figures the document quotes, are the same on every run.
pub(crate) struct SplitMix(pub u64);

impl Stream for SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// proptest with a fixed seed and no failure file: the same cases on every run.
pub(crate) fn proptest_config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x1ee7),
        failure_persistence: None,
        ..Config::default()
    }
}

pub(crate) fn d64(v: Vec3A) -> DVec3 {
    v.as_dvec3()
}

/// f64 roots `(t0, t1)` of the same f32 ray and sphere, and the ray's distance from the centre.
pub(crate) fn sphere_ref(ray: &Ray, center: Vec3A, radius: f32) -> Option<(f64, f64, f64)> {
    let (o, d, c, r) = (
        d64(ray.origin),
        d64(ray.dir),
        d64(center),
        f64::from(radius),
    );
    let f = o - c;
    let a = d.dot(d);
    let b = f.dot(d);
    let perp = (f - d * (b / a)).length();
    let disc = b * b - a * (f.dot(f) - r * r);
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    Some(((-b - sq) / a, (-b + sq) / a, perp))
}

/// Icosahedron subdivided `level` times, midpoints projected to the sphere, vertices shared by
/// index (so shared edges use bit-identical vertex values). Returns the vertices, the faces and
/// the unit directions of the vertices from the centre (radial vertex normals).
pub(crate) fn icosphere(
    level: u32,
    center: Vec3A,
    radius: f32,
) -> (Vec<Vec3A>, Vec<[u32; 3]>, Vec<Vec3A>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut dirs: Vec<Vec3A> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3A::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut cache = HashMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let mut mid = |i: u32, j: u32| {
                *cache.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    dirs.push(((dirs[i as usize] + dirs[j as usize]) * 0.5).normalize());
                    dirs.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = dirs.iter().map(|&v| v * radius + center).collect();
    (verts, faces, dirs)
}
