//! Hard cases of the shapes and spawned rays (docs/robustness.md cases 1, 2, 3, 17, 18 and 22):
//! each asserts its pass criterion against an f64 reference from the same f32 inputs and prints
//! the figure the naive f32 form (`test_support::naive`) gets on the same input.

use super::{Plane, Shape, Sphere, Triangle};
use crate::test_support::{SplitMix, Stream, d64, naive, proptest_config, sphere_ref};
use illum_math::spawn::{MIN_SPAWN_OFFSET, spawn_ray, spawn_ray_to};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;

const SCALES: [f32; 4] = [1.0, 1e2, 1e4, 1e6];

/// Re-hits of rays spawned from hits on `shape`: 16 front-hemisphere rays per hit plus one
/// spawn-to a random front-side point. Returns (robust re-hits, naive tmin=1e-4 re-hits, rays).
pub(crate) fn self_hits(
    shape: &Shape,
    centre: Vec3A,
    size: f32,
    rng: &mut SplitMix,
    primaries: usize,
) -> (u64, u64, u64) {
    let (mut robust, mut naive_hits, mut rays) = (0, 0, 0);
    for _ in 0..primaries {
        let origin = centre + rng.unit() * (10.0 * size);
        let target = centre + rng.unit() * (0.5 * size);
        let Some(ray) = Ray::new(origin, target - origin) else {
            continue;
        };
        let Some(h) = shape.intersect(&ray, f32::INFINITY) else {
            continue;
        };
        let g = shape.surface(&ray, h);
        // Front side: the side the primary ray came from.
        let n = if shape.front_face(&ray, &h, g.geom_normal) {
            g.geom_normal
        } else {
            -g.geom_normal
        };
        for k in 0..17 {
            rays += 1;
            let (spawned, t_max, intended) = if k < 16 {
                let w = rng.hemisphere(n);
                (
                    spawn_ray(g.point, g.point_error, g.geom_normal, w).unwrap(),
                    f32::INFINITY,
                    w,
                )
            } else {
                // A front-side point at least 45° above the tangent plane: far enough above it
                // that rounding the target onto the f32 grid cannot move it to the other side.
                let to = g.point + (n + rng.hemisphere(n)).normalize() * size;
                let (r, t) = spawn_ray_to(g.point, g.point_error, g.geom_normal, to).unwrap();
                (r, t, to - g.point)
            };
            // Case 1: a sphere re-hit counts only when f64 says it is impossible —
            // the spawned origin is outside and the ray moves away from the centre — or when the
            // spawned origin was left inside. (At |c| = 1e6 a unit sphere is 32 ulps across: its
            // f32 normal may tilt a "front" direction into the sphere, and such a ray really does
            // hit it.) Planes and triangles: any hit is a re-hit.
            let failed = match shape {
                Shape::Sphere(s) => {
                    // A spawn-to target rounded onto the f32 grid can land behind the tangent
                    // plane: that ray is meant to go inside, and hitting the far side is right.
                    let aimed_in = d64(intended).dot(d64(g.point) - d64(s.center)) < 0.0;
                    let oc = d64(spawned.origin) - d64(s.center);
                    let outside = oc.length() > f64::from(s.radius);
                    let hit = shape.intersect(&spawned, t_max).is_some();
                    let impossible = oc.dot(d64(spawned.dir)) >= 0.0
                        || sphere_ref(&spawned, s.center, s.radius).is_none();
                    !aimed_in && (!outside || (hit && impossible))
                }
                _ => shape.intersect(&spawned, t_max).is_some(),
            };
            if failed {
                robust += 1;
            }
            let naive_t = match shape {
                Shape::Sphere(s) => {
                    naive::sphere_hit(g.point, spawned.dir, s.center, s.radius, 1e-4)
                }
                Shape::Plane(p) => naive::plane_hit(g.point, spawned.dir, p.normal, p.offset, 1e-4),
                Shape::Triangle(t) => {
                    naive::moller_trumbore(g.point, spawned.dir, t.p0, t.p1, t.p2, 1e-4, t_max)
                }
                // Parametric surfaces have no naive counterpart here (their own tests cover
                // self-hits in `shape::parametric::tests`).
                Shape::Parametric(_) | Shape::Mesh(_) => None,
            };
            if naive_t.is_some_and(|t| t < t_max) {
                naive_hits += 1;
            }
        }
    }
    (robust, naive_hits, rays)
}

