//! The ring torus `p(u, v) = c + (R + r cos v)(cos u·e₁ + sin u·e₂) + r sin v·a`, `u, v ∈ [0, 2π)`,
//! around the unit axis `a` with `(e₁, e₂, a)` right-handed. Its parametric normal is
//! `∂p/∂u × ∂p/∂v = r(R + r cos v)·(cos v·(cos u·e₁ + sin u·e₂) + sin v·a)`: outward, and never
//! zero for a ring torus (`R > r`). Implicitly, in the local frame, the torus is the quartic
//! `(|q|² + R² − r²)² − 4R²(x² + y²) = 0` (e.g. Hanrahan, "Ray tracing algebraic surfaces",
//! SIGGRAPH 1983).

use glam::DVec3;
use illum_math::Vec3A;
use std::f64::consts::TAU;

use super::eval::Eval;
use super::interval::{Interval, sin_cos_range};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    pub center: Vec3A,
    /// Unit axis of revolution.
    pub axis: Vec3A,
    /// Distance from the centre to the tube's centre circle, `R`.
    pub major_radius: f32,
    /// Tube radius `r`, `0 < r < R`.
    pub minor_radius: f32,
}

impl Torus {
    /// `None` unless every input is finite, the axis is non-zero (it is normalised) and
    /// `0 < minor < major` (a ring torus: horn and spindle tori have normal-less points).
    pub fn new(center: Vec3A, axis: Vec3A, major_radius: f32, minor_radius: f32) -> Option<Torus> {
        let axis = axis.try_normalize()?;
        let ok = center.is_finite()
            && major_radius.is_finite()
            && minor_radius > 0.0
            && minor_radius < major_radius;
        ok.then_some(Torus {
            center,
            axis,
            major_radius,
            minor_radius,
        })
    }

    /// Right-handed orthonormal frame `(e₁, e₂, a)` in f64: `e₁ × e₂ = a` by construction.
    pub fn frame(&self) -> (DVec3, DVec3, DVec3) {
        let a = self.axis.as_dvec3().normalize();
        let seed = if a.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let e1 = (seed - seed.dot(a) * a).normalize();
        let e2 = a.cross(e1);
        (e1, e2, a)
    }

    /// World point `p` in the torus's local frame (centre at the origin, axis = z).
    pub fn to_local(&self, p: DVec3) -> DVec3 {
        let (e1, e2, a) = self.frame();
        let q = p - self.center.as_dvec3();
        DVec3::new(q.dot(e1), q.dot(e2), q.dot(a))
    }

    /// `(|q|² + R² − r²)² − 4R²(x² + y²)` at a local point `q`.
    pub fn implicit(&self, q: DVec3) -> f64 {
        let (big, small) = (f64::from(self.major_radius), f64::from(self.minor_radius));
        let k = q.length_squared() + big * big - small * small;
        k * k - 4.0 * big * big * (q.x * q.x + q.y * q.y)
    }

    pub(crate) fn eval(&self, s: f64, t: f64) -> Eval {
        self.eval_trig((TAU * s).sin_cos(), (TAU * t).sin_cos())
    }

    fn eval_trig(&self, (su, cu): (f64, f64), (sv, cv): (f64, f64)) -> Eval {
        let (e1, e2, a) = self.frame();
        let (big, small) = (f64::from(self.major_radius), f64::from(self.minor_radius));
        let rho = cu * e1 + su * e2;
        let tangent = -su * e1 + cu * e2;
        let ring = big + small * cv;
        let p = self.center.as_dvec3() + ring * rho + small * sv * a;
        let ps = TAU * ring * tangent;
        let pt = TAU * small * (-sv * rho + cv * a);
        Eval { p, ps, pt }
    }

    /// Grid vertex; both directions are periodic, so index `n` is index `0`.
    pub(crate) fn grid_point(&self, i: u32, j: u32, nu: u32, nv: u32) -> DVec3 {
        let s = f64::from(i % nu) / f64::from(nu);
        let t = f64::from(j % nv) / f64::from(nv);
        self.eval_trig((TAU * s).sin_cos(), (TAU * t).sin_cos()).p
    }

    pub(crate) fn bounds_over(&self, s: (f64, f64), t: (f64, f64)) -> (DVec3, DVec3) {
        let (su, cu) = sin_cos_range(TAU * s.0, TAU * s.1);
        let (sv, cv) = sin_cos_range(TAU * t.0, TAU * t.1);
        let (big, small) = (f64::from(self.major_radius), f64::from(self.minor_radius));
        let ring = cv.scale(small).add(Interval::new(big, big));
        let x = ring.mul(cu);
        let y = ring.mul(su);
        let z = sv.scale(small);
        let (e1, e2, a) = self.frame();
        let mid = self.center.as_dvec3() + x.mid() * e1 + y.mid() * e2 + z.mid() * a;
        let half = e1.abs() * x.half_width() + e2.abs() * y.half_width() + a.abs() * z.half_width();
        // The frame's own rounding: one f64 ulp per unit of extent is plenty.
        let slack = DVec3::splat(8.0 * f64::EPSILON * (big + small + mid.abs().max_element()));
        (mid - half - slack, mid + half + slack)
    }

    /// Normalised gradient of the implicit quartic (the lecture's implicit-surface normal),
    /// `∇f ∝ (|q|² + R² − r²)·q − 2R²·(x, y, 0)` in the local frame.
    pub(crate) fn implicit_normal(&self, p: DVec3) -> Option<DVec3> {
        let (e1, e2, a) = self.frame();
        let q = self.to_local(p);
        let big = f64::from(self.major_radius);
        let small = f64::from(self.minor_radius);
        let k = q.length_squared() + big * big - small * small;
        let g = k * q - 2.0 * big * big * DVec3::new(q.x, q.y, 0.0);
        (g.x * e1 + g.y * e2 + g.z * a).try_normalize()
    }
}
