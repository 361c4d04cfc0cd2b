//! The sphere as a parametric surface, in the lecture's parametrisation
//! `p(u, v) = c + r·(cos u sin v, cos u cos v, sin u)`, latitude `u ∈ [−π/2, π/2]`, longitude
//! `v ∈ [0, 2π)`, for which `∂p/∂u × ∂p/∂v = r·cos u·(p − c)`: the outward normal, zero at the
//! poles `u = ±π/2` on the z axis.

use glam::DVec3;
use illum_math::Vec3A;
use std::f64::consts::{PI, TAU};

use super::eval::Eval;
use super::interval::sin_cos_range;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParametricSphere {
    pub center: Vec3A,
    pub radius: f32,
}

impl ParametricSphere {
    /// `None` unless the centre is finite and `0 < radius < ∞`.
    pub fn new(center: Vec3A, radius: f32) -> Option<ParametricSphere> {
        (center.is_finite() && radius > 0.0 && radius.is_finite())
            .then_some(ParametricSphere { center, radius })
    }

    /// Lecture parameters from the normalised domain `(s, t) ∈ [0,1]²`: `u = π(s − ½)`, `v = 2πt`.
    #[inline]
    pub fn angles(s: f64, t: f64) -> (f64, f64) {
        (PI * (s - 0.5), TAU * t)
    }

    /// Point and derivatives with respect to the normalised parameters:
    /// `∂p/∂s = π·∂p/∂u`, `∂p/∂t = 2π·∂p/∂v`.
    pub(crate) fn eval(&self, s: f64, t: f64) -> Eval {
        let (u, v) = Self::angles(s, t);
        self.eval_trig(u.sin_cos(), v.sin_cos())
    }

    fn eval_trig(&self, (su, cu): (f64, f64), (sv, cv): (f64, f64)) -> Eval {
        let c = self.center.as_dvec3();
        let r = f64::from(self.radius);
        let p = c + r * DVec3::new(cu * sv, cu * cv, su);
        let dp_du = r * DVec3::new(-su * sv, -su * cv, cu);
        let dp_dv = r * DVec3::new(cu * cv, -cu * sv, 0.0);
        Eval {
            p,
            ps: PI * dp_du,
            pt: TAU * dp_dv,
        }
    }

    /// Grid vertex `(i/nu, j/nv)`, with the pole rows evaluated with exactly `cos u = 0` so that
    /// every pole vertex is the same point (f64 `cos(π/2)` is 6e-17, which would crack the fan).
    pub(crate) fn grid_point(&self, i: u32, j: u32, nu: u32, nv: u32) -> DVec3 {
        let su_cu = if i == 0 {
            (-1.0, 0.0)
        } else if i == nu {
            (1.0, 0.0)
        } else {
            Self::angles(f64::from(i) / f64::from(nu), 0.0).0.sin_cos()
        };
        let v = Self::angles(0.0, f64::from(j % nv) / f64::from(nv)).1;
        self.eval_trig(su_cu, v.sin_cos()).p
    }

    /// Conservative bounds over `[s0, s1] × [t0, t1]` (interval arithmetic on the trig ranges).
    pub(crate) fn bounds_over(&self, s: (f64, f64), t: (f64, f64)) -> (DVec3, DVec3) {
        let (u0, v0) = Self::angles(s.0, t.0);
        let (u1, v1) = Self::angles(s.1, t.1);
        let (su, cu) = sin_cos_range(u0, u1);
        let (sv, cv) = sin_cos_range(v0, v1);
        let r = f64::from(self.radius);
        let x = cu.mul(sv).scale(r);
        let y = cu.mul(cv).scale(r);
        let z = su.scale(r);
        let c = self.center.as_dvec3();
        let lo = c + DVec3::new(x.lo, y.lo, z.lo);
        let hi = c + DVec3::new(x.hi, y.hi, z.hi);
        (lo, hi)
    }

    /// The implicit form's normalised gradient `(p − c)/|p − c|` (the lecture's `∇f = 2(p − c)`).
    pub(crate) fn implicit_normal(&self, p: DVec3) -> Option<DVec3> {
        (p - self.center.as_dvec3()).try_normalize()
    }
}
