//! Triangles, intersected watertight (Woop, Benthin, Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2(1), 2013), with pbrt-v4's conservative `t > 0` bound (shapes.cpp).
//!
//! obvhs's Möller–Trumbore misses 46,920 of 949k rays at a shared edge and every back-side ray at
//! a shared vertex (docs/robustness.md, calibration C); this test misses none because neighbouring triangles
//! evaluate the *same* 2D edge functions on the *same* vertex values, with ties resolved in f64.
//! Misses are decided first by the edge functions in f32 (their signs are exact or zero), so
//! the f64 work is done only on a zero or where the ray hits.

use crate::hit::{HitGeometry, ShapeHit};
use illum_math::float::gamma;
use illum_math::{Ray, Vec2, Vec3A};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p0: Vec3A,
    pub p1: Vec3A,
    pub p2: Vec3A,
}

/// Rotates the axes so that `kz` becomes z (kx = kz+1, ky = kz+2 mod 3, as in pbrt-v4).
#[inline]
fn permute(v: Vec3A, kz: usize) -> Vec3A {
    use glam::Vec3Swizzles;
    match kz {
        0 => v.yzx(),
        1 => v.zxy(),
        _ => v,
    }
}

/// The ray's part of the watertight test: the dominant axis `kz`, the permuted direction and
/// the shear constants. Woop et al. (2013, §3) compute these once per ray; recomputing them per
/// triangle (as pbrt-v4's `IntersectTriangle` does) cost three divisions per triangle test, and
/// a traversal of a 1M-triangle mesh tests several triangles per ray.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    origin: Vec3A,
    kz: usize,
    /// The direction, permuted so that `kz` is z.
    d: Vec3A,
    sx: f32,
    sy: f32,
    sz: f32,
}

impl WatertightRay {
    /// The ray's origin, its dominant axis `kz` and the shear constants `s_x`, `s_y` of the
    /// test's f32 part (what a packet's pre-test of many rays at once needs).
    #[inline(always)]
    pub fn shear(&self) -> (Vec3A, usize, f32, f32) {
        (self.origin, self.kz, self.sx, self.sy)
    }

    #[inline]
    pub fn new(ray: &Ray) -> WatertightRay {
        let kz = ray.dir.abs().max_position();
        let d = permute(ray.dir, kz);
        WatertightRay {
            origin: ray.origin,
            kz,
            d,
            sx: -d.x / d.z,
            sy: -d.y / d.z,
            sz: 1.0 / d.z,
        }
    }
}

/// True when the sheared triangle's f32 edge functions, computed three at once, prove that the
/// origin lies outside it: two have strictly opposite signs. Rounding is monotonic, so
/// `fl(fl(x·y′) − fl(y·x′))` has the sign of the exact `x·y′ − y·x′` or is zero (overflow and
/// underflow included; a NaN decides nothing), which is why Woop et al. (2013, §4) and pbrt-v4
/// need the exact redo only on a zero. A miss found here is one the exact f64 test below
/// would find; every other case goes to that test, so hits and misses and their bits are
/// those of the f64 test alone, with its work only for the few triangles a ray can hit.
#[inline(always)]
fn certainly_outside(p0: Vec3A, p1: Vec3A, p2: Vec3A) -> bool {
    use glam::Vec3Swizzles;
    let xs = Vec3A::new(p0.x, p1.x, p2.x);
    let ys = Vec3A::new(p0.y, p1.y, p2.y);
    // (x1·y2, x2·y0, x0·y1) − (y1·x2, y2·x0, y0·x1): e0, e1, e2 of the exact test.
    let e = xs.yzx() * ys.zxy() - ys.yzx() * xs.zxy();
    e.cmplt(Vec3A::ZERO).any() && e.cmpgt(Vec3A::ZERO).any()
}

impl Triangle {
    /// `None` for non-finite vertices or zero area (collinear or coincident vertices, checked in
    /// f64 so that thin needles with a non-zero area are kept).
    pub fn new(p0: Vec3A, p1: Vec3A, p2: Vec3A) -> Option<Triangle> {
        if !(p0.is_finite() && p1.is_finite() && p2.is_finite()) {
            return None;
        }
        let (a, b, c) = (p0.as_dvec3(), p1.as_dvec3(), p2.as_dvec3());
        ((b - a).cross(c - a).length_squared() > 0.0).then_some(Triangle { p0, p1, p2 })
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        self.intersect_watertight(&WatertightRay::new(ray), t_max)
    }