#[test]
fn case_01_spawned_rays_never_rehit_their_surface() {
    let mut rng = SplitMix(1);
    for scale in SCALES {
        let c = Vec3A::new(scale, -0.5 * scale, 0.25 * scale) / Vec3A::new(1.0, 1.0, 1.0).length();
        let sphere = Shape::Sphere(Sphere::new(c, 1.0).unwrap());
        let n = Vec3A::new(1.0, 2.0, 3.0).normalize();
        let plane = Shape::Plane(Plane::from_normal_offset(n, n.dot(c)).unwrap());
        let mut report = Vec::new();
        for (name, shape, size) in [("sphere", sphere, 1.0), ("plane", plane, 1.0)] {
            let (robust, naive, rays) = self_hits(&shape, c, size, &mut rng, 1500);
            report.push(format!(
                "{name}: naive {:.3}%",
                100.0 * naive as f64 / rays as f64
            ));
            assert_eq!(
                robust, 0,
                "case 1 ({name} at |c| = {scale:e}): 0 re-hits of {rays} spawned rays required"
            );
        }
        // Random triangles of size 1–10.
        let (mut robust, mut naive, mut rays) = (0, 0, 0);
        for _ in 0..300 {
            let size = rng.range(1.0, 10.0);
            let p0 = c + rng.unit() * size;
            let tri = Triangle::new(p0, p0 + rng.unit() * size, p0 + rng.unit() * size);
            let Some(tri) = tri else { continue };
            let centroid = (tri.p0 + tri.p1 + tri.p2) / 3.0;
            let (r, nv, n) = self_hits(&Shape::Triangle(tri), centroid, size * 0.3, &mut rng, 5);
            robust += r;
            naive += nv;
            rays += n;
        }
        report.push(format!(
            "triangle: naive {:.3}%",
            100.0 * naive as f64 / rays as f64
        ));
        assert_eq!(
            robust, 0,
            "case 1 (triangles at |c| = {scale:e}): 0 re-hits of {rays} spawned rays required"
        );
        eprintln!("case 1 |c| = {scale:e}: {}", report.join(", "));
    }
}

#[test]
fn case_02_grazing_light_causes_no_acne_on_a_plane() {
    let mut rng = SplitMix(2);
    let n = Vec3A::new(1.0, 2.0, 3.0).normalize();
    let (t1, _) = crate::shape::orthonormal_basis(n);
    for scale in SCALES {
        let c = Vec3A::new(0.6, -0.3, 0.5).normalize() * scale;
        let plane = Plane::from_normal_offset(n, n.dot(c)).unwrap();
        let shape = Shape::Plane(plane);
        for angle in [80.0f32, 85.0, 88.0, 89.0, 89.9] {
            // Light direction (toward the light) `angle` degrees off the normal.
            let a = angle.to_radians();
            let l = (n * a.cos() + t1 * a.sin()).normalize();
            let (mut acne, mut naive, mut total) = (0, 0, 0);
            for _ in 0..2000 {
                let eye = c + n * (2.0 + scale * 1e-3) + rng.unit() * 0.5;
                let target = c + rng.unit() * 3.0;
                let Some(ray) = Ray::new(eye, target - eye) else {
                    continue;
                };
                let Some(h) = shape.intersect(&ray, f32::INFINITY) else {
                    continue;
                };
                let g = shape.surface(&ray, h);
                total += 1;
                let shadow = spawn_ray(g.point, g.point_error, g.geom_normal, l).unwrap();
                if shape.intersect(&shadow, f32::INFINITY).is_some() {
                    acne += 1;
                }
                if naive::plane_hit(g.point, l, plane.normal, plane.offset, 1e-4).is_some() {
                    naive += 1;
                }
            }
            assert!(total > 1000);
            assert_eq!(
                acne, 0,
                "case 2 (|p| = {scale:e}, light {angle}° off the normal): 0 self-shadowed plane points required"
            );
            if angle == 85.0 {
                eprintln!(
                    "case 2 |p| = {scale:e} at 85°: naive tmin=1e-4 acne {:.2}%",
                    100.0 * naive as f64 / total as f64
                );
            }
        }
    }
}

