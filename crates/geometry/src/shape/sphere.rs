//! The sphere as the implicit surface `f(p) = |p − c|² − r² = 0`.

use crate::hit::{HitGeometry, ShapeHit};
use illum_math::float::gamma;
use illum_math::{Ray, Vec2, Vec3A};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3A,
    pub radius: f32,
}

impl Sphere {
    /// `None` unless the centre is finite and `0 < radius < ∞`.
    pub fn new(center: Vec3A, radius: f32) -> Option<Sphere> {
        (center.is_finite() && radius > 0.0 && radius.is_finite())
            .then_some(Sphere { center, radius })
    }

    /// The factor of `r²` beyond which `|v|²` is a clear miss in [`Sphere::roots`] (its
    /// comment says why; `SphereRow` tests four spheres' `|v|²` against it at once).
    pub(crate) const CLEAR_MISS: f32 = 1.000_001;

    /// Whether [`Sphere::roots`] returns `None` from its square-root-free pretest.
    #[cfg(test)]
    pub(crate) fn clear_miss(&self, ray: &Ray) -> bool {
        let f = ray.origin - self.center;
        let v = f - f.dot(ray.dir) * ray.dir;
        let r2 = self.radius * self.radius;
        v.length_squared() > r2 * Self::CLEAR_MISS && r2 >= 1e-20
    }

    /// Both roots `t0 ≤ t1` of `|o + t·d − c|² = r²` for a unit `d`, or `None` for a miss.
    ///
    /// Stable forms (Haines, Günther, Akenine-Möller, Ray Tracing Gems ch. 7; pbrt-v4 `Sphere`):
    /// the discriminant from the perpendicular distance, `Δ = (r + |v|)(r − |v|)` with
    /// `v = f − (f·d)d`, avoids the cancellation of `b² − 4ac` for small or far spheres (the
    /// textbook form gives 24.5 % false hits at D/r = 1e3, docs/robustness.md calibration A); the roots as
    /// `q = −b − sign(b)√Δ`, `t = c/q` and `t = q` avoid cancelling `−b` against `√Δ`.
    #[inline]
    pub fn roots(&self, ray: &Ray) -> Option<(f32, f32)> {
        let f = ray.origin - self.center;
        let b = f.dot(ray.dir);
        let v = f - b * ray.dir;
        let r = self.radius;
        // Clear misses without a square root (most tests of a small scene miss): with
        // |v|² > 1.000001·r² in f32, √ rounds to |v| ≥ r·(1 + 3.5e-7) > next_up(r), so the
        // discriminant below is negative — the same answer, without √'s latency (13 % of a
        // local render's samples sat on it in `perf`, docs/performance.md). For r² ≥ 1e-20 the product cannot
        // underflow to −0, which the test below would take for a tangent hit.
        let (vv, r2) = (v.length_squared(), r * r);
        if vv > r2 * Self::CLEAR_MISS && r2 >= 1e-20 {
            return None;
        }
        let v_len = vv.sqrt();
        let disc = (r + v_len) * (r - v_len);
        if !(disc >= 0.0) {
            return None;
        }
        let sqrt_disc = disc.sqrt();
        // sign(0) = +1 (Rust's `signum(±0)` is ±1; q must never be 0 for c/q: docs/robustness.md
        // case 9).
        let q = if b < 0.0 {
            -b + sqrt_disc
        } else {
            -b - sqrt_disc
        };
        let f_len = f.length();
        let c = (f_len - r) * (f_len + r);
        if q == 0.0 {
            // Only when b = 0 and Δ = 0: the origin lies on the sphere, ray tangent to it.
            return Some((0.0, 0.0));
        }
        let (t_a, t_b) = (c / q, q);
        Some(if t_a <= t_b { (t_a, t_b) } else { (t_b, t_a) })
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let (t0, t1) = self.roots(ray)?;
        // The near root is positive only when the origin is outside: that hit enters the
        // sphere. `sub` records which root was taken (0 near, 1 far), which decides the side
        // hit more reliably than the sign of an f32 `n·d` (docs/robustness.md case 10).
        let (t, sub) = if t0 > 0.0 {
            (t0, 0)
        } else if t1 > 0.0 {
            (t1, 1)
        } else {
            return None;
        };
        (t < t_max).then_some(ShapeHit {
            sub,
            ..ShapeHit::new(t, Vec2::ZERO)
        })
    }

