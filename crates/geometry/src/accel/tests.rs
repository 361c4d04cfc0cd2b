//! BVH ≡ brute force (robustness.md hard case 6), watertightness through the BVH (cases 4–5),
//! and each obvhs pitfall of obvhs.md §4 as its own test.

use super::types::CWBVH_STACK;
use super::{
    Accel, BruteForce, BuildSettings, BvhQuality, LINEAR_MAX_PRIMS, Primitive, TreeLayout,
};
use crate::MaterialId;
use crate::shape::{
    Parametric, ParametricSphere, ParametricSurface, Plane, Shape, Sphere, Torus, Triangle,
};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Instant;

/// Deterministic xorshift64* (Vigna 2016): cheap enough for a million rays.
pub(crate) struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f32()
    }
    pub fn unit(&mut self) -> Vec3A {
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
}

fn tri(a: Vec3A, b: Vec3A, c: Vec3A, material: MaterialId) -> Option<Primitive> {
    Triangle::new(a, b, c).map(|t| Primitive {
        shape: Shape::Triangle(t),
        material,
    })
}

/// An `n × n`-quad floor at height `y`, shared vertices, spanning `[−size/2, size/2]²`.
pub(crate) fn floor(n: u32, size: f32, offset: Vec3A) -> Vec<Primitive> {
    let v = |i: u32, j: u32| {
        let x = size * (i as f32 / n as f32 - 0.5);
        let z = size * (j as f32 / n as f32 - 0.5);
        Vec3A::new(x, 0.0, z) + offset
    };
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            out.extend(tri(v(i, j), v(i, j + 1), v(i + 1, j + 1), 0));
            out.extend(tri(v(i, j), v(i + 1, j + 1), v(i + 1, j), 0));
        }
    }
    out
}

