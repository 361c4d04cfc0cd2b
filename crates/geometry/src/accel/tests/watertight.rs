//! Hard cases 4 and 5 of docs/robustness.md through the accelerator: rays aimed at shared
//! edges and vertices of meshes never fall through, where obvhs's Möller–Trumbore
//! (`test_support::naive`) does (docs/obvhs.md pitfall 3).

use super::{Accel, FAR, mesh_prim};
use crate::test_support::{SplitMix, Stream, d64, icosphere, naive};
use glam::DVec3;
use illum_math::{Ray, Vec3A};

/// f64 ray–triangle test on the f32 inputs (Möller–Trumbore in double with inclusive edges):
/// the reference for "should this ray hit?".
fn tri_ref(o: Vec3A, d: Vec3A, p: [Vec3A; 3]) -> Option<f64> {
    let (o, d) = (d64(o), d64(d));
    let (p0, p1, p2) = (d64(p[0]), d64(p[1]), d64(p[2]));
    let (e1, e2) = (p1 - p0, p2 - p0);
    let q = d.cross(e2);
    let det = e1.dot(q);
    if det == 0.0 {
        return None;
    }
    let s = o - p0;
    let u = s.dot(q) / det;
    let r = s.cross(e1);
    let v = d.dot(r) / det;
    let t = e2.dot(r) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
}

/// An orthonormal frame from a random unit vector (random orientation of a test patch).
fn random_frame(rng: &mut SplitMix) -> (Vec3A, Vec3A, Vec3A) {
    let n = rng.unit();
    let (a, b) = crate::shape::orthonormal_basis(n);
    (a, b, n)
}

/// Case 4 at one position: two triangles sharing the diagonal a–c of a randomly oriented square
/// of side `size`; rays from distance 5·size aimed at f32-rounded points of the diagonal.
/// Returns (illum misses, naive Möller–Trumbore misses, rays the f64 reference says hit).
pub(super) fn shared_edge_misses(
    center: Vec3A,
    size: f32,
    rays: usize,
    seed: u64,
) -> (u64, u64, u64) {
    let mut rng = SplitMix(seed);
    let (mut misses, mut naive_misses, mut counted) = (0, 0, 0);
    let mut done = 0;
    while done < rays {
        // A new orientation every 500 rays.
        let (e1, e2, n) = random_frame(&mut rng);
        let h = 0.5 * size;
        let verts = [
            center + (-e1 - e2) * h,
            center + (e1 - e2) * h,
            center + (e1 + e2) * h,
            center + (-e1 + e2) * h,
        ];
        let faces = [[0, 1, 2], [0, 2, 3]];
        let prims = [mesh_prim(&verts, &faces, None)];
        let accel = Accel::build(&prims);
        for _ in 0..500 {
            let u = rng.range(0.02, 0.98);
            let target = verts[0] + (verts[2] - verts[0]) * u;
            let w = rng.unit();
            if w.dot(n).abs() < 0.05 {
                continue;
            }
            let origin = target + w * (5.0 * size);
            let Some(ray) = Ray::new(origin, target - origin) else {
                continue;
            };
            let tris = faces.map(|f| f.map(|i| verts[i as usize]));
            if tris
                .iter()
                .all(|t| tri_ref(ray.origin, ray.dir, *t).is_none())
            {
                continue; // the f64 reference says the union is missed: not a crack test
            }
            done += 1;
            counted += 1;
            misses += u64::from(accel.closest_hit(&ray, f32::INFINITY).is_none());
            let naive_hit = tris.iter().any(|t| {
                naive::moller_trumbore(ray.origin, ray.dir, t[0], t[1], t[2], 0.0, f32::INFINITY)
                    .is_some()
            });
            naive_misses += u64::from(!naive_hit);
        }
    }
    (misses, naive_misses, counted)
}

/// Prints the `(misses, naive Möller–Trumbore misses, rays)` of a watertightness test and
/// asserts that no ray fell through.
fn assert_watertight(what: &str, center: Vec3A, (misses, naive, rays): (u64, u64, u64)) {
    eprintln!("{what} at {center}: {misses} of {rays} missed (naive Möller–Trumbore: {naive})");
    assert_eq!(
        misses, 0,
        "{what} at {center}: 0 of {rays} rays may fall through"
    );
}

