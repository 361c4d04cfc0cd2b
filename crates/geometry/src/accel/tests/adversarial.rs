//! Hard cases 6 and 20 of docs/robustness.md: the BVH answers as the brute force under rays
//! built to break slab tests, and the watertightness and self-intersection guarantees hold at
//! huge coordinates.

use super::watertight::{closed_icosphere_misses, shared_edge_misses, shared_vertex_misses};
use super::{Accel, BruteForce, FAR, HUGE, Primitive, direction_strategy, mesh_prim, runner};
use crate::shape::tests::self_hits;
use crate::shape::{Shape, Sphere, TriangleMesh};
use crate::test_support::{SplitMix, Stream, d64, icosphere};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;
use std::sync::Arc;

/// A floor of `n`×`n` unit quads at y = 0 and a level-2 icosphere above it, as two meshes,
/// translated by `offset`.
fn floor_and_ball(offset: Vec3A) -> Vec<Primitive> {
    let n = 24u32;
    let half = n as f32 / 2.0;
    let mut verts = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            verts.push(offset + Vec3A::new(i as f32 - half, 0.0, j as f32 - half));
        }
    }
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * (n + 1) + j;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            faces.extend([[a, b, c], [a, c, d]]);
        }
    }
    let (bv, bf, bn) = icosphere(2, offset + Vec3A::new(1.5, 2.5, -0.5), 2.0);
    vec![
        mesh_prim(&verts, &faces, None),
        Primitive {
            material: 1,
            ..mesh_prim(&bv, &bf, Some(&bn))
        },
    ]
}

/// Case 6 at one offset: returns the number of rays compared and of grazing floor rays.
fn bvh_matches_brute_force(offset: Vec3A, cases: u32) -> (u32, u32) {
    let prims = floor_and_ball(offset);
    let accel = Accel::build(&prims);
    let brute = BruteForce::build(&prims);
    let compared = std::cell::Cell::new(0u32);
    let check = |ray: &Ray| -> Result<(), TestCaseError> {
        let (a, b) = (
            accel.closest_hit(ray, f32::INFINITY),
            brute.closest_hit(ray, f32::INFINITY),
        );
        prop_assert_eq!(
            a,
            b,
            "case 6: BVH and brute force give the identical closest primitive and t for {:?}",
            ray
        );
        prop_assert_eq!(
            accel.occluded(ray, f32::INFINITY),
            b.is_some(),
            "case 6: occlusion agrees with the closest hit"
        );
        prop_assert!(b.is_none_or(|h| h.t.is_finite() && h.point.is_finite()));
        compared.set(compared.get() + 1);
        Ok(())
    };
    let dir = direction_strategy();
    let origin = (-13.0f32..13.0, -1.0f32..6.0, -13.0f32..13.0)
        .prop_map(move |(x, y, z)| offset + Vec3A::new(x, y, z));
    runner(cases)
        .run(&(origin, dir), |(o, d)| match Ray::new(o, d) {
            Some(ray) => check(&ray),
            None => Ok(()),
        })
        .unwrap_or_else(|e| panic!("case 6 at offset {offset}: {e}"));
    // Grazing rays over the floor: the f64 reference says each hits the floor at
    // t = h/|d_y| inside it; the BVH must find that hit (obvhs's own 1/d clamp loses 90–97 %).
    let mut rng = SplitMix(6);
    let mut grazing = 0;
    for dy in [-1e-8f32, -5e-8, -1e-7, -2e-7, -1e-6] {
        for _ in 0..200 {
            let a = rng.range(0.0, std::f32::consts::TAU);
            let d = Vec3A::new(a.cos(), dy, a.sin());
            let dist = rng.range(0.5, 8.0);
            let o = offset - Vec3A::new(d.x, 0.0, d.z) * dist + Vec3A::new(0.0, -dy * dist, 0.0);
            let ray = Ray::new(o, d).unwrap();
            if let Err(e) = check(&ray) {
                panic!("case 6 grazing at offset {offset}: {e}");
            }
            // f64: the floor plane is y = offset.y; the ray starts above it and descends.
            let (o64, d64_) = (d64(ray.origin), d64(ray.dir));
            let t = (f64::from(offset.y) - o64.y) / d64_.y;
            let p = o64 + d64_ * t;
            let inside = (p.x - f64::from(offset.x)).abs() < 11.0
                && (p.z - f64::from(offset.z)).abs() < 11.0;
            if o64.y > f64::from(offset.y) && t > 0.0 && inside {
                grazing += 1;
                let h = accel.closest_hit(&ray, f32::INFINITY);
                assert!(
                    h.is_some(),
                    "case 6 at offset {offset}: the grazing ray {ray:?} hits the floor at t = {t} (f64)"
                );
            }
        }
    }
    (compared.get(), grazing)
}

#[test]
fn case_06_bvh_equals_brute_force_under_adversarial_rays() {
    for t in [0.0f32, 1e4, 1e6] {
        let (n, grazing) = bvh_matches_brute_force(Vec3A::new(t, t, -t), 1500);
        eprintln!("case 6 at T = {t:e}: {n} rays identical, {grazing} grazing floor hits found");
        // At T ≥ 1e4 a height of |d_y|·8 rounds to the floor itself (ulp(1e4) = 9.8e-4), so
        // the f64-checked grazing set only exists near the origin; the rays are still compared.
        assert!(
            n > 1500 && (t > 0.0 || grazing > 500),
            "case 6: enough rays compared"
        );
    }
}

#[test]
fn case_20_huge_coordinates() {
    for at in [HUGE, FAR] {
        // Case 1: a unit-featured mesh and spheres here re-hit nothing.
        let (verts, faces, _) = icosphere(2, at, 4.0);
        let m = Shape::Mesh(Arc::new(
            TriangleMesh::new(verts, faces, vec![], vec![], vec![]).unwrap(),
        ));
        let mut rng = SplitMix(20);
        let (mesh_rehits, _, mesh_rays) = self_hits(&m, at, 4.0, &mut rng, 1000);
        let sphere = Shape::Sphere(Sphere::new(at, 4.0).unwrap());
        let (sphere_rehits, _, sphere_rays) = self_hits(&sphere, at, 4.0, &mut rng, 1000);
        eprintln!(
            "case 20 at {at}: case 1 mesh {mesh_rehits}/{mesh_rays}, sphere {sphere_rehits}/{sphere_rays} re-hits"
        );
        assert_eq!(
            (mesh_rehits, sphere_rehits),
            (0, 0),
            "case 20 at {at}: case 1 (0 re-hits) still holds for a mesh and a sphere"
        );
        // Cases 4 and 5 (features ≥ 1 unit: 16-unit patches) and case 6.
        let (edge, _, er) = shared_edge_misses(at, 16.0, 5000, 204);
        let (vertex, _, vr) = shared_vertex_misses(at, 16.0, 5000, 205);
        let (closed, cr) = closed_icosphere_misses(at, 160.0, 5000, 206);
        eprintln!(
            "case 20 at {at}: edge {edge}/{er}, fan vertex {vertex}/{vr}, closed mesh {closed}/{cr} misses"
        );
        assert_eq!(
            (edge, vertex, closed),
            (0, 0, 0),
            "case 20 at {at}: cases 4 and 5 (0 misses) still hold"
        );
        let (n, _) = bvh_matches_brute_force(at, 500);
        assert!(n > 400, "case 20 at {at}: case 6 compared {n} rays");
    }
}