/// Icosphere: an icosahedron subdivided `level` times, midpoints projected to the sphere,
/// vertices shared by index (so shared edges use bit-identical vertex values).
pub(crate) fn icosphere(level: u32, center: Vec3A, radius: f32) -> (Vec<Vec3A>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3A> = [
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
        let mut mid = |a: u32, b: u32, verts: &mut Vec<Vec3A>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                verts.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let (ab, bc, ca) = (
                mid(a, b, &mut verts),
                mid(b, c, &mut verts),
                mid(c, a, &mut verts),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = verts.into_iter().map(|v| v * radius + center).collect();
    (verts, faces)
}

fn mesh(verts: &[Vec3A], faces: &[[u32; 3]], material: MaterialId) -> Vec<Primitive> {
    faces
        .iter()
        .filter_map(|f| {
            tri(
                verts[f[0] as usize],
                verts[f[1] as usize],
                verts[f[2] as usize],
                material,
            )
        })
        .collect()
}

/// Floor + icosphere + spheres + loose triangles + a torus and a parametric sphere + a plane,
/// everything translated by `offset`.
pub(crate) fn mixed_scene(offset: Vec3A) -> Vec<Primitive> {
    let mut prims = floor(16, 16.0, offset);
    let (v, f) = icosphere(2, offset + Vec3A::new(2.0, 1.5, -1.0), 1.2);
    prims.extend(mesh(&v, &f, 1));
    let mut rng = Rng::new(7);
    for k in 0..40 {
        let c = offset
            + Vec3A::new(
                rng.range(-7.0, 7.0),
                rng.range(0.2, 4.0),
                rng.range(-7.0, 7.0),
            );
        prims.push(Primitive {
            shape: Shape::Sphere(Sphere::new(c, rng.range(0.1, 0.8)).unwrap()),
            material: 2 + k % 3,
        });
    }
    for _ in 0..60 {
        let a = offset
            + Vec3A::new(
                rng.range(-7.0, 7.0),
                rng.range(0.0, 5.0),
                rng.range(-7.0, 7.0),
            );
        prims.extend(tri(
            a,
            a + rng.unit() * rng.range(0.3, 3.0),
            a + rng.unit() * rng.range(0.3, 3.0),
            5,
        ));
    }
    let torus = Torus::new(
        offset + Vec3A::new(-3.0, 1.0, 3.0),
        Vec3A::new(0.3, 1.0, 0.2),
        1.0,
        0.35,
    )
    .unwrap();
    prims.push(Primitive {
        shape: Shape::Parametric(
            Parametric::new(ParametricSurface::Torus(torus), 8, true).unwrap(),
        ),
        material: 6,
    });
    let ps = ParametricSphere::new(offset + Vec3A::new(4.0, 2.0, 4.0), 1.0).unwrap();
    prims.push(Primitive {
        shape: Shape::Parametric(Parametric::new(ParametricSurface::Sphere(ps), 8, true).unwrap()),
        material: 7,
    });
    // A tilted plane below everything (n·p = offset·n − 3).
    let n = Vec3A::new(0.1, 1.0, -0.05).normalize();
    prims.push(Primitive {
        shape: Shape::Plane(Plane::from_normal_offset(n, n.dot(offset) - 3.0).unwrap()),
        material: 8,
    });
    prims
}

fn crossings_of(
    visit: impl FnOnce(&mut dyn FnMut(MaterialId, u32) -> ControlFlow<()>),
) -> Vec<(MaterialId, u32)> {
    let mut seen = Vec::new();
    visit(&mut |m, n| {
        seen.push((m, n));
        ControlFlow::Continue(())
    });
    seen.sort();
    seen
}

/// Closest hit (field for field) and occlusion agree; returns whether the brute force hit.
fn agree_hit(accel: &Accel, brute: &BruteForce, ray: &Ray, t_max: f32) -> Result<bool, String> {
    let a = accel.closest_hit(ray, t_max);
    let b = brute.closest_hit(ray, t_max);
    if a != b {
        return Err(format!(
            "closest hit differs for {ray:?} t_max {t_max}: BVH {a:?} vs brute force {b:?}"
        ));
    }
    let (oa, ob) = (accel.occluded(ray, t_max), brute.occluded(ray, t_max));
    if oa != ob || ob != b.is_some() {
        return Err(format!(
            "occluded differs for {ray:?}: BVH {oa} vs brute force {ob}, hit {b:?}"
        ));
    }
    Ok(b.is_some())
}

/// Every query agrees, field for field; returns whether the brute force hit.
pub(crate) fn agree(
    accel: &Accel,
    brute: &BruteForce,
    ray: &Ray,
    t_max: f32,
) -> Result<bool, String> {
    let a = accel.closest_hit(ray, t_max);
    let b = brute.closest_hit(ray, t_max);
    if a != b {
        return Err(format!(
            "closest hit differs for {ray:?} t_max {t_max}: BVH {a:?} vs brute force {b:?}"
        ));
    }
    let (oa, ob) = (accel.occluded(ray, t_max), brute.occluded(ray, t_max));
    if oa != ob {
        return Err(format!(
            "occluded differs for {ray:?}: BVH {oa} vs brute force {ob}"
        ));
    }
    let ca = crossings_of(|v| {
        accel.visit_crossings(ray, t_max, v);
    });
    let cb = crossings_of(|v| {
        brute.visit_crossings(ray, t_max, v);
    });
    if ca != cb {
        return Err(format!(
            "crossings differ for {ray:?}: BVH {ca:?} vs brute force {cb:?}"
        ));
    }
    if b.is_some() != ob {
        return Err(format!("occluded {ob} disagrees with closest hit {b:?}"));
    }
    Ok(b.is_some())
}

/// Components that break naive slab tests (obvhs.md §4.1, §4.4).
const SPECIAL: [f32; 14] = [
    0.0, -0.0, 1e-8, -1e-8, 5e-8, -5e-8, 1e-7, -1e-7, 2e-7, -2e-7, 1e-6, -1e-6, 1.0, -1.0,
];

pub(crate) fn direction_strategy() -> impl Strategy<Value = Vec3A> {
    let random =
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0).prop_map(|(x, y, z)| Vec3A::new(x, y, z));
    let special = (
        prop::sample::select(&SPECIAL[..]),
        prop::sample::select(&SPECIAL[..]),
        0usize..3,
        any::<bool>(),
    )
        .prop_map(|(a, b, axis, neg)| {
            let mut v = [a, b, if neg { -1.0 } else { 1.0 }];
            v.rotate_right(axis);
            Vec3A::from(v)
        });
    let axis = (0usize..6).prop_map(|k| {
        [
            Vec3A::X,
            -Vec3A::X,
            Vec3A::Y,
            -Vec3A::Y,
            Vec3A::Z,
            -Vec3A::Z,
        ][k]
    });
    prop_oneof![3 => random, 3 => special, 1 => axis]
}

pub(crate) fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

fn check_random_rays(offset: Vec3A, cases: u32) -> (u32, u32) {
    let prims = mixed_scene(offset);
    let accel = Accel::build(&prims);
    let brute = BruteForce::build(&prims);
    assert_eq!(
        accel.stats().layout,
        TreeLayout::Wide,
        "a normal scene gets the CWBVH"
    );
    let hits = std::cell::Cell::new(0u32);
    let total = std::cell::Cell::new(0u32);
    let origin = (-9.0f32..9.0, -1.0f32..7.0, -9.0f32..9.0)
        .prop_map(move |(x, y, z)| offset + Vec3A::new(x, y, z));
    let t_max = prop_oneof![Just(f32::INFINITY), 0.5f32..30.0];
    let result = runner(cases).run(&(origin, direction_strategy(), t_max), |(o, d, t_max)| {
        let Some(ray) = Ray::new(o, d) else {
            return Ok(());
        };
        let hit = agree(&accel, &brute, &ray, t_max).map_err(TestCaseError::fail)?;
        hits.set(hits.get() + u32::from(hit));
        total.set(total.get() + 1);
        Ok(())
    });
    if let Err(e) = result {
        panic!("BVH ≠ brute force at offset {offset}: {e}");
    }
    (hits.get(), total.get())
}

#[test]
fn bvh_equals_brute_force_on_random_and_adversarial_rays() {
    for offset in [Vec3A::ZERO, Vec3A::splat(1e4), Vec3A::new(1e6, -1e6, 1e6)] {
        let (hits, total) = check_random_rays(offset, 3000);
        eprintln!("random/adversarial at {offset}: {total} rays, {hits} hits, BVH ≡ brute force");
        assert!(total >= 2900, "enough valid rays: {total}");
        assert!(
            hits * 5 > total,
            "the ray set must hit often to mean anything: {hits}/{total} at {offset}"
        );
    }
}

#[test]
fn obvhs_validate_accepts_the_trees() {
    for offset in [Vec3A::ZERO, Vec3A::splat(1e4), Vec3A::new(1e6, -1e6, 1e6)] {
        let accel = Accel::build(&mixed_scene(offset));
        let depth = accel.validate();
        assert!(depth < CWBVH_STACK, "depth {depth} fits the 32-entry stack");
        assert_eq!(depth, accel.stats().tree_depth);
    }
}

/// obvhs.md §4.4: with its clamped `1/d`, 90–97 % of rays with `|d_y| ≤ 1e-7` over a flat
/// floor miss through obvhs's own ray. Rays this flat are at the limit of f32 for the triangle
/// test too (whether one hits is decided by rounding), so the criterion is agreement with the
/// brute force on every ray; the hit counts show the set is not trivially empty.
#[test]
fn grazing_rays_over_a_large_floor_are_never_lost() {
    let slopes = [-1e-8f32, -5e-8, -1e-7, -2e-7, -1e-6, -1e-5];
    // Translating y as well puts the origins (at most 4e-4 above the floor) onto the floor's
    // plane in f32 (ulp(1e4) = 1e-3): those rays lie in the plane and rightly miss.
    let offsets = [
        Vec3A::ZERO,
        Vec3A::new(1e4, 0.0, -1e4),
        Vec3A::new(1e6, 0.0, 1e6),
        Vec3A::splat(1e4),
    ];
    for offset in offsets {
        let prims = floor(64, 64.0, offset);
        let accel = Accel::build(&prims);
        let brute = BruteForce::build(&prims);
        let mut rng = Rng::new(11);
        let mut hits = [0u32; 6];
        for (k, dy) in slopes.iter().enumerate() {
            for _ in 0..400 {
                let phi = rng.range(0.0, std::f32::consts::TAU);
                let d = Vec3A::new(phi.cos(), *dy, phi.sin());
                // Aim at a floor point from up to 40 units back along the ray.
                let target =
                    offset + Vec3A::new(rng.range(-30.0, 30.0), 0.0, rng.range(-30.0, 30.0));
                let o = target - d * rng.range(1.0, 40.0);
                let Some(ray) = Ray::new(o, d) else { continue };
                hits[k] += u32::from(
                    agree_hit(&accel, &brute, &ray, f32::INFINITY)
                        .unwrap_or_else(|e| panic!("{e}")),
                );
            }
        }
        eprintln!("grazing hits per slope {slopes:?} at {offset}: {hits:?} of 400 each");
        if offset.y == 0.0 {
            let total: u32 = hits.iter().sum();
            assert!(
                total >= 2350,
                "rays aimed at the floor with |d_y| ≥ 1e-8 hit it: {total}/2400 at {offset}"
            );
        }
    }
}

/// obvhs.md §4.2: the CWBVH node test ignores `tmin` and skips boxes closer than 1e-4.
#[test]
fn surfaces_closer_than_the_obvhs_near_clamp_are_found() {
    // A small floor: near the origin the triangle test's own conservative `t > δt` is ≪ 1e-6.
    let prims = floor(64, 2.0, Vec3A::ZERO);
    let accel = Accel::build(&prims);
    let brute = BruteForce::build(&prims);
    let mut rng = Rng::new(5);
    let (mut near_hits, mut rays) = (0, 0);
    for h in [1e-6f32, 1e-5, 5e-5, 9e-5] {
        for _ in 0..250 {
            let o = Vec3A::new(rng.range(-0.9, 0.9), h, rng.range(-0.9, 0.9));
            // |d_y| ≥ 0.92, so t ≤ h/0.92 < 1e-4.
            let d = Vec3A::new(rng.range(-0.3, 0.3), -1.0, rng.range(-0.3, 0.3));
            let ray = Ray::new(o, d).unwrap();
            rays += 1;
            agree_hit(&accel, &brute, &ray, f32::INFINITY).unwrap_or_else(|e| panic!("{e}"));
            near_hits += u32::from(
                accel
                    .closest_hit(&ray, f32::INFINITY)
                    .is_some_and(|hit| hit.t < 1e-4),
            );
        }
    }
    assert!(
        near_hits * 100 >= rays * 99,
        "hits nearer than obvhs's 1e-4 clamp are found: {near_hits}/{rays}"
    );
}

/// obvhs.md §4.5: identical primitives make a chain tree; we drop them and say so.
#[test]
fn identical_primitives_are_deduplicated_and_still_reported() {
    let t = Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::Y).unwrap();
    let mut prims: Vec<Primitive> = (0..5000)
        .map(|k| Primitive {
            shape: Shape::Triangle(t),
            material: k % 2,
        })
        .collect();
    prims.extend(floor(8, 8.0, Vec3A::new(0.0, -1.0, 0.0)));
    let start = Instant::now();
    let accel = Accel::build(&prims);
    let secs = start.elapsed().as_secs_f64();
    assert!(secs < 1.0, "build took {secs:.2} s: no chain tree");
    assert_eq!(
        accel.stats().duplicates_dropped,
        4999,
        "4,999 copies dropped"
    );
    assert_eq!(accel.len(), prims.len(), "len counts every input");
    accel.validate();
    let ray = Ray::new(Vec3A::new(0.2, 0.2, -1.0), Vec3A::Z).unwrap();
    let hit = accel.closest_hit(&ray, f32::INFINITY).unwrap();
    assert_eq!(
        hit.prim, 0,
        "the first copy wins the tie, as in input order"
    );
    let seen = crossings_of(|v| {
        accel.visit_crossings(&ray, 10.0, v);
    });
    assert_eq!(seen.len(), 5000, "every copy is still crossed once");
    assert_eq!(
        accel.used_materials(2),
        vec![true, true],
        "materials of dropped copies count"
    );
    let brute = BruteForce::build(&prims);
    assert_eq!(agree(&accel, &brute, &ray, 10.0), Ok(true));
}

