//! The parametric surface families, dispatched by `match` (no trait objects).

use super::eval::Eval;
use super::{BezierPatch, ParametricSphere, Torus};
use crate::transform::{Transform, TransformError};
use glam::DVec3;
use std::sync::Arc;

/// The surface families. Every one is evaluated on the normalised domain `[0, 1]²`; the
/// `uv` a hit reports is that normalised pair.
#[derive(Clone, Debug, PartialEq)]
pub enum ParametricSurface {
    Sphere(ParametricSphere),
    Torus(Torus),
    /// Shared so that a `Shape` stays small and cheap to clone.
    Bezier(Arc<BezierPatch>),
}

impl ParametricSurface {
    #[inline]
    pub(crate) fn eval(&self, s: f64, t: f64) -> Eval {
        match self {
            ParametricSurface::Sphere(x) => x.eval(s, t),
            ParametricSurface::Torus(x) => x.eval(s, t),
            ParametricSurface::Bezier(x) => x.eval(s, t),
        }
    }

    /// Whether `s` and `t` wrap around (longitude, the torus's two angles).
    #[inline]
    pub(super) fn periodic(&self) -> [bool; 2] {
        match self {
            ParametricSurface::Sphere(_) => [false, true],
            ParametricSurface::Torus(_) => [true, true],
            ParametricSurface::Bezier(_) => [false, false],
        }
    }

    /// Grid cells `(nu, nv)` for a tessellation `n`: the sphere's longitude spans twice its
    /// latitude's angle and the torus's major circle is the long way round, so they get `2n`.
    pub(super) fn grid_dims(&self, n: u32) -> (u32, u32) {
        match self {
            ParametricSurface::Sphere(_) => (n, 2 * n),
            ParametricSurface::Torus(_) => (2 * n, n),
            ParametricSurface::Bezier(_) => (n, n),
        }
    }

    pub(super) fn grid_point(&self, i: u32, j: u32, nu: u32, nv: u32) -> DVec3 {
        match self {
            ParametricSurface::Sphere(x) => x.grid_point(i, j, nu, nv),
            ParametricSurface::Torus(x) => x.grid_point(i, j, nu, nv),
            ParametricSurface::Bezier(x) => {
                x.eval(f64::from(i) / f64::from(nu), f64::from(j) / f64::from(nv))
                    .p
            }
        }
    }

    pub(super) fn bounds_over(&self, s: (f64, f64), t: (f64, f64)) -> (DVec3, DVec3) {
        match self {
            ParametricSurface::Sphere(x) => x.bounds_over(s, t),
            ParametricSurface::Torus(x) => x.bounds_over(s, t),
            ParametricSurface::Bezier(x) => x.bounds_over(s, t),
        }
    }

    /// The implicit form's unit gradient, for the surfaces that have one.
    pub(super) fn implicit_normal(&self, p: DVec3) -> Option<DVec3> {
        match self {
            ParametricSurface::Sphere(x) => x.implicit_normal(p),
            ParametricSurface::Torus(x) => x.implicit_normal(p),
            ParametricSurface::Bezier(_) => None,
        }
    }

    /// Spheres and tori: similarities only (they are stored by centre and radii). Patches: any
    /// affine map (Bézier patches are affinely invariant: transforming the control points
    /// transforms the surface); a mirroring map transposes the control grid so that
    /// `∂p/∂u × ∂p/∂v` keeps pointing to the same side of the surface (u and v swap roles).
    pub fn transformed(&self, tr: &Transform) -> Result<ParametricSurface, TransformError> {
        match self {
            ParametricSurface::Sphere(x) => {
                let scale = tr.similarity_scale().ok_or(TransformError::NotSimilarity)?;
                ParametricSphere::new(tr.point(x.center), x.radius * scale)
                    .map(ParametricSurface::Sphere)
                    .ok_or(TransformError::Degenerate)
            }
            ParametricSurface::Torus(x) => {
                let scale = tr.similarity_scale().ok_or(TransformError::NotSimilarity)?;
                // A similarity maps the axis like any direction (for it, M⁻ᵀ ∝ M).
                Torus::new(
                    tr.point(x.center),
                    tr.vector(x.axis),
                    x.major_radius * scale,
                    x.minor_radius * scale,
                )
                .map(ParametricSurface::Torus)
                .ok_or(TransformError::Degenerate)
            }
            ParametricSurface::Bezier(x) => {
                let mut points = x.points;
                for p in &mut points {
                    *p = tr.point(*p);
                }
                let patch = BezierPatch::new(points).ok_or(TransformError::NonFinite)?;
                let patch = if tr.determinant() < 0.0 {
                    patch.transposed()
                } else {
                    patch
                };
                Ok(ParametricSurface::Bezier(Arc::new(patch)))
            }
        }
    }
}