    #[inline]
    pub fn crossings(&self, ray: &Ray, t_max: f32) -> u32 {
        match self.roots(ray) {
            Some((t0, t1)) => u32::from(t0 > 0.0 && t0 < t_max) + u32::from(t1 > 0.0 && t1 < t_max),
            None => 0,
        }
    }

    pub fn surface(&self, ray: &Ray, hit: ShapeHit) -> HitGeometry {
        let raw = ray.at(hit.t) - self.center;
        // The normal is the normalised gradient ∇f = 2(p − c). Re-project the point onto the
        // sphere (pbrt-v4: p *= r/|p|), which bounds its error by γ5·|p − c|.
        let n = match raw.try_normalize() {
            Some(n) => n,
            // Only reachable for a degenerate hit at the centre; any unit vector is as good.
            None => Vec3A::Z,
        };
        let local = n * self.radius;
        let point = self.center + local;
        let point_error = gamma(5) * local.abs() + gamma(1) * point.abs();
        HitGeometry {
            point,
            point_error,
            geom_normal: n,
            shading_normal: n,
            // Computed on demand ([`Sphere::uv_at`]): an atan2, an acos and a remainder per hit
            // cost 5 % of a Whitted render's instructions (docs/performance.md), and no material
            // reads them.
            uv: Vec2::ZERO,
            refine_fallback: false,
        }
    }

    /// Spherical coordinates of the point with outward unit normal `n`: `u` the azimuth about
    /// +y in [0, 1) (0 toward +x, increasing toward +z), `v` the polar angle from +y in [0, 1].
    pub fn uv_at(n: Vec3A) -> Vec2 {
        let u = (n.z.atan2(n.x) / std::f32::consts::TAU).rem_euclid(1.0);
        let v = n.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
        Vec2::new(u, v)
    }

    /// The ray enters the sphere: it took the near root from outside.
    #[inline]
    pub fn front_face(hit: &ShapeHit) -> bool {
        hit.sub == 0
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let r = Vec3A::splat(self.radius);
        (self.center - r, self.center + r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{SplitMix, Stream, d64, naive, sphere_ref};
    use illum_math::spawn::spawn_ray;
    use illum_math::vector::refract;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Vec3A::from(o), Vec3A::from(d)).unwrap()
    }

    /// `roots` without the square-root-free early miss: the pretest must change no answer.
    fn roots_without_pretest(s: &Sphere, ray: &Ray) -> Option<(f32, f32)> {
        let f = ray.origin - s.center;
        let b = f.dot(ray.dir);
        let v = f - b * ray.dir;
        let v_len = v.length();
        let r = s.radius;
        let disc = (r + v_len) * (r - v_len);
        if !(disc >= 0.0) {
            return None;
        }
        let sqrt_disc = disc.sqrt();
        let q = if b < 0.0 {
            -b + sqrt_disc
        } else {
            -b - sqrt_disc
        };
        let f_len = f.length();
        let c = (f_len - r) * (f_len + r);
        if q == 0.0 {
            return Some((0.0, 0.0));
        }
        let (t_a, t_b) = (c / q, q);
        Some(if t_a <= t_b { (t_a, t_b) } else { (t_b, t_a) })
    }

