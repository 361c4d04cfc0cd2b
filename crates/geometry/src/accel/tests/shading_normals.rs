//! Hard cases 12 and 13 of docs/robustness.md: interpolated vertex normals on low-poly meshes
//! neither shadow their own lit side (the terminator) nor send mirror rays into the mesh.

use super::{Accel, Primitive, mesh_prim};
use crate::shape::{Shape, Triangle, TriangleMesh};
use crate::test_support::{SplitMix, Stream, icosphere};
use illum_math::spawn::spawn_ray;
use illum_math::{Ray, Vec3A};
use std::sync::Arc;

/// The n_s·l bands of docs/robustness.md case 12.
const BANDS: [(f32, f32); 3] = [(0.0, 0.1), (0.1, 0.3), (0.3, 1.0)];

/// Case 12 on one icosphere: per band, (points lit by the shading normal, falsely shadowed with
/// the terminator lift, falsely shadowed from the unlifted point).
fn terminator_shadows(level: u32, samples: usize, seed: u64) -> [(u32, u32, u32); 3] {
    let (verts, faces, normals) = icosphere(level, Vec3A::ZERO, 1.0);
    let smooth = Accel::build(&[mesh_prim(&verts, &faces, Some(&normals))]);
    // The same triangles without normals: its hits are the unlifted barycentric points.
    let flat = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let mut rng = SplitMix(seed);
    let mut out = [(0, 0, 0); 3];
    let mut done = 0;
    while done < samples {
        let l = rng.unit();
        let f = faces[(rng.next_u64() % faces.len() as u64) as usize].map(|i| verts[i as usize]);
        let (mut b1, mut b2) = (rng.f32(), rng.f32());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        let p = f[0] + (f[1] - f[0]) * b1 + (f[2] - f[0]) * b2;
        let ng = (f[1] - f[0]).cross(f[2] - f[0]).normalize();
        let ray = Ray::new(p + ng * 3.0, -ng).unwrap();
        let (Some(h), Some(g)) = (
            smooth.closest_hit(&ray, f32::INFINITY),
            flat.closest_hit(&ray, f32::INFINITY),
        ) else {
            continue;
        };
        let cos = h.shading_normal.dot(l);
        let Some(band) = BANDS.iter().position(|&(lo, hi)| cos > lo && cos <= hi) else {
            continue;
        };
        done += 1;
        // Exactly as the renderer spawns a directional shadow ray (integrator.rs).
        let lifted = spawn_ray(h.point, h.point_error, h.geom_normal, l).unwrap();
        let plain = spawn_ray(g.point, g.point_error, g.geom_normal, l).unwrap();
        out[band].0 += 1;
        out[band].1 += u32::from(smooth.occluded(&lifted, f32::INFINITY));
        out[band].2 += u32::from(smooth.occluded(&plain, f32::INFINITY));
    }
    out
}

#[test]
fn case_12_shadow_terminator_on_low_poly_icospheres() {
    for level in 0..=2 {
        let bands = terminator_shadows(level, 12_000, 12 + u64::from(level));
        let pct = |k: u32, n: u32| 100.0 * f64::from(k) / f64::from(n.max(1));
        for (&(lo, hi), &(n, lifted, plain)) in BANDS.iter().zip(&bands) {
            eprintln!(
                "case 12 icosphere({level}), n_s·l ∈ ({lo}, {hi}]: {n} points, falsely shadowed {:.2} % with the lift, {:.2} % without",
                pct(lifted, n),
                pct(plain, n)
            );
            assert!(n > 500, "case 12: enough points in the band");
            assert_eq!(
                lifted, 0,
                "case 12 icosphere({level}), n_s·l ∈ ({lo}, {hi}]: 0 % of points lit by the shading normal may be shadowed by their own mesh"
            );
        }
    }
}