    /// [`Triangle::intersect`] with the ray's part of the test done beforehand, once for all
    /// the triangles a traversal tests: the same operations on the same values, so the same
    /// bits.
    #[inline(always)]
    pub fn intersect_watertight(&self, ray: &WatertightRay, t_max: f32) -> Option<ShapeHit> {
        let (d, sz) = (ray.d, ray.sz);
        let (p0, p1, p2) = self.sheared(ray);
        if certainly_outside(p0, p1, p2) {
            return None;
        }
        // 2D edge functions in f64. The product of two f32 values is exact in f64, so each
        // edge function is rounded once and its *sign is exact*: two triangles sharing an edge
        // see exactly opposite values, which is what makes the test watertight (Woop et al.
        // 2013 §3). pbrt-v4 gets there with an FMA-based DifferenceOfProducts and an f64 redo
        // on zeros; on generic x86-64 FMA is a library call (7.5× slower than Möller–Trumbore
        // in benches/robust_vs_naive.rs), f64 products are as cheap as f32 ones (1.5×).
        let (x0, y0) = (f64::from(p0.x), f64::from(p0.y));
        let (x1, y1) = (f64::from(p1.x), f64::from(p1.y));
        let (x2, y2) = (f64::from(p2.x), f64::from(p2.y));
        let e0 = x1 * y2 - y1 * x2;
        let e1 = x2 * y0 - y2 * x0;
        let e2 = x0 * y1 - y0 * x1;
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        // Scaled distance, range-checked against t_max·det without a division.
        let (z0, z1, z2) = (
            f64::from(p0.z * sz),
            f64::from(p1.z * sz),
            f64::from(p2.z * sz),
        );
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        let t_max_det = f64::from(t_max) * det;
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max_det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max_det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let b1 = (e1 * inv_det) as f32;
        let b2 = (e2 * inv_det) as f32;
        let t64 = t_scaled * inv_det;
        let t = t64 as f32;
        // Conservative t > 0 (pbrt-v4 shapes.cpp): its error terms for the f32 translate, shear
        // and scale; the f64 edge functions only make the true bound smaller.
        let g = |n: i32| f64::from(gamma(n));
        let max_zt = z0.abs().max(z1.abs()).max(z2.abs());
        let delta_z = g(3) * max_zt;
        let max_xt = x0.abs().max(x1.abs()).max(x2.abs());
        let max_yt = y0.abs().max(y1.abs()).max(y2.abs());
        // pbrt bounds the shear term `s_x·z` by `max|z|` (|s_x| ≤ 1); its actual size is
        // `|d_x|·max|z·s_z|`. With the bound as pbrt writes it, a grazing ray (|d_x| ≈ 1e-5)
        // over a 64-unit floor gets δt > t and loses every hit; the tighter bound is the same
        // error analysis (x' = x + s_x·z: γ₂|x| + γ₄|s_x·z| ≤ γ₅(|x| + |d_x|·|z·s_z|)).
        let delta_x = g(5) * (max_xt + f64::from(d.x.abs()) * max_zt);
        let delta_y = g(5) * (max_yt + f64::from(d.y.abs()) * max_zt);
        let delta_e = 2.0 * (g(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t =
            3.0 * (g(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        if !(t64 > delta_t && t < t_max) {
            return None;
        }
        Some(ShapeHit::new(t, Vec2::new(b1, b2)))
    }

    /// The vertices translated to the ray origin, permuted so that z is the ray's dominant
    /// axis and sheared so that the ray runs along +z (the test's f32 part).
    #[inline(always)]
    fn sheared(&self, ray: &WatertightRay) -> (Vec3A, Vec3A, Vec3A) {
        let (kz, sx, sy) = (ray.kz, ray.sx, ray.sy);
        let mut p0 = permute(self.p0 - ray.origin, kz);
        let mut p1 = permute(self.p1 - ray.origin, kz);
        let mut p2 = permute(self.p2 - ray.origin, kz);
        p0.x += sx * p0.z;
        p0.y += sy * p0.z;
        p1.x += sx * p1.z;
        p1.y += sy * p1.z;
        p2.x += sx * p2.z;
        p2.y += sy * p2.z;
        (p0, p1, p2)
    }

    /// True when the test's f32 edge functions prove that `ray` misses (the first thing
    /// [`Triangle::intersect_watertight`] decides).
    #[inline]
    pub fn certainly_missed_by(&self, ray: &WatertightRay) -> bool {
        let (p0, p1, p2) = self.sheared(ray);
        certainly_outside(p0, p1, p2)
    }

    /// Barycentric hit point `b0·p0 + b1·p1 + b2·p2` with its bound `γ7·Σ|b_i·p_i|` (pbrt-v4).
    pub fn surface(&self, hit: ShapeHit) -> HitGeometry {
        let (b1, b2) = (hit.uv.x, hit.uv.y);
        let b0 = 1.0 - b1 - b2;
        let (a, b, c) = (b0 * self.p0, b1 * self.p1, b2 * self.p2);
        let point = a + b + c;
        let point_error = gamma(7) * (a.abs() + b.abs() + c.abs());
        let n = self.geometric_normal();
        HitGeometry {
            point,
            point_error,
            geom_normal: n,
            shading_normal: n,
            uv: hit.uv,
            refine_fallback: false,
        }
    }

    /// Unit `(p1 − p0) × (p2 − p0)`: counter-clockwise vertices face the viewer (OBJ's
    /// convention). Redone in f64 when the f32 cross product underflows.
    pub fn geometric_normal(&self) -> Vec3A {
        let n = (self.p1 - self.p0).cross(self.p2 - self.p0);
        match n.try_normalize() {
            Some(n) => n,
            None => {
                let (a, b, c) = (self.p0.as_dvec3(), self.p1.as_dvec3(), self.p2.as_dvec3());
                (b - a)
                    .cross(c - a)
                    .try_normalize()
                    .map_or(Vec3A::Z, |n| n.as_vec3a())
            }
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        (
            self.p0.min(self.p1).min(self.p2),
            self.p0.max(self.p1).max(self.p2),
        )
    }
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // pbrt's published bad case, quoted digit for digit
mod tests {
    use super::*;
    use crate::test_support::{SplitMix, Stream, d64};

    fn unit() -> Triangle {
        Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::Y).unwrap()
    }

    #[test]
    fn back_side_vertex_and_edge_rays_hit() {
        // obvhs's Möller–Trumbore misses these (docs/obvhs.md pitfall 3; docs/robustness.md case 5).
        let tri = unit();
        for o in [[0.0, 0.0, -1.0], [0.5, 0.0, -1.0], [0.0, 0.0, 1.0]] {
            let dir = if o[2] < 0.0 { Vec3A::Z } else { -Vec3A::Z };
            let r = Ray::new(Vec3A::from(o), dir).unwrap();
            let hit = tri.intersect(&r, f32::INFINITY);
            assert_eq!(
                hit.map(|h| h.t),
                Some(1.0),
                "ray from {o:?} must hit at t = 1"
            );
        }
    }

    /// The signs of the exact edge functions of f32 points (f64 products of f32 values are
    /// exact; the f64 difference keeps the sign).
    fn exact_signs(p: [Vec3A; 3]) -> (bool, bool) {
        let e =
            |a: Vec3A, b: Vec3A| f64::from(a.x) * f64::from(b.y) - f64::from(a.y) * f64::from(b.x);
        let es = [e(p[1], p[2]), e(p[2], p[0]), e(p[0], p[1])];
        (es.iter().any(|&x| x < 0.0), es.iter().any(|&x| x > 0.0))
    }

    #[test]
    fn the_f32_edge_filter_only_rejects_exact_misses_and_rejects_clear_ones() {
        let mut rng = SplitMix(2013);
        let (mut misses, mut decided, mut ties) = (0, 0, 0);
        for i in 0..200_000 {
            let scale = [1.0, 1e-20, 1e18, 1e-39][i % 4];
            let mut p = [0; 3].map(|_| (rng.unit() * 2.0 - Vec3A::ONE) * scale);
            if i % 3 == 0 {
                // p1 on the far side of the origin from p0, rounded: the origin within an
                // ulp of the edge p0–p1, its f32 edge function mostly an exact 0 where the
                // true one is not.
                p[1] = p[0] * -rng.range(0.1, 10.0);
                let e2 = p[0].x * p[1].y - p[0].y * p[1].x;
                ties += usize::from(e2 == 0.0 && exact_signs(p) != (false, false));
            }
            let (neg, pos) = exact_signs(p);
            let outside = certainly_outside(p[0], p[1], p[2]);
            assert!(
                !outside || (neg && pos),
                "rejected a triangle the exact test does not: {p:?}"
            );
            if neg && pos && i % 3 != 0 && scale >= 1.0 {
                misses += 1;
                decided += usize::from(outside);
            }
        }
        assert!(ties > 10_000, "the edge cases reach f32 zeros: {ties}");
        // Misses away from edges and underflow are all decided in f32.
        assert_eq!(decided, misses);
        let inf = Vec3A::new(f32::INFINITY, 0.0, 0.0);
        assert!(
            !certainly_outside(inf, Vec3A::Y, -Vec3A::Y),
            "NaNs (∞·0) and zeros decide nothing"
        );
    }

    #[test]
    fn t_max_is_honoured() {
        let tri = unit();
        let r = Ray::new(Vec3A::new(0.2, 0.2, -1.0), Vec3A::Z).unwrap();
        assert!(tri.intersect(&r, 0.5).is_none());
        assert!(tri.intersect(&r, 1.5).is_some());
    }

    #[test]
    fn case_19_degenerate_triangles() {
        let mut rng = SplitMix(19);
        let a = Vec3A::new(0.3, -0.2, 1.0);
        assert!(
            Triangle::new(a, a, Vec3A::new(1.3, 0.8, -2.0)).is_none(),
            "case 19: coincident vertices are rejected"
        );
        assert!(
            Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::X * 3.0).is_none(),
            "case 19: exactly collinear rejected"
        );
        assert!(
            Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::new(f32::NAN, 0.0, 0.0)).is_none(),
            "case 19: a NaN vertex is rejected"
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

    #[test]
    fn case_26_triangle_hit_accuracy() {
        let tri = Triangle::new(Vec3A::ZERO, Vec3A::X, Vec3A::Y).unwrap();
        let tol = 16.0 * f32::EPSILON;
        let mut rng = SplitMix(26);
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
}