#[test]
fn case_03_thin_occluder_shadows_whenever_the_gap_exceeds_the_offset() {
    let mut rng = SplitMix(3);
    for scale in [1.0f32, 1e4, 1e6] {
        let base = Vec3A::new(scale, 0.0, scale);
        let receiver = Shape::Plane(Plane::from_normal_offset(Vec3A::Y, 0.0).unwrap());
        for gap in [1e-3f32, 1e-2, 1e-1] {
            // A quad (two triangles) of 4×4 units at height `gap` above the receiver.
            let y = gap;
            let q = [
                base + Vec3A::new(-2.0, y, -2.0),
                base + Vec3A::new(2.0, y, -2.0),
                base + Vec3A::new(2.0, y, 2.0),
                base + Vec3A::new(-2.0, y, 2.0),
            ];
            let quad = [
                Triangle::new(q[0], q[1], q[2]).unwrap(),
                Triangle::new(q[0], q[2], q[3]).unwrap(),
            ];
            let actual_gap = f64::from(q[0].y); // f32-rounded occluder height
            let (mut tested, mut leaks) = (0, 0);
            let mut max_offset = 0.0f64;
            for _ in 0..500 {
                let target = base + Vec3A::new(rng.range(-1.0, 1.0), 0.0, rng.range(-1.0, 1.0));
                let eye = target + Vec3A::new(3.0, 5.0, 0.5); // looking in under the quad's edge
                let Some(ray) = Ray::new(eye, target - eye) else {
                    continue;
                };
                let Some(h) = receiver.intersect(&ray, f32::INFINITY) else {
                    continue;
                };
                let g = receiver.surface(&ray, h);
                let light = g.point + Vec3A::new(0.1, 10.0, -0.2);
                let (s, t_max) =
                    spawn_ray_to(g.point, g.point_error, g.geom_normal, light).unwrap();
                let offset = f64::from((s.origin - g.point).y);
                max_offset = max_offset.max(offset);
                if actual_gap <= offset {
                    continue; // the occluder is inside the offset: not a leak by definition
                }
                // Does f64 say the segment passes through the quad's interior (away from edges)?
                let inside = (g.point - base).abs().max_element() < 1.9;
                if !inside {
                    continue;
                }
                tested += 1;
                let blocked = quad.iter().any(|t| t.intersect(&s, t_max).is_some());
                if !blocked {
                    leaks += 1;
                }
            }
            if actual_gap > max_offset {
                assert!(tested > 100, "enough rays under the occluder");
            }
            assert_eq!(
                leaks, 0,
                "case 3 (|p| = {scale:e}, gap {gap:e}, applied offset ≤ {max_offset:e}): shadowed whenever the gap exceeds the offset"
            );
            eprintln!(
                "case 3 |p| = {scale:e} gap {gap:e}: {tested} rays tested, applied offset ≤ {max_offset:.3e}"
            );
        }
    }
}

