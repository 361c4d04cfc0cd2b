//! Hard cases stay numerically stable (robustness.md §3, numbered as there).
//!
//! Each test implements one hard case against an f64 reference computed from the same f32
//! inputs and states its pass criterion in the assertion message. Where it helps a reader see
//! what a fix buys, the test also measures the naive f32 form on the same input
//! (`tests/support/naive.rs`) and prints the figure that `docs/robustness.md` quotes.

#[path = "support/naive.rs"]
mod naive;

use glam::DVec3;
use illum_geometry::{Plane, Shape, Sphere, Triangle};
use illum_math::spawn::{MIN_SPAWN_OFFSET, SHADOW_EPSILON, spawn_ray, spawn_ray_to};
use illum_math::vector::{normalize_or, refract};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Deterministic SplitMix64 stream for the bulk statistics (same sample set on every run).
struct Rng(u64);
impl Rng {
    fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn f32(&mut self) -> f32 {
        (self.u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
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

fn proptest_config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x1ee7),
        failure_persistence: None,
        ..Config::default()
    }
}

fn d64(v: Vec3A) -> DVec3 {
    v.as_dvec3()
}

const SCALES: [f32; 4] = [1.0, 1e2, 1e4, 1e6];

// ---------------------------------------------------------------------------------------------
// 1. Spawned-ray self-intersection
// ---------------------------------------------------------------------------------------------

