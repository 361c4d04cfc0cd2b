//! Shapes: one file each, dispatched by `match` on [`Shape`] (no trait objects in the hot loop).

mod alpha;
mod mesh;
pub mod parametric;
mod plane;
mod sphere;
mod sphere_row;
#[cfg(test)]
pub(crate) mod tests;
mod triangle;

pub use alpha::AlphaMask;
pub use mesh::{MeshError, TriangleMesh};
pub use parametric::{
    BezierPatch, NewellError, Parametric, ParametricSphere, ParametricSurface, Torus,
};
pub use plane::{Plane, PlaneError, orthonormal_basis};
pub use sphere::Sphere;
pub use sphere_row::SphereRow;
pub use triangle::{Triangle, WatertightRay};

pub use crate::hit::{HitGeometry, ShapeHit};

use crate::transform::{Transform, TransformError};
use illum_math::{Ray, Vec3A};

/// Every kind of surface illum can intersect.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Plane(Plane),
    Triangle(Triangle),
    /// Parametric sphere, torus or Bézier patch: tessellated, then refined by Newton's method.
    Parametric(Parametric),
    /// An indexed triangle mesh (shared so that copies of a scene cost nothing).
    Mesh(std::sync::Arc<TriangleMesh>),
}

impl Shape {
    /// Closest hit with `0 < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(p) => p.intersect(ray, t_max),
            Shape::Triangle(t) => t.intersect(ray, t_max),
            Shape::Parametric(p) => p.intersect(ray, t_max),
            // Reference path (the accelerator tests one triangle at a time): every triangle.
            Shape::Mesh(m) => {
                let mut best: Option<ShapeHit> = None;
                for face in 0..m.len() {
                    let limit = best.map_or(t_max, |b| b.t);
                    if let Some(h) = m.triangle(face).and_then(|t| t.intersect(ray, limit)) {
                        best = Some(ShapeHit {
                            sub: face as u32,
                            ..h
                        });
                    }
                }
                best
            }
        }
    }

    /// How many times the segment `0 < t < t_max` crosses the surface (shadow transmission
    /// multiplies by `transmit` once per crossing).
    #[inline]
    pub fn crossings(&self, ray: &Ray, t_max: f32) -> u32 {
        match self {
            Shape::Sphere(s) => s.crossings(ray, t_max),
            Shape::Plane(p) => u32::from(p.intersect(ray, t_max).is_some()),
            Shape::Triangle(t) => u32::from(t.intersect(ray, t_max).is_some()),
            Shape::Parametric(p) => p.crossings(ray, t_max),
            Shape::Mesh(m) => (0..m.len())
                .filter(|&f| {
                    m.triangle(f)
                        .and_then(|t| t.intersect(ray, t_max))
                        .is_some()
                })
                .count() as u32,
        }
    }

    /// Full geometry at a hit found by [`Shape::intersect`] on the same ray.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: ShapeHit) -> HitGeometry {
        match self {
            Shape::Sphere(s) => s.surface(ray, hit),
            Shape::Plane(p) => p.surface(ray, hit),
            Shape::Triangle(t) => t.surface(hit),
            Shape::Parametric(p) => p.cell_surface(ray, hit),
            Shape::Mesh(m) => {
                let face = hit.sub as usize;
                match m.triangle(face) {
                    Some(tri) => m.surface(face, &tri, hit, ray.dir),
                    None => unreachable!("a zero-area triangle is never hit"),
                }
            }
        }
    }

    /// Whether `hit` (from [`Shape::intersect`] on `ray`) came from the side the shape's
    /// normal `geom_normal` points to: from the root chosen for spheres (closed shapes know
    /// their outside), from the sign of `n·d` for open surfaces.
    #[inline]
    pub fn front_face(&self, ray: &Ray, hit: &ShapeHit, geom_normal: Vec3A) -> bool {
        match self {
            Shape::Sphere(_) => Sphere::front_face(hit),
            _ => geom_normal.dot(ray.dir) < 0.0,
        }
    }

    /// World-space bounds `(min, max)`; `None` for unbounded shapes (planes).
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        match self {
            Shape::Sphere(s) => Some(s.bounds()),
            Shape::Plane(_) => None,
            Shape::Triangle(t) => Some(t.bounds()),
            Shape::Parametric(p) => Some(p.bounds()),
            Shape::Mesh(m) => {
                let mut lo = Vec3A::splat(f32::INFINITY);
                let mut hi = Vec3A::splat(f32::NEG_INFINITY);
                for p in m.positions() {
                    lo = lo.min(*p);
                    hi = hi.max(*p);
                }
                (lo.cmple(hi).all()).then_some((lo, hi))
            }
        }
    }

    /// The shape under the affine map `tr` (for the scene loader).
    ///
    /// - Triangles and Bézier patches: any invertible map; vertices and control points are
    ///   mapped. A mirroring map (`det < 0`) would turn the cross-product normal to the other
    ///   side of the surface (`Ma × Mb = det M · M⁻ᵀ(a × b)`), so it also reverses the triangle's
    ///   winding (swaps `p1`, `p2`) or transposes the patch's control grid.
    /// - Planes: any invertible map; the normal goes through `M⁻ᵀ` (a point on the plane
    ///   through `M`).
    /// - Spheres (implicit and parametric) and tori: similarities only (rotation, reflection,
    ///   uniform scale, translation), since they are stored by centre and radii and an ellipsoid
    ///   is neither. Anything else is [`TransformError::NotSimilarity`]; tessellate such a shape
    ///   into a mesh or a patch first.
    pub fn transformed(&self, tr: &Transform) -> Result<Shape, TransformError> {
        match self {
            Shape::Sphere(s) => {
                let scale = tr.similarity_scale().ok_or(TransformError::NotSimilarity)?;
                Sphere::new(tr.point(s.center), s.radius * scale)
                    .map(Shape::Sphere)
                    .ok_or(TransformError::Degenerate)
            }
            Shape::Plane(p) => {
                let n = tr.normal(p.normal);
                let on_plane = tr.point(p.normal * p.offset);
                let offset = f64::from(n.x) * f64::from(on_plane.x)
                    + f64::from(n.y) * f64::from(on_plane.y)
                    + f64::from(n.z) * f64::from(on_plane.z);
                Plane::from_normal_offset(n, offset as f32)
                    .map(Shape::Plane)
                    .map_err(|_| TransformError::Degenerate)
            }
            Shape::Triangle(t) => {
                let (p0, mut p1, mut p2) = (tr.point(t.p0), tr.point(t.p1), tr.point(t.p2));
                if tr.determinant() < 0.0 {
                    std::mem::swap(&mut p1, &mut p2);
                }
                Triangle::new(p0, p1, p2)
                    .map(Shape::Triangle)
                    .ok_or(TransformError::Degenerate)
            }
            Shape::Parametric(p) => p.transformed(tr).map(Shape::Parametric),
            Shape::Mesh(m) => Ok(Shape::Mesh(std::sync::Arc::new(m.transformed(tr)))),
        }
    }
}
