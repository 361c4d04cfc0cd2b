//! Each pitfall of obvhs 0.4.0 (docs/obvhs.md) as its own test, against the brute force.

use super::super::types::CWBVH_STACK;
use super::{Accel, BruteForce, Primitive, TreeLayout, agree, agree_hit, crossings_of, floor};
use crate::shape::{Shape, Sphere, Triangle};
use crate::test_support::{Rng, Stream};
use illum_math::{Ray, Vec3A};

/// docs/obvhs.md pitfall 4: with its clamped `1/d`, 90–97 % of rays with `|d_y| ≤ 1e-7` over a flat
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

/// docs/obvhs.md pitfall 2: the CWBVH node test ignores `tmin` and skips boxes closer than 1e-4.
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

/// docs/obvhs.md pitfall 5: identical primitives make a chain tree; we drop them and say so, and
/// the tree over what is left stays shallow.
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
    let accel = Accel::build(&prims);
    let stats = *accel.stats();
    // One triangle and the 128 floor triangles are left: an 8-wide tree over them is a few
    // levels deep, where a chain over the 5,000 copies would be thousands.
    assert_eq!(stats.primitive_count, 129, "{stats:?}");
    assert_eq!(stats.layout, TreeLayout::Wide, "{stats:?}");
    assert!(stats.tree_depth <= 4, "no chain tree: {stats:?}");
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

/// docs/obvhs.md pitfall 5: a CWBVH at least 32 levels deep overflows obvhs's fixed stack; such a tree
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