    #[test]
    fn early_miss_changes_no_answer_near_tangency_or_for_tiny_spheres() {
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1du64);
        let mut next = move || rng.unit_f32();
        let mut tangent_hits = 0;
        for k in 0..200_000 {
            let r = [1.0f32, 1e-3, 1e3, 1e-9, 1e-15, 1e-19][k % 6];
            let s = Sphere::new(Vec3A::new(next(), next(), next()) * 10.0, r).unwrap();
            // Aim at a point on the silhouette, pushed in or out by a few ulps of r.
            let dir = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let side = dir.any_orthonormal_vector();
            let nudge = 1.0 + (next() - 0.5) * 4e-6;
            let target = s.center + side * (r * nudge);
            let o = target - dir * (r * 50.0 + next() * 20.0);
            let ray = Ray::new(o, target - o).unwrap();
            let (a, b) = (s.roots(&ray), roots_without_pretest(&s, &ray));
            assert_eq!(
                a.map(|(x, y)| (x.to_bits(), y.to_bits())),
                b.map(|(x, y)| (x.to_bits(), y.to_bits())),
                "r {r}, ray {ray:?}"
            );
            tangent_hits += u32::from(b.is_some());
        }
        assert!(
            (20_000..180_000).contains(&tangent_hits),
            "both sides of the silhouette are exercised: {tangent_hits} hits"
        );
    }

    #[test]
    fn spherical_coordinates_of_the_axes() {
        let uv = |n: Vec3A| Sphere::uv_at(n);
        // At the poles u is arbitrary (atan2 of two zeros); v is exact.
        assert_eq!(uv(Vec3A::Y).y, 0.0, "north pole");
        assert_eq!(uv(-Vec3A::Y).y, 1.0, "south pole");
        assert_eq!(uv(Vec3A::X), Vec2::new(0.0, 0.5));
        assert_eq!(uv(Vec3A::Z), Vec2::new(0.25, 0.5));
        assert_eq!(uv(-Vec3A::X), Vec2::new(0.5, 0.5));
        assert!((uv(-Vec3A::Z) - Vec2::new(0.75, 0.5)).abs().max_element() < 1e-7);
    }

    #[test]
    fn centre_origin_gives_symmetric_roots() {
        let s = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
        let (t0, t1) = s.roots(&ray([0.0; 3], [0.3, -0.2, 0.9])).unwrap();
        assert_eq!(
            (t0, t1),
            (-1.0, 1.0),
            "camera at the centre: t = ∓r exactly"
        );
        let hit = s
            .intersect(&ray([0.0; 3], [0.3, -0.2, 0.9]), f32::INFINITY)
            .unwrap();
        assert_eq!(hit.t, 1.0);
    }

    #[test]
    fn tangent_ray_gives_double_root_without_nan() {
        let s = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
        let (t0, t1) = s.roots(&ray([-5.0, 1.0, 0.0], [1.0, 0.0, 0.0])).unwrap();
        assert_eq!((t0, t1), (5.0, 5.0), "tangent: double root at t = 5");
        assert!(
            s.roots(&ray([-5.0, 1.0001, 0.0], [1.0, 0.0, 0.0]))
                .is_none(),
            "just above: miss"
        );
    }

    #[test]
    fn outward_normal_is_the_normalised_gradient() {
        let s = Sphere::new(Vec3A::new(1.0, 2.0, 3.0), 2.0).unwrap();
        let r = ray([1.0, 2.0, -10.0], [0.0, 0.0, 1.0]);
        let hit = s.intersect(&r, f32::INFINITY).unwrap();
        let g = s.surface(&r, hit);
        assert!((g.point - Vec3A::new(1.0, 2.0, 1.0)).length() < 1e-6);
        assert!((g.geom_normal - Vec3A::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert!(g.point_error.cmpge(Vec3A::ZERO).all());
    }

    #[test]
    fn rejects_invalid_spheres() {
        assert!(Sphere::new(Vec3A::ZERO, 0.0).is_none());
        assert!(Sphere::new(Vec3A::ZERO, -1.0).is_none());
        assert!(Sphere::new(Vec3A::ZERO, f32::NAN).is_none());
        assert!(Sphere::new(Vec3A::splat(f32::INFINITY), 1.0).is_none());
    }

    #[test]
    fn crossings_count_both_roots_inside_segment() {
        let s = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
        let r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert_eq!(s.crossings(&r, 10.0), 2);
        assert_eq!(s.crossings(&r, 5.0), 1);
        assert_eq!(s.crossings(&r, 3.0), 0);
    }

    // Hard cases 7–10 and 27 (docs/robustness.md), against f64 roots of the same f32 inputs.

    #[test]
    fn case_07_small_and_far_spheres() {
        let mut rng = SplitMix(7);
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
            let shape = s;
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
                let reference = sphere_ref(&ray, s.center, s.radius);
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
        let mut rng = SplitMix(8);
        for cdist in [0.0f32, 1e3, 1e5] {
            let s = Sphere::new(
                Vec3A::new(cdist, -cdist * 0.5, cdist * 0.25),
                1.0 + cdist * 1e-3,
            )
            .unwrap();
            let shape = s;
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
                let (t0, t1, _) = sphere_ref(&spawned, s.center, s.radius).expect("f64 hits");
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
        let shape = s;
        let mut rng = SplitMix(9);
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
            let (_, t1, _) = sphere_ref(&ray, s.center, s.radius).unwrap();
            worst = worst.max((f64::from(h.t) - t1).abs() / t1);
        }
        assert!(
            worst <= 2e-6,
            "case 9: random interior origins within 2e-6 relative, got {worst:e}"
        );
    }

    #[test]
    fn case_10_tangent_ray_double_root() {
        let s = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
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

    #[test]
    fn case_27_analytic_sphere_hit_grid() {
        for r in [1.0f32, 3.0] {
            let c = Vec3A::new(0.0, 1.0, 0.0);
            let s = Sphere::new(c, r).unwrap();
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
}
