//! Meshes and parametric surfaces through the accelerator, and the deduplication across kinds.

use super::{Accel, BruteForce, Primitive, agree, crossings_of, mesh};
use crate::shape::{
    Parametric, ParametricSphere, ParametricSurface, Plane, Shape, Sphere, Torus, Triangle,
    TriangleMesh,
};
use crate::test_support::{Rng, Stream, icosphere};
use illum_math::{Ray, Vec3A};
use std::sync::Arc;

/// docs/robustness.md cases 4–5 through the BVH: a closed icosphere with shared vertices, one
/// million rays aimed exactly at its vertices and at f32-rounded points of its edges.
#[test]
fn closed_mesh_has_no_cracks_for_a_million_edge_and_vertex_rays() {
    let center = Vec3A::new(0.3, 0.2, 0.1);
    let (verts, faces, _) = icosphere(5, center, 1.0);
    // Through the path OBJ meshes take: one `Shape::Mesh` primitive expanded by the accelerator.
    let m = TriangleMesh::new(verts.clone(), faces.clone(), vec![], vec![], vec![]).unwrap();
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
    eprintln!(
        "watertight: {misses} misses of {rays} rays, {} shared vertices, {} edges",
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
    let (verts, faces, _) = icosphere(2, center, 1.3);
    // Radial vertex normals, as an OBJ exported from a smooth sphere would carry.
    let normals: Vec<Vec3A> = verts.iter().map(|v| (*v - center).normalize()).collect();
    let m =
        TriangleMesh::new(verts.clone(), faces.clone(), normals, faces.clone(), vec![]).unwrap();
    let floor = Primitive {
        shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 1.0).unwrap()),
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
