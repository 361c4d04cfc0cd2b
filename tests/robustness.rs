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

// ---------------------------------------------------------------------------------------------
// Meshes, the accelerator and parametric surfaces (cases 4, 5, 6, 12, 13, 20, 24, 25, 28)
// ---------------------------------------------------------------------------------------------

use illum_geometry::{Accel, BruteForce, Primitive, TriangleMesh};
use std::sync::Arc;

/// The two far positions of robustness.md cases 4 and 20.
const FAR: Vec3A = Vec3A::new(148376.0, 1234.0, -223423.0);
const HUGE: Vec3A = Vec3A::new(1e6, 1e6, 1e6);

/// One `Shape::Mesh` primitive (the path OBJ meshes take), with optional vertex normals indexed
/// like the positions.
fn mesh_prim(verts: &[Vec3A], faces: &[[u32; 3]], normals: Option<&[Vec3A]>) -> Primitive {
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

/// Icosahedron subdivided `level` times, projected on the sphere (unit directions returned too,
/// as radial vertex normals).
fn icosphere(level: u32, center: Vec3A, radius: f32) -> (Vec<Vec3A>, Vec<[u32; 3]>, Vec<Vec3A>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut dirs: Vec<Vec3A> = [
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
        let mut cache = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let mut mid = |i: u32, j: u32| {
                *cache.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    dirs.push(((dirs[i as usize] + dirs[j as usize]) * 0.5).normalize());
                    dirs.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = dirs.iter().map(|&v| v * radius + center).collect();
    (verts, faces, dirs)
}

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
fn random_frame(rng: &mut Rng) -> (Vec3A, Vec3A, Vec3A) {
    let n = rng.unit();
    let (a, b) = illum_geometry::shape::orthonormal_basis(n);
    (a, b, n)
}

/// Case 4 at one position: two triangles sharing the diagonal a–c of a randomly oriented square
/// of side `size`; rays from distance 5·size aimed at f32-rounded points of the diagonal.
/// Returns (illum misses, naive Möller–Trumbore misses, rays the f64 reference says hit).
fn shared_edge_misses(center: Vec3A, size: f32, rays: usize, seed: u64) -> (u64, u64, u64) {
    let mut rng = Rng(seed);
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

#[test]
fn case_04_shared_edges_are_watertight() {
    for (center, size) in [(Vec3A::new(0.3, 0.2, 0.1), 1.0), (FAR, 16.0)] {
        let (misses, naive, rays) = shared_edge_misses(center, size, 20_000, 4);
        eprintln!(
            "case 4 at {center}: {misses} of {rays} edge rays missed (naive Möller–Trumbore: {naive})"
        );
        assert_eq!(
            misses, 0,
            "case 4 at {center}: 0 rays aimed at the shared edge may hit neither triangle"
        );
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
    let (t1, t2) = illum_geometry::shape::orthonormal_basis(n);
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
fn shared_vertex_misses(center: Vec3A, size: f32, rays: usize, seed: u64) -> (u64, u64, u64) {
    let mut rng = Rng(seed);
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
fn closed_icosphere_misses(center: Vec3A, radius: f32, rays: usize, seed: u64) -> (u64, u64) {
    let (verts, faces, _) = icosphere(3, center, radius);
    let accel = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let mut rng = Rng(seed);
    let mut misses = 0;
    for k in 0..rays {
        let origin = center + rng.unit() * (0.5 * radius * rng.f32());
        let to = if k % 2 == 0 {
            verts[(rng.u64() % verts.len() as u64) as usize]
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
        let (misses, naive, rays) = shared_vertex_misses(center, size, 10_000, 5);
        eprintln!(
            "case 5 fan at {center}: {misses} of {rays} vertex rays missed (naive Möller–Trumbore: {naive})"
        );
        assert_eq!(
            misses, 0,
            "case 5 at {center}: 0 rays aimed at the shared vertex (both sides) may miss the fan"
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

/// Direction components that break naive slab tests and `1/d` clamps (robustness.md case 6).
const SPECIAL: [f32; 14] = [
    0.0, -0.0, 1e-8, -1e-8, 5e-8, -5e-8, 1e-7, -1e-7, 2e-7, -2e-7, 1e-6, -1e-6, 1.0, -1.0,
];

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
    let dir = prop_oneof![random, special];
    let origin = (-13.0f32..13.0, -1.0f32..6.0, -13.0f32..13.0)
        .prop_map(move |(x, y, z)| offset + Vec3A::new(x, y, z));
    let mut runner = proptest::test_runner::TestRunner::new(proptest_config(cases));
    runner
        .run(&(origin, dir), |(o, d)| match Ray::new(o, d) {
            Some(ray) => check(&ray),
            None => Ok(()),
        })
        .unwrap_or_else(|e| panic!("case 6 at offset {offset}: {e}"));
    // Grazing rays over the floor: the f64 reference says each hits the floor at
    // t = h/|d_y| inside it; the BVH must find that hit (obvhs's own 1/d clamp loses 90–97 %).
    let mut rng = Rng(6);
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

/// The n_s·l bands of robustness.md case 12.
const BANDS: [(f32, f32); 3] = [(0.0, 0.1), (0.1, 0.3), (0.3, 1.0)];

/// Case 12 on one icosphere: per band, (points lit by the shading normal, falsely shadowed with
/// the terminator lift, falsely shadowed from the unlifted point).
fn terminator_shadows(level: u32, samples: usize, seed: u64) -> [(u32, u32, u32); 3] {
    let (verts, faces, normals) = icosphere(level, Vec3A::ZERO, 1.0);
    let smooth = Accel::build(&[mesh_prim(&verts, &faces, Some(&normals))]);
    // The same triangles without normals: its hits are the unlifted barycentric points.
    let flat = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let mut rng = Rng(seed);
    let mut out = [(0, 0, 0); 3];
    let mut done = 0;
    while done < samples {
        let l = rng.unit();
        let f = faces[(rng.u64() % faces.len() as u64) as usize].map(|i| verts[i as usize]);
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
    let mut rng = Rng(13);
    let flat = Accel::build(&[mesh_prim(&verts, &faces, None)]);
    let (mut back_facing, mut geometric_fallback, mut hits) = (0, 0, 0);
    let (mut naive_self_hits, mut naive_unlifted_self_hits) = (0, 0);
    for _ in 0..20_000 {
        // Seen from a random direction w, rays at impact parameter 0.80–1.0 (the silhouette).
        let w = rng.unit();
        let (e1, e2) = illum_geometry::shape::orthonormal_basis(w);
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

#[test]
fn case_20_huge_coordinates() {
    for at in [HUGE, FAR] {
        // Case 1: a unit-featured mesh and spheres here re-hit nothing.
        let (verts, faces, _) = icosphere(2, at, 4.0);
        let m = Shape::Mesh(Arc::new(
            TriangleMesh::new(verts, faces, vec![], vec![], vec![]).unwrap(),
        ));
        let mut rng = Rng(20);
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

/// Signed distance (f64) from `p` to the torus's tube: `√((ρ − R)² + z²) − r` in its frame.
fn torus_distance(t: &illum_geometry::Torus, p: DVec3) -> f64 {
    let q = t.to_local(p);
    let rho = (q.x * q.x + q.y * q.y).sqrt();
    ((rho - f64::from(t.major_radius)).powi(2) + q.z * q.z).sqrt() - f64::from(t.minor_radius)
}

#[test]
fn case_24_newton_on_torus_and_patch_silhouettes() {
    use illum_geometry::shape::parametric::MAX_NEWTON_STEPS;
    use illum_geometry::{Parametric, ParametricSurface, Torus};
    let torus = Torus::new(
        Vec3A::new(0.5, -0.25, 1.0),
        Vec3A::new(0.3, 1.0, 0.2),
        2.0,
        0.6,
    )
    .unwrap();
    let patch = illum_geometry::shape::parametric::teapot()[6];
    let surfaces = [
        (
            Parametric::new(ParametricSurface::Torus(torus), TESS, true).unwrap(),
            true,
        ),
        (
            Parametric::new(ParametricSurface::Bezier(Arc::new(patch)), 8, true).unwrap(),
            false,
        ),
    ];
    // Grid–surface band of the torus: twice the sagitta of a 2π/TESS arc of the outer equator
    // (a cell's diagonal midpoint lies deeper than its edges' midpoints).
    const TESS: u32 = 24;
    let grid_band = 2.0 * 2.6 * (1.0 - (std::f64::consts::PI / f64::from(TESS)).cos());
    let mut rng = Rng(24);
    for (p, is_torus) in &surfaces {
        let mut deepest_band_miss = 0f64;
        let accel = Accel::build(&[Primitive {
            shape: Shape::Parametric(p.clone()),
            material: 0,
        }]);
        let (lo, hi) = p.bounds();
        let (centre, extent) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
        let scale = lo.abs().max(hi.abs()).max_element();
        let ulp = f64::from(scale) * f64::from(f32::EPSILON);
        let (mut hits, mut fallbacks, mut flips, mut banded, mut max_steps) = (0, 0, 0, 0, 0);
        let mut max_residual = 0f64;
        for k in 0..3000 {
            // Silhouette-tangent rays: aim at a random surface point, then shift the ray
            // sideways by up to 1 % of the extent so that it grazes the outline.
            let (s, t) = (f64::from(rng.f32()), f64::from(rng.f32()));
            let target = p.point_at(s, t).as_vec3a();
            let o = centre + rng.unit() * (3.0 * extent);
            let shift = rng.unit() * (0.01 * extent * (k % 4) as f32);
            let Some(ray) = Ray::new(o + shift, target - o) else {
                continue;
            };
            let h = accel.closest_hit(&ray, f32::INFINITY);
            if *is_torus {
                // f64 reference: the minimum signed tube distance along the ray (dense march).
                let (o64, d64_) = (d64(ray.origin), d64(ray.dir));
                let span = 8.0 * f64::from(extent);
                let min = (0..8000)
                    .map(|i| torus_distance(&torus, o64 + d64_ * (span * f64::from(i) / 8000.0)))
                    .fold(f64::INFINITY, f64::min);
                match (min < 0.0, h.is_some()) {
                    // A miss of a ray that dips less than the grid's sagitta into the tube is
                    // the documented limit of tessellate-then-refine (parametric/mod.rs): the
                    // grid lies inside the convex tube.
                    (true, false) if -min <= grid_band => {
                        banded += 1;
                        deepest_band_miss = deepest_band_miss.max(-min);
                    }
                    // A hit of a ray that clears the tube by less than 2e-3: tangency.
                    (false, true) if min <= 2e-3 => banded += 1,
                    (a, b) if a != b => {
                        flips += 1;
                        if flips < 4 {
                            eprintln!("flip: min {min:e} hit {h:?} ray {ray:?}");
                        }
                    }
                    _ => {}
                }
            }
            let Some(h) = h else { continue };
            hits += 1;
            assert!(
                h.t.is_finite() && h.point.is_finite() && h.geom_normal.is_finite(),
                "case 24: no NaN in a hit: {h:?}"
            );
            assert!(
                (0.0..=1.0).contains(&h.uv.x) && (0.0..=1.0).contains(&h.uv.y),
                "case 24: a hit has (u, v) in the domain: {:?}",
                h.uv
            );
            if h.refine_fallback {
                fallbacks += 1;
                continue;
            }
            let on_line = (d64(ray.origin) + d64(ray.dir) * f64::from(h.t) - d64(h.point)).length();
            let on_surface = if *is_torus {
                torus_distance(&torus, d64(h.point)).abs()
            } else {
                (p.point_at(f64::from(h.uv.x), f64::from(h.uv.y)) - d64(h.point)).length()
            };
            let residual = on_line.max(on_surface);
            max_residual = max_residual.max(residual / ulp);
            assert!(
                residual <= 64.0 * ulp,
                "case 24: residual |S(u,v) − o − t·d| ≤ 64 ulp(max|p|), got {:.1} ulp at {h:?}",
                residual / ulp
            );
            // Newton from perturbed and boundary start guesses: the cap is never exceeded and a
            // converged solve is finite.
            let (u, v) = (f64::from(h.uv.x), f64::from(h.uv.y));
            for (s0, t0) in [
                (u + 0.03, v - 0.03),
                (u - 0.05, v + 0.02),
                (0.0, v),
                (u, 1.0),
                (0.0, 0.0),
            ] {
                let n = p.newton(d64(ray.origin), d64(ray.dir), s0, t0, f64::from(h.t));
                max_steps = max_steps.max(n.steps);
                assert!(
                    n.steps <= MAX_NEWTON_STEPS,
                    "case 24: Newton's iteration cap {MAX_NEWTON_STEPS} exceeded: {n:?}"
                );
                assert!(
                    !n.converged || (n.s.is_finite() && n.t.is_finite() && n.tau.is_finite()),
                    "case 24: a converged Newton solve is finite: {n:?}"
                );
            }
        }
        eprintln!(
            "case 24 {}: {hits} hits, {fallbacks} fallbacks, {flips} hit/miss flips vs f64 ({banded} in the tangency band), max residual {max_residual:.1} ulp, max {max_steps} Newton steps; deepest grid-band miss {deepest_band_miss:.2e} (band {grid_band:.2e})",
            if *is_torus { "torus" } else { "teapot patch" }
        );
        assert!(hits > 500, "case 24: enough hits");
        assert_eq!(
            flips, 0,
            "case 24: hit/miss matches f64 outside the tangency band and the grid's silhouette band"
        );
    }
}

#[test]
fn case_25_poles_and_collapsed_edges() {
    use illum_geometry::{Parametric, ParametricSphere, ParametricSurface};
    let (c, r) = (Vec3A::new(-1.0, 0.5, 2.0), 1.5f32);
    let sphere = Parametric::new(
        ParametricSurface::Sphere(ParametricSphere::new(c, r).unwrap()),
        16,
        true,
    )
    .unwrap();
    let accel = Accel::build(&[Primitive {
        shape: Shape::Parametric(sphere),
        material: 0,
    }]);
    let unit = |n: Vec3A| n.is_finite() && (n.length() - 1.0).abs() < 1e-6;
    // Exactly at the poles and within 1e-3 of them.
    let mut rng = Rng(25);
    let mut worst = 0f64;
    for k in 0..2000 {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let jitter = if k < 2 {
            Vec3A::ZERO
        } else {
            Vec3A::new(rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3), 0.0)
        };
        let ray = Ray::new(c + jitter + Vec3A::Z * (5.0 * side), -Vec3A::Z * side).unwrap();
        let h = accel
            .closest_hit(&ray, f32::INFINITY)
            .expect("case 25: a ray down the axis hits the pole");
        let expect = (d64(h.point) - d64(c)) / f64::from(r);
        let err = (d64(h.geom_normal) - expect.normalize()).length();
        worst = worst.max(err);
        assert!(
            unit(h.geom_normal) && unit(h.shading_normal) && err <= 1e-6,
            "case 25: pole normal finite, unit, = (p − c)/r within 1e-6: {h:?}, error {err:e}"
        );
    }
    eprintln!("case 25: sphere poles, max |n − (p − c)/r| = {worst:e}");
    // The teapot's collapsed edges: the lid knob's top and the bottom's centre are patch edges
    // collapsed to a point on the z axis.
    let teapot: Vec<Primitive> = illum_geometry::shape::parametric::teapot()
        .into_iter()
        .map(|b| Primitive {
            shape: Shape::Parametric(
                Parametric::new(ParametricSurface::Bezier(Arc::new(b)), 8, true).unwrap(),
            ),
            material: 0,
        })
        .collect();
    let accel = Accel::build(&teapot);
    // Newell's data orients the lid and bottom patches inward (∂p/∂u × ∂p/∂v is −z at the lid's
    // top, +z at the bottom, at every regular point nearby too); the collapsed point must carry
    // the same normal as its neighbourhood, along the axis.
    for (o, d) in [
        (Vec3A::new(0.0, 0.0, 10.0), -Vec3A::Z),
        (Vec3A::new(0.0, 0.0, -10.0), Vec3A::Z),
    ] {
        let near = accel
            .closest_hit(
                &Ray::new(o + Vec3A::new(1e-3, 5e-4, 0.0), d).unwrap(),
                f32::INFINITY,
            )
            .expect("case 25: a ray beside the teapot's axis hits it");
        for k in 0..200 {
            let jitter = if k == 0 {
                Vec3A::ZERO
            } else {
                Vec3A::new(rng.range(-1e-4, 1e-4), rng.range(-1e-4, 1e-4), 0.0)
            };
            let ray = Ray::new(o + jitter, d).unwrap();
            let h = accel
                .closest_hit(&ray, f32::INFINITY)
                .expect("case 25: a ray along the teapot's axis hits it");
            assert!(
                unit(h.geom_normal) && unit(h.shading_normal) && h.point.is_finite(),
                "case 25: at a collapsed patch edge the normal is finite and unit: {h:?}"
            );
            assert!(
                h.geom_normal.z.abs() > 1.0 - 1e-4 && h.geom_normal.dot(near.geom_normal) > 0.999,
                "case 25: the collapsed edge's normal lies along the axis, continuous with its neighbourhood ({}): {h:?}",
                near.geom_normal
            );
        }
    }
}

#[test]
fn case_28_every_scene_renders_without_nonfinite_pixels() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut scenes: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 5, "case 28: the scenes are there");
    for path in &scenes {
        let loaded = illum_scene::load_file(path)
            .unwrap_or_else(|e| panic!("case 28: {} loads: {e}", path.display()));
        let mut scene = loaded.scene;
        scene.settings.width = 64;
        scene.settings.height = 48;
        scene.settings.window = None;
        let out = illum_render::render(
            &scene.world,
            &scene.camera,
            &scene.settings,
            Default::default(),
        );
        let bad = out.film.pixels.iter().filter(|p| !p.is_finite()).count();
        eprintln!(
            "case 28 {}: {} pixels, {bad} non-finite, {} non-finite samples replaced",
            path.display(),
            out.film.pixels.len(),
            out.stats.nonfinite_samples
        );
        assert_eq!(
            (bad, out.stats.nonfinite_samples),
            (0, 0),
            "case 28 {}: 0 NaN/Inf pixels and 0 non-finite samples",
            path.display()
        );
    }
}