/// obvhs.md §4.5: a CWBVH at least 32 levels deep overflows obvhs's fixed stack; such a tree
/// is traversed as a BVH2. Nested, non-identical spheres with one centre give PLOC a chain.
#[test]
fn a_tree_too_deep_for_the_cwbvh_stack_falls_back_to_the_bvh2() {
    let c = Vec3A::new(0.5, 0.5, 0.5);
    let prims: Vec<Primitive> = (0..3000)
        .map(|k| Primitive {
            shape: Shape::Sphere(Sphere::new(c, 1.0 + k as f32 * 1e-3).unwrap()),
            material: 0,
        })
        .collect();
    let accel = Accel::build(&prims);
    let stats = *accel.stats();
    assert_eq!(
        stats.layout,
        TreeLayout::Binary,
        "nested spheres make a chain: {stats:?}"
    );
    assert!(
        stats.tree_depth >= CWBVH_STACK,
        "depth {}",
        stats.tree_depth
    );
    accel.validate();
    let brute = BruteForce::build(&prims);
    let mut rng = Rng::new(3);
    for _ in 0..300 {
        let ray = Ray::new(c + rng.unit() * rng.range(0.0, 6.0), rng.unit()).unwrap();
        agree(&accel, &brute, &ray, f32::INFINITY).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn closest_hit_picks_the_nearest_and_reports_input_index() {
    let prims = vec![
        Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
            material: 0,
        },
        Primitive {
            shape: Shape::Sphere(Sphere::new(Vec3A::new(0.0, 1.0, 0.0), 1.0).unwrap()),
            material: 1,
        },
    ];
    let accel = Accel::build(&prims);
    let down = Ray::new(Vec3A::new(0.0, 5.0, 0.0), -Vec3A::Y).unwrap();
    let hit = accel.closest_hit(&down, f32::INFINITY).unwrap();
    assert_eq!((hit.prim, hit.material), (1, 1));
    assert!((hit.t - 3.0).abs() < 1e-6);
    let beside = Ray::new(Vec3A::new(3.0, 5.0, 0.0), -Vec3A::Y).unwrap();
    let hit = accel.closest_hit(&beside, f32::INFINITY).unwrap();
    assert_eq!((hit.prim, hit.t), (0, 5.0));
    assert!(accel.closest_hit(&beside, 4.0).is_none(), "t_max honoured");
    assert!(accel.occluded(&down, 10.0));
    assert!(!accel.occluded(&down, 2.5));
    let seen = crossings_of(|v| {
        accel.visit_crossings(&down, 10.0, v);
    });
    assert_eq!(seen, vec![(0, 1), (1, 2)], "plane once, sphere twice");
}

#[test]
fn empty_and_single_primitive_scenes() {
    let empty = Accel::build(&[]);
    let ray = Ray::new(Vec3A::ZERO, Vec3A::X).unwrap();
    assert!(
        empty.is_empty()
            && empty.closest_hit(&ray, f32::INFINITY).is_none()
            && !empty.occluded(&ray, 1e9)
    );
    let one = vec![Primitive {
        shape: Shape::Sphere(Sphere::new(Vec3A::new(5.0, 0.0, 0.0), 1.0).unwrap()),
        material: 3,
    }];
    let accel = Accel::build(&one);
    assert_eq!(
        accel
            .closest_hit(&ray, f32::INFINITY)
            .map(|h| (h.prim, h.t)),
        Some((0, 4.0))
    );
    accel.validate();
}

#[test]
fn far_origins_are_moved_without_changing_the_answer() {
    let prims = mixed_scene(Vec3A::ZERO);
    let accel = Accel::build(&prims);
    let brute = BruteForce::build(&prims);
    let mut rng = Rng::new(21);
    let mut hits = 0;
    for _ in 0..500 {
        let target = Vec3A::new(
            rng.range(-6.0, 6.0),
            rng.range(0.0, 3.0),
            rng.range(-6.0, 6.0),
        );
        let o = target + rng.unit() * 1e4;
        let ray = Ray::new(o, target - o).unwrap();
        hits +=
            u32::from(agree(&accel, &brute, &ray, f32::INFINITY).unwrap_or_else(|e| panic!("{e}")));
        // The hit distance is still measured from the caller's origin.
        if let Some(h) = accel.closest_hit(&ray, f32::INFINITY) {
            let err = (ray.at(h.t) - h.point).length();
            assert!(err < 0.05, "t {} places the point {err} from the hit", h.t);
        }
    }
    assert!(
        hits > 300,
        "rays aimed into the scene from 1e4 away hit: {hits}/500"
    );
}

#[test]
fn quality_presets_all_agree_with_brute_force() {
    let prims = mixed_scene(Vec3A::new(3.0, -2.0, 1.0));
    let brute = BruteForce::build(&prims);
    let mut rng = Rng::new(99);
    for quality in [BvhQuality::Fast, BvhQuality::Medium, BvhQuality::Slow] {
        let accel = Accel::build_with(
            &prims,
            BuildSettings {
                quality,
                linear_max_prims: 0,
            },
        );
        assert_eq!(accel.stats().quality, quality);
        assert_eq!(
            accel.stats().primitive_count,
            brute.primitive_count(),
            "no pre-split duplicates"
        );
        accel.validate();
        for _ in 0..500 {
            let ray = Ray::new(
                Vec3A::new(
                    rng.range(-8.0, 8.0),
                    rng.range(-2.0, 6.0),
                    rng.range(-8.0, 8.0),
                ),
                rng.unit(),
            )
            .unwrap();
            agree(&accel, &brute, &ray, f32::INFINITY)
                .unwrap_or_else(|e| panic!("{quality:?}: {e}"));
        }
    }
}

/// robustness.md hard cases 4–5 through the BVH: a closed icosphere with shared vertices, one
/// million rays aimed exactly at its vertices and at f32-rounded points of its edges.
#[test]
fn closed_mesh_has_no_cracks_for_a_million_edge_and_vertex_rays() {
    let center = Vec3A::new(0.3, 0.2, 0.1);
    let (verts, faces) = icosphere(5, center, 1.0);
    // Through the path OBJ meshes take: one `Shape::Mesh` primitive expanded by the accelerator.
    let m = crate::shape::TriangleMesh::new(verts.clone(), faces.clone(), vec![], vec![], vec![])
        .unwrap();
    let prims = [Primitive {
        shape: Shape::Mesh(std::sync::Arc::new(m)),
        material: 0,
    }];
    let accel = Accel::build(&prims);
    assert_eq!(
        accel.stats().mesh_triangles,
        faces.len(),
        "no face is degenerate"
    );
    let mut edges: Vec<(u32, u32)> = faces
        .iter()
        .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
        .filter(|(a, b)| a < b)
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let mut rng = Rng::new(2024);
    let (mut misses, mut rays) = (0u32, 0u32);
    let start = Instant::now();
    while rays < 1_000_000 {
        let target = if rays % 2 == 0 {
            verts[(rng.next_u64() % verts.len() as u64) as usize]
        } else {
            let (a, b) = edges[(rng.next_u64() % edges.len() as u64) as usize];
            let (a, b) = (verts[a as usize], verts[b as usize]);
            a + (b - a) * rng.range(0.02, 0.98)
        };
        let inside = rays % 4 < 2;
        let o = if inside {
            center + rng.unit() * rng.range(0.0, 0.5)
        } else {
            let o = center + rng.unit() * 3.0;
            // From outside, only targets facing the origin (|cos| ≥ 0.05) must be hit.
            let n = (target - center).normalize();
            if n.dot((o - target).normalize()) < 0.05 {
                continue;
            }
            o
        };
        let Some(ray) = Ray::new(o, target - o) else {
            continue;
        };
        rays += 1;
        if accel.closest_hit(&ray, f32::INFINITY).is_none() {
            misses += 1;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    eprintln!(
        "watertight: {misses} misses of {rays} rays, {} shared vertices, {} edges, {secs:.2} s",
        verts.len(),
        edges.len()
    );
    assert_eq!(
        misses, 0,
        "{misses} of {rays} vertex/edge rays fell through the closed mesh"
    );
}

#[test]
fn parametric_surfaces_agree_with_brute_force_through_the_bvh() {
    let mut prims: Vec<Primitive> = crate::shape::parametric::teapot()
        .into_iter()
        .map(|p| Primitive {
            shape: Shape::Parametric(
                Parametric::new(ParametricSurface::Bezier(Arc::new(p)), 6, true).unwrap(),
            ),
            material: 0,
        })
        .collect();
    let torus = Torus::new(Vec3A::new(5.0, 0.0, 1.0), Vec3A::Z, 1.2, 0.4).unwrap();
    prims.push(Primitive {
        shape: Shape::Parametric(
            Parametric::new(ParametricSurface::Torus(torus), 10, true).unwrap(),
        ),
        material: 1,
    });
    let sphere = ParametricSphere::new(Vec3A::new(-5.0, 0.0, 1.0), 1.3).unwrap();
    prims.push(Primitive {
        shape: Shape::Parametric(
            Parametric::new(ParametricSurface::Sphere(sphere), 10, true).unwrap(),
        ),
        material: 2,
    });
    let grid = Torus::new(Vec3A::new(0.0, 5.0, 1.0), Vec3A::Y, 1.2, 0.4).unwrap();
    prims.push(Primitive {
        shape: Shape::Parametric(
            Parametric::new(ParametricSurface::Torus(grid), 10, false).unwrap(),
        ),
        material: 3,
    });
    let accel = Accel::build(&prims);
    let brute = BruteForce::build(&prims);
    assert_eq!(accel.stats().surface_count, 35);
    let mut rng = Rng::new(8);
    let mut hits = 0;
    for _ in 0..1500 {
        let target = Vec3A::new(
            rng.range(-6.0, 6.0),
            rng.range(-2.0, 6.0),
            rng.range(0.0, 3.0),
        );
        let o = target + rng.unit() * rng.range(2.0, 12.0);
        let ray = Ray::new(o, target - o).unwrap();
        hits +=
            u32::from(agree(&accel, &brute, &ray, f32::INFINITY).unwrap_or_else(|e| panic!("{e}")));
    }
    assert!(hits > 300, "enough rays hit the surfaces: {hits}");
}

#[test]
fn meshes_agree_with_loose_triangles_and_interpolate_vertex_normals() {
    let center = Vec3A::new(-0.4, 0.7, 0.2);
    let (verts, faces) = icosphere(2, center, 1.3);
    // Radial vertex normals, as an OBJ exported from a smooth sphere would carry.
    let normals: Vec<Vec3A> = verts.iter().map(|v| (*v - center).normalize()).collect();
    let m = crate::shape::TriangleMesh::new(
        verts.clone(),
        faces.clone(),
        normals,
        faces.clone(),
        vec![],
    )
    .unwrap();
    let floor = Primitive {
        shape: Shape::Plane(crate::shape::Plane::from_equation(0.0, 1.0, 0.0, 1.0).unwrap()),
        material: 1,
    };
    let as_mesh = [
        floor.clone(),
        Primitive {
            shape: Shape::Mesh(std::sync::Arc::new(m)),
            material: 0,
        },
    ];
    let mut loose = vec![floor];
    loose.extend(mesh(&verts, &faces, 0));
    let (a, b) = (Accel::build(&as_mesh), Accel::build(&loose));
    let brute = BruteForce::build(&as_mesh);
    let mut rng = Rng::new(77);
    let mut hits = 0;
    for _ in 0..4000 {
        let o = center + rng.unit() * 4.0;
        let Some(ray) = Ray::new(o, center + rng.unit() * 1.5 - o) else {
            continue;
        };
        let (ha, hb, hc) = (
            a.closest_hit(&ray, f32::INFINITY),
            b.closest_hit(&ray, f32::INFINITY),
            brute.closest_hit(&ray, f32::INFINITY),
        );
        assert_eq!(
            ha.map(|h| h.t),
            hb.map(|h| h.t),
            "mesh and loose triangles give the same t"
        );
        assert_eq!(ha, hc, "mesh: BVH equals brute force");
        if let Some(h) = ha
            && h.prim == 1
        {
            hits += 1;
            let radial = (h.point - center).normalize();
            assert!(
                h.shading_normal.dot(h.geom_normal) >= 0.0,
                "shading normal on the geometric side"
            );
            assert!((h.shading_normal.length() - 1.0).abs() < 1e-5);
            assert!(
                h.shading_normal.dot(radial) > h.geom_normal.dot(radial) - 1e-6,
                "interpolated normal is closer to the smooth sphere's"
            );
        }
    }
    assert!(hits > 1000, "the mesh was hit {hits} times");
}

/// The sort-based deduplication (`prim::dedupe_triangles`) across kinds: a loose triangle, the
/// same triangle twice in a mesh, and a sphere copy; the first in input order is kept and every
/// copy is still reported with its own material.
#[test]
fn duplicates_across_loose_triangles_and_meshes_keep_the_first() {
    use crate::shape::TriangleMesh;
    let (a, b, c, d) = (Vec3A::ZERO, Vec3A::X, Vec3A::Y, Vec3A::new(1.0, 1.0, 0.0));
    let m = TriangleMesh::new(
        vec![a, b, c, d],
        vec![[0, 1, 2], [1, 3, 2], [0, 1, 2]],
        vec![],
        vec![],
        vec![3, 4, 5],
    )
    .unwrap();
    let s = Sphere::new(Vec3A::new(5.0, 0.0, 0.0), 0.5).unwrap();
    let prims = vec![
        Primitive {
            shape: Shape::Sphere(s),
            material: 0,
        },
        Primitive {
            shape: Shape::Triangle(Triangle::new(a, b, c).unwrap()),
            material: 1,
        },
        Primitive {
            shape: Shape::Mesh(Arc::new(m)),
            material: 2,
        },
        Primitive {
            shape: Shape::Sphere(s),
            material: 6,
        },
    ];
    let accel = Accel::build(&prims);
    let st = accel.stats();
    assert_eq!(st.duplicates_dropped, 3, "two mesh faces and one sphere");
    assert_eq!(st.primitive_count, 3, "sphere, loose triangle, mesh face 1");
    assert_eq!(
        st.mesh_triangles, 1,
        "only the mesh's distinct face is kept"
    );
    accel.validate();
    let ray = Ray::new(Vec3A::new(0.2, 0.2, -1.0), Vec3A::Z).unwrap();
    let hit = accel.closest_hit(&ray, f32::INFINITY).unwrap();
    assert_eq!(
        (hit.prim, hit.material),
        (1, 1),
        "the loose triangle comes first"
    );
    let seen = crossings_of(|v| {
        accel.visit_crossings(&ray, 10.0, v);
    });
    assert_eq!(seen.len(), 3, "loose triangle and both mesh copies crossed");
    assert_eq!(
        accel.used_materials(7),
        vec![true, true, false, true, true, true, true],
        "materials of every dropped copy count (mesh face 1 has material 4)"
    );
    let brute = BruteForce::build(&prims);
    assert_eq!(agree(&accel, &brute, &ray, 10.0), Ok(true));
    let sray = Ray::new(Vec3A::new(5.0, 0.0, -2.0), Vec3A::Z).unwrap();
    assert_eq!(accel.closest_hit(&sray, 10.0).unwrap().prim, 0);
}

/// Scenes of at most [`LINEAR_MAX_PRIMS`] bounded primitives are tested in a row; the answers
/// are the brute-force reference's and the forced BVH's, field for field, for near and far
/// origins (the fast `prepare` path and the moved one), with duplicates and a plane.
#[test]
fn small_scenes_agree_in_the_linear_and_tree_layouts() {
    let mut rng = Rng::new(404);
    for n in 1..=LINEAR_MAX_PRIMS {
        let mut prims = Vec::new();
        for k in 0..n {
            let c = Vec3A::new(
                rng.range(-3.0, 3.0),
                rng.range(0.0, 3.0),
                rng.range(-3.0, 3.0),
            );
            if k % 3 == 2 {
                prims.extend(tri(c, c + rng.unit() * 2.0, c + rng.unit() * 2.0, k as u32));
            } else {
                prims.push(Primitive {
                    shape: Shape::Sphere(Sphere::new(c, rng.range(0.2, 1.5)).unwrap()),
                    material: k as u32,
                });
            }
        }
        if n >= 3 {
            // A bit-identical duplicate with its own material, reported by visit_crossings.
            let mut dup = prims[0].clone();
            dup.material = 99;
            prims.push(dup);
        }
        prims.push(Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 1.0).unwrap()),
            material: 50,
        });
        let linear = Accel::build(&prims);
        let tree = Accel::build_with(
            &prims,
            BuildSettings {
                linear_max_prims: 0,
                ..Default::default()
            },
        );
        let brute = BruteForce::build(&prims);
        assert_eq!(linear.stats().layout, TreeLayout::Linear, "{n} primitives");
        assert_ne!(tree.stats().layout, TreeLayout::Linear);
        let mut hits = 0;
        for i in 0..4000 {
            let far = if i % 4 == 0 { 1e4 } else { 6.0 };
            let target = Vec3A::new(
                rng.range(-3.0, 3.0),
                rng.range(-1.0, 3.0),
                rng.range(-3.0, 3.0),
            );
            let o = target + rng.unit() * rng.range(0.0, far);
            let Some(ray) = Ray::new(o, if i % 2 == 0 { target - o } else { rng.unit() }) else {
                continue;
            };
            let t_max = if i % 3 == 0 {
                rng.range(0.1, 8.0)
            } else {
                f32::INFINITY
            };
            for accel in [&linear, &tree] {
                hits += u32::from(
                    agree(accel, &brute, &ray, t_max).unwrap_or_else(|e| panic!("{n}: {e}")),
                );
            }
        }
        assert!(hits > 2000, "{n} primitives: {hits} hits of 8000 queries");
    }
}