proptest! {
    #![proptest_config(proptest_config(512))]

    #[test]
    fn case_17_nan_and_inf_rays_are_rejected_or_miss(
        o in prop::array::uniform3(prop::num::f32::ANY),
        d in prop::array::uniform3(prop::num::f32::ANY),
    ) {
        let ray = Ray::new(Vec3A::from(o), Vec3A::from(d));
        let finite = Vec3A::from(o).is_finite() && Vec3A::from(d).is_finite();
        if !finite {
            prop_assert!(ray.is_none(), "case 17: a ray with a NaN/inf component is rejected by construction");
        }
        if let Some(ray) = ray {
            prop_assert!(ray.dir.is_finite() && (ray.dir.length() - 1.0).abs() < 1e-5, "case 17: valid rays are unit");
            let shapes = [
                Shape::Sphere(Sphere::new(Vec3A::ZERO, 1.0).unwrap()),
                Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
                Shape::Triangle(Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::Y).unwrap()),
            ];
            for s in shapes {
                if let Some(h) = s.intersect(&ray, f32::INFINITY) {
                    prop_assert!(h.t.is_finite() && h.t > 0.0, "case 17: any hit has a finite positive t");
                    let g = s.surface(&ray, h);
                    prop_assert!(g.geom_normal.is_finite(), "case 17: finite normal");
                }
            }
        }
    }

    #[test]
    fn case_17_garbage_triangles_never_produce_nan(
        bits in prop::array::uniform9(any::<u32>()),
        o in prop::array::uniform3(-10.0f32..10.0),
        d in prop::array::uniform3(-1.0f32..1.0),
    ) {
        let v: Vec<f32> = bits.iter().map(|b| f32::from_bits(*b)).collect();
        let p = [Vec3A::new(v[0], v[1], v[2]), Vec3A::new(v[3], v[4], v[5]), Vec3A::new(v[6], v[7], v[8])];
        match Triangle::new(p[0], p[1], p[2]) {
            None => {}
            Some(t) => {
                prop_assert!(p.iter().all(|q| q.is_finite()), "case 17: non-finite vertices are rejected");
                if let Some(ray) = Ray::new(Vec3A::from(o), Vec3A::from(d))
                    && let Some(h) = t.intersect(&ray, f32::INFINITY)
                {
                    prop_assert!(h.t.is_finite(), "case 17: garbage triangle hit has finite t");
                    prop_assert!(t.surface(h).geom_normal.is_finite(), "case 17: finite normal");
                }
            }
        }
    }
}

#[test]
fn case_18_exact_zeros_and_denormals() {
    let plane = Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap());
    let mut rng = SplitMix(18);
    for _ in 0..2000 {
        // Hits within 1/32 of the origin, many exactly on axis.
        let x = if rng.f32() < 0.3 {
            0.0
        } else {
            rng.range(-1.0 / 32.0, 1.0 / 32.0) * rng.f32().powi(8)
        };
        let z = if rng.f32() < 0.3 {
            0.0
        } else {
            rng.range(-1.0 / 32.0, 1.0 / 32.0) * 1e-30
        };
        let target = Vec3A::new(x, 0.0, z);
        let eye = Vec3A::new(0.3, 2.0, 0.1);
        let ray = Ray::new(eye, target - eye).unwrap();
        let h = plane
            .intersect(&ray, f32::INFINITY)
            .expect("plane below the eye is hit");
        let g = plane.surface(&ray, h);
        for _ in 0..4 {
            let w = rng.hemisphere(Vec3A::Y);
            let s = spawn_ray(g.point, g.point_error, g.geom_normal, w).unwrap();
            let step = (s.origin - g.point).dot(Vec3A::Y);
            assert!(
                step >= MIN_SPAWN_OFFSET,
                "case 18: origin moves by a normal-sized step (≥ {MIN_SPAWN_OFFSET:e}), moved {step:e}"
            );
            assert!(s.origin.y.is_normal(), "case 18: never a subnormal offset");
            assert!(
                plane.intersect(&s, f32::INFINITY).is_none(),
                "case 18: no re-hit at {target}"
            );
        }
    }
}

#[test]
fn case_22_signed_zero_directions_hit_as_positive_zero() {
    let tri = Shape::Triangle(
        Triangle::new(
            Vec3A::new(-1.0, -1.0, -3.0),
            Vec3A::new(1.0, -1.0, -3.0),
            Vec3A::new(0.0, 1.0, -3.0),
        )
        .unwrap(),
    );
    let s = Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.0, -3.0), 1.0).unwrap());
    let p = Shape::Plane(Plane::from_equation(0.0, 0.0, 1.0, 3.0).unwrap());
    for shape in [tri, s, p] {
        let pos = Ray::new(Vec3A::ZERO, Vec3A::new(0.0, 0.0, -1.0)).unwrap();
        let neg = Ray::new(Vec3A::ZERO, Vec3A::new(-0.0, -0.0, -1.0)).unwrap();
        assert_eq!(
            pos.dir.to_array().map(f32::to_bits),
            neg.dir.to_array().map(f32::to_bits),
            "case 22: −0.0 normalised away"
        );
        assert_eq!(
            shape.intersect(&pos, f32::INFINITY),
            shape.intersect(&neg, f32::INFINITY),
            "case 22: −0.0 hits exactly as +0.0"
        );
        assert!(shape.intersect(&pos, f32::INFINITY).is_some());
    }
}
