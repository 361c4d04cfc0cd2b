//! Cut-out masks through the accelerator: a masked-out hit is skipped by every query (closest
//! hit, occlusion, crossings) and the tree agrees with the brute-force reference.

use super::{Accel, BruteForce, BuildSettings, BvhQuality, Primitive, agree};
use crate::MaterialId;
use crate::shape::{AlphaMask, Plane, Shape, TriangleMesh};
use crate::test_support::{Rng, Stream};
use illum_math::{Ray, Vec2, Vec3A};
use std::sync::Arc;

/// A 4×4 checkerboard: texel (column c, row r from the top) solid where `c + r` is even.
fn checker_mask() -> Arc<AlphaMask> {
    let alpha: Vec<f32> = (0..16)
        .map(|i| if (i % 4 + i / 4) % 2 == 0 { 1.0 } else { 0.0 })
        .collect();
    Arc::new(AlphaMask::new(4, 4, &alpha, false).unwrap())
}

/// `layers` unit squares at z = 0, −1, −2, …, each an `n × n` grid of quads with texture
/// coordinates `(x, y)`; layer `k` in material `k % 2`, of which material 0 is masked.
fn layered_mesh(layers: u32, n: u32) -> TriangleMesh {
    let (mut positions, mut uvs, mut faces, mut materials) = (vec![], vec![], vec![], vec![]);
    for k in 0..layers {
        let base = positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                positions.push(Vec3A::new(x, y, -(k as f32)));
                uvs.push(Vec2::new(x, y));
            }
        }
        let at = |i: u32, j: u32| base + j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                materials.extend([k % 2, k % 2]);
            }
        }
    }
    TriangleMesh::new(positions, faces.clone(), vec![], vec![], materials)
        .unwrap()
        .with_uvs(uvs, faces)
        .unwrap()
        .with_alpha_masks(vec![(0, checker_mask())])
}

fn scene(layers: u32) -> Vec<Primitive> {
    vec![
        Primitive {
            shape: Shape::Mesh(Arc::new(layered_mesh(layers, 8))),
            material: 7,
        },
        Primitive {
            shape: Shape::Plane(Plane::from_normal_offset(Vec3A::Z, -10.0).unwrap()),
            material: 9,
        },
    ]
}

/// A ray down −z through texel (c, r) of the unit square, off the grid's vertices and edges.
fn through_texel(c: u32, r: u32) -> Ray {
    let (x, y) = ((c as f32 + 0.3) / 4.0, 1.0 - (r as f32 + 0.4) / 4.0);
    Ray::new(Vec3A::new(x, y, 5.0), -Vec3A::Z).unwrap()
}

#[test]
fn rays_pass_exactly_where_the_mask_is_clear() {
    // One masked layer in front of the plane at z = −10.
    let prims = scene(1);
    for accel in [
        Accel::build(&prims),
        Accel::build_with(
            &prims,
            BuildSettings {
                linear_max_prims: 0,
                ..Default::default()
            },
        ),
    ] {
        for r in 0..4 {
            for c in 0..4 {
                let ray = through_texel(c, r);
                let hit = accel.closest_hit(&ray, f32::INFINITY).unwrap();
                let solid = (c + r) % 2 == 0;
                let want: (MaterialId, f32) = if solid { (0, 5.0) } else { (9, 15.0) };
                assert_eq!((hit.material, hit.t), want, "texel ({c}, {r})");
                // A shadow ray stopping short of the plane is blocked only by solid texels.
                assert_eq!(accel.occluded(&ray, 10.0), solid, "texel ({c}, {r})");
                let mut crossed: Vec<MaterialId> = Vec::new();
                accel.visit_crossings(&ray, 10.0, |m, _| {
                    crossed.push(m);
                    std::ops::ControlFlow::Continue(())
                });
                assert_eq!(crossed, if solid { vec![0] } else { vec![] });
            }
        }
    }
}

#[test]
fn an_unmasked_material_of_the_same_mesh_stays_solid() {
    // Layer 1 (z = −1) is material 1, without a mask: clear texels of layer 0 show it.
    let accel = Accel::build(&scene(2));
    let hit = accel
        .closest_hit(&through_texel(1, 0), f32::INFINITY)
        .unwrap();
    assert_eq!((hit.material, hit.t), (1, 6.0));
    let hit = accel
        .closest_hit(&through_texel(0, 0), f32::INFINITY)
        .unwrap();
    assert_eq!((hit.material, hit.t), (0, 5.0));
}

#[test]
fn masked_meshes_agree_with_brute_force_for_every_tree() {
    let mut prims = scene(4);
    // A bit-identical copy of the masked mesh without masks: not merged with it (the two are
    // different surfaces), so its triangles still block where the mask is clear.
    let Shape::Mesh(m) = &prims[0].shape else {
        unreachable!()
    };
    let solid_copy = TriangleMesh::clone(m).with_alpha_masks(vec![]);
    prims.push(Primitive {
        shape: Shape::Mesh(Arc::new(solid_copy)),
        material: 5,
    });
    let brute = BruteForce::build(&prims);
    let ray = through_texel(1, 0);
    for hit in [
        brute.closest_hit(&ray, f32::INFINITY),
        Accel::build(&prims).closest_hit(&ray, f32::INFINITY),
    ] {
        assert_eq!(
            hit.map(|h| (h.prim, h.t)),
            Some((2, 5.0)),
            "the copy, in front"
        );
    }
    // Without the copy: how many rays see past a masked layer (a solid layer or the plane).
    let masked_only = BruteForce::build(&prims[..2]);
    let mut rng = Rng::new(1818);
    for quality in [BvhQuality::Fast, BvhQuality::Medium, BvhQuality::Slow] {
        let accel = Accel::build_with(
            &prims,
            BuildSettings {
                quality,
                linear_max_prims: 0,
            },
        );
        let (mut passed, mut hits) = (0, 0);
        for _ in 0..4000 {
            let o = Vec3A::new(
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 2.0),
                rng.range(2.0, 6.0),
            );
            let target = Vec3A::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0), -3.5);
            let ray = Ray::new(o, target - o).unwrap();
            for t_max in [f32::INFINITY, 4.0] {
                hits += u32::from(
                    agree(&accel, &brute, &ray, t_max)
                        .unwrap_or_else(|e| panic!("{quality:?}: {e}")),
                );
            }
            if masked_only
                .closest_hit(&ray, f32::INFINITY)
                .is_some_and(|h| h.material != 0)
            {
                passed += 1;
            }
        }
        // Both outcomes occur: the test is not vacuous.
        assert!(
            hits > 4000 && passed > 1000,
            "{hits} hits, {passed} passed the first masked layer"
        );
    }
}