#[test]
fn case_04_shared_edges_are_watertight() {
    for (center, size) in [(Vec3A::new(0.3, 0.2, 0.1), 1.0), (FAR, 16.0)] {
        let counts = shared_edge_misses(center, size, 20_000, 4);
        assert_watertight("case 4, rays at the shared edge", center, counts);
    }
    // Mitsuba test10_embree_robust_flag: the unit quad rotated 90° about (1,1,1)/√3, 32×32
    // cosine-hemisphere rays at the midpoint of its diagonal (0.5, 0.5, 0); all must hit.
    let axis = DVec3::ONE.normalize();
    let rot = |p: DVec3| {
        // Rodrigues, 90°: p cos θ + (k × p) sin θ + k (k·p)(1 − cos θ), in f64, rounded once.
        (axis.cross(p) + axis * axis.dot(p)).as_vec3a()
    };
    let quad = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y].map(rot);
    let prims = [mesh_prim(&quad, &[[0, 1, 2], [0, 2, 3]], None)];
    let accel = Accel::build(&prims);
    let mid = rot(DVec3::new(0.5, 0.5, 0.0));
    let n = rot(DVec3::Z);
    let (t1, t2) = crate::shape::orthonormal_basis(n);
    let (mut missed, mut naive_missed) = (0, 0);
    for i in 0..32 {
        for j in 0..32 {
            let (u1, u2) = ((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
            let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
            let w = t1 * (r * phi.cos()) + t2 * (r * phi.sin()) + n * (1.0 - u1).sqrt();
            let ray = Ray::new(mid + w, -w).unwrap();
            missed += u32::from(accel.closest_hit(&ray, f32::INFINITY).is_none());
            let hit = [[0, 1, 2], [0, 2, 3]].iter().any(|f: &[usize; 3]| {
                naive::moller_trumbore(
                    ray.origin,
                    ray.dir,
                    quad[f[0]],
                    quad[f[1]],
                    quad[f[2]],
                    0.0,
                    f32::INFINITY,
                )
                .is_some()
            });
            naive_missed += u32::from(!hit);
        }
    }
    eprintln!("case 4 Mitsuba rotated quad: {missed} of 1024 missed (naive: {naive_missed})");
    assert_eq!(
        missed, 0,
        "case 4 (Mitsuba rotated quad): all 1024 edge-midpoint rays hit"
    );
}

/// Case 5 at one position: an 8-triangle fan around a shared vertex, rays aimed at the vertex
/// from both sides. Returns (illum misses, naive misses, rays).
pub(super) fn shared_vertex_misses(
    center: Vec3A,
    size: f32,
    rays: usize,
    seed: u64,
) -> (u64, u64, u64) {
    let mut rng = SplitMix(seed);
    let (mut misses, mut naive_misses, mut counted) = (0, 0, 0);
    while (counted as usize) < rays {
        let (e1, e2, n) = random_frame(&mut rng);
        let mut verts = vec![center];
        for k in 0..8 {
            let a = k as f32 / 8.0 * std::f32::consts::TAU;
            verts.push(center + (e1 * a.cos() + e2 * a.sin()) * size);
        }
        let faces: Vec<[u32; 3]> = (0..8).map(|k| [0, 1 + k, 1 + (k + 1) % 8]).collect();
        let accel = Accel::build(&[mesh_prim(&verts, &faces, None)]);
        for _ in 0..250 {
            let w = rng.unit();
            if w.dot(n).abs() < 0.05 {
                continue;
            }
            let origin = center + w * (5.0 * size);
            let Some(ray) = Ray::new(origin, center - origin) else {
                continue;
            };
            // f64 reference: where the ray meets the fan's plane, well inside the fan (the
            // octagon's inscribed radius is 0.92·size).
            let (o, d, c, nn) = (d64(ray.origin), d64(ray.dir), d64(center), d64(n));
            let t = (c - o).dot(nn) / d.dot(nn);
            if !(t > 0.0 && (o + d * t - c).length() < 0.5 * f64::from(size)) {
                continue;
            }
            counted += 1;
            misses += u64::from(accel.closest_hit(&ray, f32::INFINITY).is_none());
            let hit = faces.iter().any(|f| {
                let p = f.map(|i| verts[i as usize]);
                naive::moller_trumbore(ray.origin, ray.dir, p[0], p[1], p[2], 0.0, f32::INFINITY)
                    .is_some()
            });
            naive_misses += u64::from(!hit);
        }
    }
    (misses, naive_misses, counted)
}

/// Rays from inside a closed icosphere (level 3) at `center`: random directions and directions
/// at its vertices. Returns (misses, rays).
pub(super) fn closed_icosphere_misses(
    center: Vec3A,
    radius: f32,
    rays: usize,
    seed: u64,
) -> (u64, u64) {
    let (verts, faces, _) = icosphere(3, center, radius);
    let accel = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let mut rng = SplitMix(seed);
    let mut misses = 0;
    for k in 0..rays {
        let origin = center + rng.unit() * (0.5 * radius * rng.f32());
        let to = if k % 2 == 0 {
            verts[(rng.next_u64() % verts.len() as u64) as usize]
        } else {
            origin + rng.unit()
        };
        let ray = Ray::new(origin, to - origin).unwrap();
        misses += u64::from(accel.closest_hit(&ray, f32::INFINITY).is_none());
    }
    (misses, rays as u64)
}

#[test]
fn case_05_shared_vertices_are_watertight() {
    for (center, size) in [(Vec3A::new(0.3, 0.2, 0.1), 1.0), (FAR, 16.0)] {
        let counts = shared_vertex_misses(center, size, 10_000, 5);
        assert_watertight(
            "case 5, rays at a fan's vertex from both sides",
            center,
            counts,
        );
        let (m, n) = closed_icosphere_misses(center, 10.0 * size, 10_000, 55);
        eprintln!("case 5 closed icosphere at {center}: {m} of {n} interior rays missed");
        assert_eq!(
            m, 0,
            "case 5 at {center}: 0 interior rays (random, vertex-aimed) may escape a closed mesh"
        );
    }
    // The unit case: triangle (0,0,0),(1,0,0),(0,1,0), rays from (0,0,−1) and (0.5,0,−1) along
    // +z hit at t = 1 (obvhs's Möller–Trumbore sees u or v = −0.0 and misses).
    let tri = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
    let accel = Accel::build(&[mesh_prim(&tri, &[[0, 1, 2]], None)]);
    for o in [Vec3A::new(0.0, 0.0, -1.0), Vec3A::new(0.5, 0.0, -1.0)] {
        let ray = Ray::new(o, Vec3A::Z).unwrap();
        let t = accel.closest_hit(&ray, f32::INFINITY).map(|h| h.t);
        let naive = naive::moller_trumbore(o, Vec3A::Z, tri[0], tri[1], tri[2], 0.0, f32::INFINITY);
        eprintln!("case 5 unit triangle from {o}: illum t = {t:?}, naive t = {naive:?}");
        assert_eq!(
            t,
            Some(1.0),
            "case 5: the ray from {o} along +z hits the vertex/edge at t = 1"
        );
    }
}