#[test]
fn case_13_back_facing_interpolated_normals() {
    use illum_math::vector::reflect_above;
    // A smooth low-poly sphere seen edge-on: rays near the silhouette hit facets whose
    // interpolated normal faces away from the viewer (n_s·v < 0 < n_g·v).
    let (verts, faces, normals) = icosphere(1, Vec3A::ZERO, 1.0);
    let accel = Accel::build(&[mesh_prim(&verts, &faces, Some(&normals))]);
    let mut rng = SplitMix(13);
    let flat = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let (mut back_facing, mut geometric_fallback, mut hits) = (0, 0, 0);
    let (mut naive_self_hits, mut naive_unlifted_self_hits) = (0, 0);
    for _ in 0..20_000 {
        // Seen from a random direction w, rays at impact parameter 0.80–1.0 (the silhouette).
        let w = rng.unit();
        let (e1, e2) = crate::shape::orthonormal_basis(w);
        let a = rng.range(0.0, std::f32::consts::TAU);
        let b = rng.range(0.80, 1.0);
        let o = w * 5.0 + (e1 * a.cos() + e2 * a.sin()) * b;
        let ray = Ray::new(o, -w).unwrap();
        let Some(h) = accel.closest_hit(&ray, f32::INFINITY) else {
            continue;
        };
        hits += 1;
        assert!(
            h.shading_normal.is_finite() && (h.shading_normal.length() - 1.0).abs() < 1e-5,
            "case 13: a unit, finite shading normal at {h:?}"
        );
        assert!(
            h.shading_normal.dot(h.geom_normal) >= 0.0,
            "case 13: n_s·n_g ≥ 0 after frame setup, got {h:?}"
        );
        // The raw blend of the hit face's vertex normals (the face found by its t).
        let raw = faces
            .iter()
            .find_map(|f| {
                let tri = Triangle::new(
                    verts[f[0] as usize],
                    verts[f[1] as usize],
                    verts[f[2] as usize],
                )?;
                let th = tri.intersect(&ray, f32::INFINITY)?;
                (th.t == h.t).then(|| {
                    let (b1, b2) = (th.uv.x, th.uv.y);
                    normals[f[0] as usize] * (1.0 - b1 - b2)
                        + normals[f[1] as usize] * b1
                        + normals[f[2] as usize] * b2
                })
            })
            .expect("case 13: the hit face is found");
        back_facing += u32::from(raw.dot(-ray.dir) < 0.0 && h.geom_normal.dot(-ray.dir) > 0.0);
        let plain = illum_math::vector::reflect(ray.dir, h.shading_normal);
        let r = reflect_above(ray.dir, h.shading_normal, h.geom_normal);
        geometric_fallback += u32::from(plain.dot(h.geom_normal) <= 0.0);
        // What the plain mirror ray about n_s does: leave from below and hit the mesh inside.
        // From the lifted point it clears the mesh; from the unlifted barycentric point (the
        // flat mesh's hit: what a hit without the terminator lift, e.g. from inside, starts
        // from) it does not.
        if let (Some(naive_ray), Some(g)) = (
            spawn_ray(h.point, h.point_error, h.geom_normal, plain),
            flat.closest_hit(&ray, f32::INFINITY),
        ) {
            naive_self_hits += u32::from(accel.closest_hit(&naive_ray, f32::INFINITY).is_some());
            if let Some(r0) = spawn_ray(g.point, g.point_error, g.geom_normal, plain) {
                naive_unlifted_self_hits +=
                    u32::from(accel.closest_hit(&r0, f32::INFINITY).is_some());
            }
            let r1 = spawn_ray(g.point, g.point_error, g.geom_normal, r).unwrap();
            assert!(
                accel.closest_hit(&r1, f32::INFINITY).is_none(),
                "case 13: the mirror ray from the unlifted point never hits its own convex mesh"
            );
        }
        assert!(
            r.is_finite() && r.dot(h.geom_normal) >= 0.0,
            "case 13: the mirror ray leaves above the geometric surface: {r}"
        );
        // The icosphere is convex: a ray leaving above a face never meets it again.
        let spawned = spawn_ray(h.point, h.point_error, h.geom_normal, r).unwrap();
        assert!(
            accel.closest_hit(&spawned, f32::INFINITY).is_none(),
            "case 13: a reflected ray from {h:?} hit its own convex mesh"
        );
    }
    eprintln!(
        "case 13: {hits} silhouette hits, {back_facing} with n_s·v < 0 < n_g·v, {geometric_fallback} mirror rays about n_s pointed below the surface (reflected about n_g instead); the plain mirror ray about n_s re-hits the mesh {naive_self_hits} times from the lifted point, {naive_unlifted_self_hits} from the unlifted one"
    );
    assert!(
        back_facing > 0,
        "case 13: the set includes back-facing shading normals"
    );
    assert!(hits > 10_000, "case 13: silhouette rays hit");
    assert!(
        geometric_fallback > 0,
        "case 13: the silhouette set includes mirror rays below the surface"
    );
    // One flipped vertex normal: a blend that passes through zero must fall back, never NaN.
    let tri = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
    let normals = [Vec3A::Z, Vec3A::Z, -Vec3A::Z];
    let m = TriangleMesh::new(
        tri.to_vec(),
        vec![[0, 1, 2]],
        normals.to_vec(),
        vec![[0, 1, 2]],
        vec![],
    )
    .unwrap();
    let accel = Accel::build(&[Primitive {
        shape: Shape::Mesh(Arc::new(m)),
        material: 0,
    }]);
    for i in 0..=40 {
        for j in 0..=(40 - i) {
            let p = Vec3A::new(i as f32 / 40.0, j as f32 / 40.0, 0.0) * 0.999 + Vec3A::splat(2e-4);
            for side in [1.0f32, -1.0] {
                let ray = Ray::new(p + Vec3A::Z * (2.0 * side), -Vec3A::Z * side).unwrap();
                let h = accel
                    .closest_hit(&ray, f32::INFINITY)
                    .expect("case 13: the flipped-normal triangle is hit inside");
                assert!(
                    h.shading_normal.is_finite()
                        && (h.shading_normal.length() - 1.0).abs() < 1e-5
                        && h.shading_normal.dot(h.geom_normal) >= 0.0
                        && h.point.is_finite(),
                    "case 13 (one flipped vertex normal): n_s unit, finite, n_s·n_g ≥ 0 at {p}: {h:?}"
                );
            }
        }
    }
}
