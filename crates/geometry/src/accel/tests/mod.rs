//! The accelerator against the brute-force reference (docs/robustness.md case 6), field for
//! field, and the scene builders the other test files share. Beside it: `pitfalls.rs` (each
//! obvhs pitfall of docs/obvhs.md), `meshes.rs` (meshes, parametric surfaces, deduplication),
//! `chunked.rs` (the chunked build), `masks.rs` (cut-out masks), and the hard cases of docs/robustness.md that need an
//! accelerator: `watertight.rs` (cases 4–5), `adversarial.rs` (6 and 20) and
//! `shading_normals.rs` (12–13).

mod adversarial;
mod chunked;
mod masks;
mod meshes;
mod pitfalls;
mod shading_normals;
mod watertight;

use super::types::CWBVH_STACK;
use super::{
    Accel, BruteForce, BuildSettings, BvhQuality, LINEAR_MAX_PRIMS, Primitive, TreeLayout,
};
use crate::MaterialId;
use crate::shape::{
    Parametric, ParametricSphere, ParametricSurface, Plane, Shape, Sphere, Torus, Triangle,
    TriangleMesh,
};
use crate::test_support::{Rng, Stream, icosphere};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::ops::ControlFlow;
use std::sync::Arc;

/// The two far positions of docs/robustness.md cases 4 and 20.
const FAR: Vec3A = Vec3A::new(148376.0, 1234.0, -223423.0);
const HUGE: Vec3A = Vec3A::new(1e6, 1e6, 1e6);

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

/// One `Shape::Mesh` primitive (the path OBJ meshes take), with optional vertex normals indexed
/// like the positions.
pub(crate) fn mesh_prim(
    verts: &[Vec3A],
    faces: &[[u32; 3]],
    normals: Option<&[Vec3A]>,
) -> Primitive {
    let (n, ni) = match normals {
        Some(n) => (n.to_vec(), faces.to_vec()),
        None => (vec![], vec![]),
    };
    let m = TriangleMesh::new(verts.to_vec(), faces.to_vec(), n, ni, vec![]).unwrap();
    Primitive {
        shape: Shape::Mesh(Arc::new(m)),
        material: 0,
    }
}

/// Floor + icosphere + spheres + loose triangles + a torus and a parametric sphere + a plane,
/// everything translated by `offset`.
pub(crate) fn mixed_scene(offset: Vec3A) -> Vec<Primitive> {
    let mut prims = floor(16, 16.0, offset);
    let (v, f, _) = icosphere(2, offset + Vec3A::new(2.0, 1.5, -1.0), 1.2);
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

/// Every query agrees, field for field (the crossings too); returns whether the brute force hit.
pub(crate) fn agree(
    accel: &Accel,
    brute: &BruteForce,
    ray: &Ray,
    t_max: f32,
) -> Result<bool, String> {
    let hit = agree_hit(accel, brute, ray, t_max)?;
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
    Ok(hit)
}

/// Components that break naive slab tests (docs/obvhs.md pitfalls 1 and 4).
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