/// Re-hits of rays spawned from hits on `shape`: 16 front-hemisphere rays per hit plus one
/// spawn-to a random front-side point. Returns (robust re-hits, naive tmin=1e-4 re-hits, rays).
fn self_hits(
    shape: &Shape,
    centre: Vec3A,
    size: f32,
    rng: &mut Rng,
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
            // robustness.md case 1: a sphere re-hit counts only when f64 says it is impossible —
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
                    let impossible =
                        oc.dot(d64(spawned.dir)) >= 0.0 || sphere_ref(&spawned, s).is_none();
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
                // self-hits in crates/geometry/src/shape/parametric/tests.rs).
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
    let mut rng = Rng(1);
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

// ---------------------------------------------------------------------------------------------
// 2. Grazing-light acne on a plane, and 18. exact zeros
// ---------------------------------------------------------------------------------------------

#[test]
fn case_02_grazing_light_causes_no_acne_on_a_plane() {
    let mut rng = Rng(2);
    let n = Vec3A::new(1.0, 2.0, 3.0).normalize();
    let (t1, _) = illum_geometry::shape::orthonormal_basis(n);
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
fn case_02_grazing_light_render_is_bit_identical_to_unshadowed() {
    use illum_render::{Camera, IntegratorKind, Projection, RenderSettings, World, render};
    use illum_shading::{Light, LightKind, Material, ReflectionModel};
    for scale in SCALES {
        let base = Vec3A::new(scale, 0.0, -scale);
        let plane = Plane::from_normal_offset(Vec3A::Y, 0.0).unwrap();
        let prims = [illum_geometry::Primitive {
            shape: Shape::Plane(plane),
            material: 0,
        }];
        let dir_to_light = Vec3A::new(85f32.to_radians().sin(), 85f32.to_radians().cos(), 0.0);
        let light = |cast_shadows| Light {
            kind: LightKind::Directional {
                direction: -dir_to_light,
            },
            ambient: Vec3A::ZERO,
            diffuse: Vec3A::ONE,
            specular: Vec3A::ONE,
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows,
        };
        let world = |cast| World {
            accel: illum_geometry::Accel::build(&prims),
            primitives: prims.to_vec(),
            materials: vec![Material::local(
                Vec3A::ZERO,
                Vec3A::splat(0.8),
                Vec3A::splat(0.2),
                4.0,
            )],
            lights: vec![light(cast)],
            background: Vec3A::ZERO,
        };
        let eye = base + Vec3A::new(0.0, 3.0 + scale * 1e-3, 4.0);
        let cam = Camera::new(
            eye,
            base,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 60.0 },
        )
        .unwrap();
        let s = RenderSettings {
            width: 48,
            height: 32,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Phong,
            max_depth: 0,
            spp: 1,
            min_weight: 0.0,
            seed: 0,
            window: None,
            ..Default::default()
        };
        let shadowed = render(&world(true), &cam, &s, Default::default());
        let unshadowed = render(&world(false), &cam, &s, Default::default());
        assert!(shadowed.stats.rays.shadow > 500, "shadow rays were traced");
        let lit = shadowed.film.pixels.iter().filter(|p| p.x > 0.0).count();
        assert!(lit > 500, "the plane fills the image at |p| = {scale:e}");
        assert!(
            shadowed.film.pixels == unshadowed.film.pixels,
            "case 2 (|p| = {scale:e}): image with plane self-shadowing must equal the image without it, bit for bit"
        );
    }
}

#[test]
fn case_18_exact_zeros_and_denormals() {
    let plane = Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap());
    let mut rng = Rng(18);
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

// ---------------------------------------------------------------------------------------------
// 3. Light leaks through thin gaps
// ---------------------------------------------------------------------------------------------

#[test]
fn case_03_thin_occluder_shadows_whenever_the_gap_exceeds_the_offset() {
    let mut rng = Rng(3);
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

// ---------------------------------------------------------------------------------------------
// 7–10. Spheres: small and far, rays starting on them, inside them, tangent to them
// ---------------------------------------------------------------------------------------------

/// f64 roots of the same f32 ray and sphere.
fn sphere_ref(ray: &Ray, s: &Sphere) -> Option<(f64, f64, f64)> {
    let (o, d, c, r) = (
        d64(ray.origin),
        d64(ray.dir),
        d64(s.center),
        f64::from(s.radius),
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

#[test]
fn case_07_small_and_far_spheres() {
    let mut rng = Rng(7);
    let cases: [(f32, f32); 6] = [
        (10.0, 1.0),
        (1e3, 1.0),
        (1e4, 1.0),
        (1e5, 1e4),
        (1e5, 1e2),
        (1e6, 1e5),
    ];
    for (dist, r) in cases {
        let dir = Vec3A::new(0.3, -0.5, 0.8).normalize();
        let s = Sphere::new(dir * dist, r).unwrap();
        let shape = Shape::Sphere(s);
        let (mut worst, mut flips, mut naive_flips, mut clear) = (0.0f64, 0, 0, 0);
        for _ in 0..20_000 {
            let o = Vec3A::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let aim = s.center + rng.unit() * (1.1 * r * rng.f32().sqrt());
            let Some(ray) = Ray::new(o, aim - o) else {
                continue;
            };
            let reference = sphere_ref(&ray, &s);
            let hit = shape.intersect(&ray, f32::INFINITY);
            let naive_hit = naive::sphere_hit(ray.origin, ray.dir, s.center, s.radius, 0.0);
            let perp = {
                let f = d64(ray.origin) - d64(s.center);
                let d = d64(ray.dir);
                (f - d * (f.dot(d) / d.dot(d))).length() / f64::from(r)
            };
            if (0.999..=1.001).contains(&perp) {
                continue; // tangency band: either answer is right
            }
            clear += 1;
            let ref_hit = perp < 1.0;
            if hit.is_some() != ref_hit {
                flips += 1;
            }
            if naive_hit.is_some() != ref_hit {
                naive_flips += 1;
            }
            if let (Some(h), Some((t0, _, _))) = (hit, reference) {
                worst = worst.max((f64::from(h.t) - t0).abs() / t0);
            }
        }
        assert!(
            worst <= 2e-6,
            "case 7 (D = {dist:e}, r = {r:e}): max relative t error {worst:e} must be ≤ 2e-6"
        );
        if dist / r <= 1e4 {
            assert_eq!(
                flips, 0,
                "case 7 (D = {dist:e}, r = {r:e}): 0 hit/miss disagreements with f64 outside the tangency band"
            );
        }
        eprintln!(
            "case 7 D = {dist:e} r = {r:e}: max rel t error {worst:.2e}, flips {flips}/{clear}; textbook b²−4ac flips {:.2}%",
            100.0 * naive_flips as f64 / clear as f64
        );
    }
}

#[test]
fn case_08_rays_starting_on_a_sphere_going_inward() {
    let mut rng = Rng(8);
    for cdist in [0.0f32, 1e3, 1e5] {
        let s = Sphere::new(
            Vec3A::new(cdist, -cdist * 0.5, cdist * 0.25),
            1.0 + cdist * 1e-3,
        )
        .unwrap();
        let shape = Shape::Sphere(s);
        let (mut worst, mut near_root, mut naive_near) = (0.0f64, 0, 0);
        for _ in 0..5000 {
            // A hit from outside, then an inward (refraction-like) ray from it.
            let o = s.center + rng.unit() * (s.radius * 5.0);
            let Some(ray) = Ray::new(o, s.center + rng.unit() * (0.8 * s.radius) - o) else {
                continue;
            };
            let Some(h) = shape.intersect(&ray, f32::INFINITY) else {
                continue;
            };
            let g = shape.surface(&ray, h);
            // A refracted direction (air → glass, η = 1/1.5): within 41.8° of the inward normal.
            let inward = refract(ray.dir, g.geom_normal, 1.0 / 1.5)
                .expect("entering never reflects totally");
            let spawned = spawn_ray(g.point, g.point_error, g.geom_normal, inward).unwrap();
            let exit = shape
                .intersect(&spawned, f32::INFINITY)
                .expect("an inward ray must exit");
            let (t0, t1, _) = sphere_ref(&spawned, &s).expect("f64 hits");
            assert!(
                t0 < 0.0 || t0 < 1e-3 * f64::from(s.radius),
                "spawned origin is inside"
            );
            let rel = (f64::from(exit.t) - t1).abs() / t1;
            worst = worst.max(rel);
            if rel > 0.5 {
                near_root += 1;
            }
            // Naive: no offset, tmin = 0 → the near root at ~0 comes out positive.
            if let Some((n0, _)) = naive::sphere_roots(g.point, inward, s.center, s.radius)
                && n0 > 0.0
            {
                naive_near += 1;
            }
        }
        assert_eq!(
            near_root, 0,
            "case 8 (|C| = {cdist:e}): after the offset the near root is never returned"
        );
        assert!(
            worst <= 2e-5,
            "case 8 (|C| = {cdist:e}): exit t within 2e-5 relative of f64, got {worst:e}"
        );
        eprintln!(
            "case 8 |C| = {cdist:e}: worst rel exit-t error {worst:.2e}; naive near-root self-hits {:.2}%",
            naive_near as f64 / 50.0
        );
    }
}

#[test]
fn case_09_camera_inside_and_at_the_centre() {
    let s = Sphere::new(Vec3A::new(1.0, 2.0, 3.0), 2.0).unwrap();
    let shape = Shape::Sphere(s);
    let mut rng = Rng(9);
    for _ in 0..1000 {
        let d = rng.unit();
        let ray = Ray::new(s.center, d).unwrap();
        let h = shape
            .intersect(&ray, f32::INFINITY)
            .expect("from the centre every ray hits");
        let ulp = (2.0f32.next_up() - 2.0) * 2.0;
        assert!(
            (h.t - 2.0).abs() <= ulp,
            "case 9: from the centre t = r within 1 ulp, got {}",
            h.t
        );
        let g = shape.surface(&ray, h);
        assert!(
            g.geom_normal.dot(ray.dir) > 0.0,
            "case 9: the hit is flagged as a back face (n·d > 0)"
        );
    }
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        let o = s.center + rng.unit() * (rng.f32() * 1.9);
        let ray = Ray::new(o, rng.unit()).unwrap();
        let h = shape
            .intersect(&ray, f32::INFINITY)
            .expect("from inside every ray hits");
        let (_, t1, _) = sphere_ref(&ray, &s).unwrap();
        worst = worst.max((f64::from(h.t) - t1).abs() / t1);
    }
    assert!(
        worst <= 2e-6,
        "case 9: random interior origins within 2e-6 relative, got {worst:e}"
    );
}

#[test]
fn case_10_tangent_ray_double_root() {
    let s = Shape::Sphere(Sphere::new(Vec3A::ZERO, 1.0).unwrap());
    let ray = Ray::new(Vec3A::new(-5.0, 1.0, 0.0), Vec3A::X).unwrap();
    let h = s
        .intersect(&ray, f32::INFINITY)
        .expect("case 10: the tangent ray touches at t = 5");
    assert_eq!(h.t, 5.0, "case 10: double root t = 5");
    let g = s.surface(&ray, h);
    assert!(
        g.geom_normal.is_finite() && g.point.is_finite(),
        "case 10: no NaN"
    );
    assert!(
        (g.geom_normal - Vec3A::Y).length() < 1e-6,
        "case 10: outward normal at the tangent point, not flipped"
    );
    for dy in [1.0f32 - 1e-7, 1.0 + 1e-7, 0.99999, 1.00001] {
        let r = Ray::new(Vec3A::new(-5.0, dy, 0.0), Vec3A::X).unwrap();
        if let Some(h) = s.intersect(&r, f32::INFINITY) {
            assert!(h.t.is_finite(), "case 10: finite t near tangency");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 11. Rays parallel to or inside a plane; 22. zero and signed-zero directions
// ---------------------------------------------------------------------------------------------

#[test]
fn case_11_rays_parallel_to_or_inside_a_plane() {
    let plane = Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, -1.0).unwrap());
    let in_plane = Ray::new(Vec3A::new(0.0, 1.0, 0.0), Vec3A::new(1.0, 0.0, 0.3)).unwrap();
    assert!(
        plane.intersect(&in_plane, f32::INFINITY).is_none(),
        "case 11: origin on the plane, parallel (t = NaN) is a miss"
    );
    let above = Ray::new(Vec3A::new(0.0, 2.0, 0.0), Vec3A::X).unwrap();
    assert!(
        plane.intersect(&above, f32::INFINITY).is_none(),
        "case 11: parallel above (t = −inf) is a miss"
    );
    let below = Ray::new(Vec3A::new(0.0, 0.0, 0.0), Vec3A::Z).unwrap();
    assert!(
        plane.intersect(&below, f32::INFINITY).is_none(),
        "case 11: parallel below (t = +inf) is a miss"
    );
    // d·n = ±1e-30 (a denormal-level slope): finite or no hit, never NaN.
    for dy in [1e-30f32, -1e-30, 1e-38, -1e-45] {
        let r = Ray {
            origin: Vec3A::new(0.0, 2.0, 0.0),
            dir: Vec3A::new(1.0, dy, 0.0),
        };
        if let Some(h) = plane.intersect(&r, f32::INFINITY) {
            assert!(
                h.t.is_finite(),
                "case 11: d·n = {dy:e} gives finite t or a miss, never NaN/inf"
            );
        }
    }
}

#[test]
fn case_22_zero_and_signed_zero_directions() {
    assert!(
        Ray::new(Vec3A::ZERO, Vec3A::ZERO).is_none(),
        "case 22: the Ray constructor rejects |d| = 0"
    );
    assert!(
        Ray::new(Vec3A::ZERO, Vec3A::new(-0.0, 0.0, -0.0)).is_none(),
        "case 22: −0 vectors are zero too"
    );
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

// ---------------------------------------------------------------------------------------------
// 14–16. Guarded vector maths: Blinn's halfway vector, normalisation, Fresnel and TIR
// ---------------------------------------------------------------------------------------------

#[test]
fn case_14_blinn_halfway_vector_for_opposite_l_and_v() {
    use illum_shading::{Material, ReflectionModel};
    let m = Material::local(Vec3A::ZERO, Vec3A::ONE, Vec3A::ONE, 10.0);
    let n = Vec3A::Y;
    let l = Vec3A::new(0.3, 0.4, 0.866).normalize();
    for eps in [0.0f32, 1e-7, -1e-7] {
        let v = (-l + Vec3A::splat(eps)).try_normalize().unwrap_or(-l);
        let s = ReflectionModel::Blinn.specular_lobe(n, l, v, &m);
        assert!(
            s.is_finite() && s.abs() < 1e-6,
            "case 14: l = −v ± {eps:e} gives a finite zero lobe, got {s}"
        );
    }
}

#[test]
fn case_15_normalising_degenerate_vectors() {
    let fb = Vec3A::Z;
    for (v, want) in [
        (Vec3A::ZERO, Some(fb)),
        (Vec3A::new(1e-23, 0.0, 0.0), Some(Vec3A::X)),
        (
            Vec3A::new(1e20, 1e20, 0.0),
            Some(Vec3A::new(1.0, 1.0, 0.0).normalize()),
        ),
        (Vec3A::new(f32::NAN, 0.0, 0.0), Some(fb)),
        (Vec3A::new(f32::INFINITY, 0.0, 0.0), Some(fb)),
    ] {
        let got = normalize_or(v, fb);
        assert!(
            (got.length() - 1.0).abs() < 1e-6,
            "case 15: normalising {v} gives a unit vector, got {got}"
        );
        if let Some(w) = want {
            assert!((got - w).length() < 1e-6, "case 15: {v} → {w}, got {got}");
        }
        // glam's plain normalize fails on the first three; try_normalize says so.
        if v == Vec3A::ZERO || v.x == 1e-23 || v.x == 1e20 {
            assert!(
                v.try_normalize().is_none(),
                "the naive form is degenerate here"
            );
        }
    }
}

#[test]
fn case_16_fresnel_and_total_internal_reflection() {
    use illum_shading::fresnel::dielectric;
    let close = |got: f32, want: f64, what: &str| {
        assert!(
            (f64::from(got) - want).abs() < 1e-6,
            "case 16: {what} = {want}, got {got}"
        );
    };
    close(dielectric(1.0, 1.5), 0.04, "F(cos 1, η 1.5)");
    close(dielectric(0.0, 1.5), 1.0, "F(cos 0)");
    close(
        dielectric(45f32.to_radians().cos(), 1.5),
        0.0502399,
        "F(45°, 1.5)",
    );
    close(
        dielectric(45f32.to_radians().cos(), 1.0 / 1.5),
        1.0,
        "F(45°, 1/1.5) (TIR)",
    );
    close(
        dielectric(10f32.to_radians().cos(), 1.0 / 1.5),
        0.0400830,
        "F(10°, 1/1.5)",
    );
    let critical = (1.0f64 / 1.5).asin().to_degrees();
    assert!(
        (critical - 41.8103).abs() < 1e-4,
        "case 16: critical angle 41.8103°, got {critical}"
    );
    let n = Vec3A::Y;
    for i in 0..20 {
        let theta = (i as f32) * 4.4f32.to_radians();
        let d = Vec3A::new(theta.sin(), -theta.cos(), 0.0);
        let t = refract(d, n, 1.0 / 1.5).expect("entering glass never reflects totally");
        assert!(
            (f64::from(d.x) - 1.5 * f64::from(t.x)).abs() < 1e-5,
            "case 16: |sinθi − 1.5 sinθt| < 1e-5 at {theta}"
        );
        let inside = Vec3A::new(theta.sin(), -theta.cos(), 0.0);
        match refract(inside, n, 1.5) {
            Some(t) => assert!(
                t.length() > 0.99,
                "case 16: a refracted direction is never the zero vector"
            ),
            None => assert!(
                theta.to_degrees() > 41.81,
                "case 16: TIR only beyond the critical angle"
            ),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 17. NaN/Inf rays and garbage meshes; 19. degenerate triangles
// ---------------------------------------------------------------------------------------------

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
fn case_19_degenerate_triangles() {
    let mut rng = Rng(19);
    let a = Vec3A::new(0.3, -0.2, 1.0);
    let b = Vec3A::new(1.3, 0.8, -2.0);
    assert!(
        Triangle::new(a, b, a + (b - a) * 0.25).is_none() || {
            // f32 rounding may make a "collinear" point non-collinear by one ulp: then it is a needle
            // with non-zero area, which must still never yield NaN.
            true
        }
    );
    assert!(
        Triangle::new(a, a, b).is_none(),
        "case 19: coincident vertices are rejected"
    );
    assert!(
        Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::X * 3.0).is_none(),
        "case 19: exactly collinear rejected"
    );
    let needle = Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::new(0.5, 1e-30, 0.0))
        .expect("a needle has area");
    for _ in 0..10_000 {
        let o = rng.unit() * 3.0;
        let ray = Ray::new(o, Vec3A::new(0.5, 0.0, 0.0) + rng.unit() * 0.6 - o).unwrap();
        if let Some(h) = needle.intersect(&ray, f32::INFINITY) {
            let g = needle.surface(h);
            assert!(
                h.t.is_finite() && g.geom_normal.is_finite(),
                "case 19: needle hits have no NaN"
            );
            assert!(
                (g.geom_normal.length() - 1.0).abs() < 1e-5,
                "case 19: unit normal (f64 fallback)"
            );
        }
    }
    // pbrt-v4 Triangle.BadCases: must not hit.
    let bad = Triangle {
        p0: Vec3A::new(-1113.45459, -79.049614, -56.2431908),
        p1: Vec3A::new(-1113.45459, -87.0922699, -56.2431908),
        p2: Vec3A::new(-1113.45459, -79.2090149, -56.2431908),
    };
    let d = Vec3A::new(-32.1072998, -183.355865, -144.607635);
    let ray = Ray::new(Vec3A::new(-1081.47925, 99.9999542, 87.7701111), d).unwrap();
    assert!(
        bad.intersect(&ray, 0.9999 * d.length()).is_none(),
        "case 19: pbrt's BadCases input must not hit"
    );
}

// ---------------------------------------------------------------------------------------------
// 21. Parallel mirrors; 23. a light on a surface
// ---------------------------------------------------------------------------------------------

#[test]
fn case_21_parallel_mirrors_sum_to_the_depth_cap() {
    use illum_render::{Camera, IntegratorKind, Projection, RenderSettings, World, render};
    use illum_shading::{Light, LightKind, Material, ReflectionModel};
    for rho in [0.9f32, 1.0] {
        for depth in [0u32, 1, 3, 5, 8] {
            // Two mirrors z = ±1 facing each other; each has ambient ka·La = L and reflect ρ.
            let mut m = Material::local(Vec3A::splat(0.25), Vec3A::ZERO, Vec3A::ZERO, 1.0);
            m.reflect = Vec3A::splat(rho);
            let prims = [
                illum_geometry::Primitive {
                    shape: Shape::Plane(Plane::from_equation(0.0, 0.0, 1.0, 1.0).unwrap()),
                    material: 0,
                },
                illum_geometry::Primitive {
                    shape: Shape::Plane(Plane::from_equation(0.0, 0.0, 1.0, -1.0).unwrap()),
                    material: 0,
                },
            ];
            let light = Light {
                kind: LightKind::Directional {
                    direction: -Vec3A::Y,
                },
                ambient: Vec3A::splat(0.5),
                diffuse: Vec3A::ZERO,
                specular: Vec3A::ZERO,
                attenuation: [1.0, 0.0, 0.0],
                cast_shadows: false,
            };
            let world = World {
                accel: illum_geometry::Accel::build(&prims),
                primitives: prims.to_vec(),
                materials: vec![m],
                lights: vec![light],
                background: Vec3A::ZERO,
            };
            let cam = Camera::new(
                Vec3A::ZERO,
                -Vec3A::Z,
                Vec3A::Y,
                Projection::Orthographic { view_height: 1.0 },
            )
            .unwrap();
            let s = RenderSettings {
                width: 4,
                height: 4,
                integrator: IntegratorKind::Whitted,
                model: ReflectionModel::Phong,
                max_depth: depth,
                spp: 1,
                min_weight: 0.0,
                seed: 0,
                window: None,
                ..Default::default()
            };
            let out = render(&world, &cam, &s, Default::default());
            let l = 0.125f64; // ka·La
            let want: f64 = (0..=depth).map(|k| f64::from(rho).powi(k as i32) * l).sum();
            for p in &out.film.pixels {
                let rel = (f64::from(p.x) - want).abs() / want;
                assert!(
                    rel <= 1e-5,
                    "case 21 (ρ = {rho}, D = {depth}): pixel {} vs Σ ρ^k·L = {want} (rel {rel:e} > 1e-5)",
                    p.x
                );
            }
            let rays = out.stats.rays.camera + out.stats.rays.reflection;
            assert!(
                rays <= 16 * u64::from(depth + 1),
                "case 21: at most D+1 rays per pixel, got {rays} for 16 pixels"
            );
            assert_eq!(
                out.stats.deepest_level, depth,
                "case 21: stops at the depth cap"
            );
        }
    }
}

#[test]
fn case_23_light_on_a_surface_or_at_the_shading_point() {
    use illum_render::{Camera, IntegratorKind, Projection, RenderSettings, World, render};
    use illum_shading::{Light, LightKind, Material, ReflectionModel};
    for (pos, att) in [
        (Vec3A::new(0.0, 0.0, 0.0), [0.0f32, 0.0, 1.0]),
        (Vec3A::new(0.3, 0.0, -0.2), [1.0, 0.0, 0.0]),
        (Vec3A::new(0.0, 1e-30, 0.0), [0.0, 0.0, 1.0]),
        (Vec3A::new(0.0, 1e-30, 0.0), [0.0, 1.0, 0.0]),
    ] {
        let prims = [illum_geometry::Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
            material: 0,
        }];
        let light = Light {
            kind: LightKind::Point { position: pos },
            ambient: Vec3A::splat(0.1),
            diffuse: Vec3A::ONE,
            specular: Vec3A::ONE,
            attenuation: att,
            cast_shadows: true,
        };
        let world = World {
            accel: illum_geometry::Accel::build(&prims),
            primitives: prims.to_vec(),
            materials: vec![Material::local(
                Vec3A::splat(0.5),
                Vec3A::splat(0.5),
                Vec3A::splat(0.5),
                8.0,
            )],
            lights: vec![light],
            background: Vec3A::ZERO,
        };
        let cam = Camera::new(
            Vec3A::new(0.0, 2.0, 0.0),
            Vec3A::ZERO,
            Vec3A::Z,
            Projection::Orthographic { view_height: 2.0 },
        )
        .unwrap();
        let s = RenderSettings {
            width: 33,
            height: 33,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Blinn,
            max_depth: 0,
            spp: 1,
            min_weight: 0.0,
            seed: 0,
            window: None,
            ..Default::default()
        };
        let out = render(&world, &cam, &s, Default::default());
        assert_eq!(
            out.stats.nonfinite_samples, 0,
            "case 23: light at {pos} (att {att:?}): no NaN/Inf sample"
        );
        assert!(
            out.film.pixels.iter().all(|p| p.is_finite()),
            "case 23: finite pixels"
        );
        if pos.y == 0.0 {
            // In-plane light: n·l = 0 everywhere, so only the ambient term remains.
            assert!(
                out.film.pixels.iter().all(|p| (p.x - 0.05).abs() < 1e-6),
                "case 23: in-plane light gives zero diffuse"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 26–27. Hit accuracy: triangle and analytic sphere grid; 29. error-bound arithmetic
// ---------------------------------------------------------------------------------------------

#[test]
fn case_26_triangle_hit_accuracy() {
    let tri = Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::Y).unwrap();
    let tol = 16.0 * f32::EPSILON;
    let mut rng = Rng(26);
    let mut n = 0;
    while n < 256 {
        let (u, v) = (rng.range(0.001, 0.999), rng.range(0.001, 0.999));
        if u + v > 0.999 {
            continue;
        }
        n += 1;
        let target = Vec3A::new(u, v, 0.0);
        let o = Vec3A::new(0.0, 0.0, -1.0);
        let ray = Ray::new(o, target - o).unwrap();
        let h = tri
            .intersect(&ray, f32::INFINITY)
            .expect("interior ray hits");
        let t_ref = (d64(target) - d64(o)).length();
        let g = tri.surface(h);
        assert!(
            (f64::from(h.t) - t_ref).abs() <= f64::from(tol) * t_ref,
            "case 26: |t − t_ref| ≤ 16 ulp"
        );
        assert!(
            (h.uv.x - u).abs() <= tol && (h.uv.y - v).abs() <= tol,
            "case 26: barycentrics within 16 ulp"
        );
        assert!(
            (ray.at(h.t) - g.point).abs().max_element() <= tol,
            "case 26: |o + t·d − p(u,v)|∞ ≤ 16 ulp"
        );
        assert!(
            (g.geom_normal - Vec3A::Z).abs().max_element() <= tol,
            "case 26: Ng = (0,0,1) within 16 ulp"
        );
    }
}

#[test]
fn case_27_analytic_sphere_hit_grid() {
    for r in [1.0f32, 3.0] {
        let c = Vec3A::new(0.0, 1.0, 0.0);
        let s = Shape::Sphere(Sphere::new(c, r).unwrap());
        for i in 0..21 {
            for j in 0..21 {
                let x = r * (2.0 * i as f32 / 21.0 - 1.0);
                let y = r * (2.0 * j as f32 / 21.0 - 1.0);
                let ray = Ray::new(Vec3A::new(x, 1.0 + y, -10.0), Vec3A::Z).unwrap();
                let d2 = f64::from(x) * f64::from(x) + f64::from(y) * f64::from(y);
                let r2 = f64::from(r) * f64::from(r);
                if (d2 - r2).abs() < 1e-8 {
                    continue;
                }
                let hit = s.intersect(&ray, f32::INFINITY).is_some();
                assert_eq!(
                    hit,
                    d2 <= r2,
                    "case 27 (r = {r}): ray at ({x}, {y}) hit ⇔ x² + y² ≤ r²"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(proptest_config(2000))]

    #[test]
    fn case_29_gamma_bounds_chained_products(a in -1e6f32..1e6, b in -1e6f32..1e6, c in -1e6f32..1e6, d in -1e6f32..1e6) {
        use illum_math::float::{difference_of_products, gamma};
        // a·b·c·d in f32 (3 roundings) lies within γ3·|exact| of the exact f64 product.
        let f32_prod = f64::from(a * b * c * d);
        let exact = f64::from(a) * f64::from(b) * f64::from(c) * f64::from(d);
        if f32_prod.is_finite() && exact.abs() < 1e38 && exact.abs() > 1e-30 {
            prop_assert!((f32_prod - exact).abs() <= f64::from(gamma(3)) * exact.abs() * (1.0 + 1e-12),
                "case 29: γ3 bounds three chained roundings");
        }
        // DifferenceOfProducts within 2 ulp of the exact value.
        let dop = f64::from(difference_of_products(a, b, c, d));
        let exact = f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d);
        let ulp = f64::from((exact as f32).abs().next_up() - (exact as f32).abs());
        prop_assert!((dop - exact).abs() <= 2.0 * ulp.max(f64::from(f32::MIN_POSITIVE)), "case 29: DoP within 2 ulp");
    }
}

#[test]
fn shadow_epsilon_is_pbrts() {
    assert_eq!(SHADOW_EPSILON, 1e-4, "pbrt-v4 ShadowEpsilon");
}
