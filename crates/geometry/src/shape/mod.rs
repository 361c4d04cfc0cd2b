//! Shapes: one file each, dispatched by `match` on [`Shape`] (no trait objects in the hot loop).

mod plane;
mod sphere;
mod triangle;

pub use plane::{Plane, PlaneError, orthonormal_basis};
pub use sphere::Sphere;
pub use triangle::Triangle;

use illum_math::{Ray, Vec2, Vec3A};

/// The cheap part of a hit: enough to pick the closest one. The full [`crate::SurfaceHit`] is
/// built only for the winner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    pub t: f32,
    /// Shape-specific parameters carried to [`Shape::surface`] (triangle barycentrics b1, b2).
    pub uv: Vec2,
    /// For closed shapes: the hit is the near root of a ray starting outside (the ray enters).
    /// Decided by the root chosen, not by the sign of `n·d`, which an f32 normal can get wrong
    /// at grazing angles (robustness.md hard case 10). Open shapes fill it from `n·d`.
    pub front_face: bool,
}

/// Geometry of a hit, before the accelerator adds its ids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceGeometry {
    pub point: Vec3A,
    pub point_error: Vec3A,
    pub geom_normal: Vec3A,
    pub shading_normal: Vec3A,
    pub uv: Vec2,
    /// The ray arrived from the side `geom_normal` points to.
    pub front_face: bool,
}

/// Every kind of surface illum can intersect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Plane(Plane),
    Triangle(Triangle),
}

impl Shape {
    /// Closest hit with `0 < t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(p) => p.intersect(ray, t_max),
            Shape::Triangle(t) => t.intersect(ray, t_max),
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
        }
    }

    /// Full geometry at a hit found by [`Shape::intersect`] on the same ray.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: ShapeHit) -> SurfaceGeometry {
        match self {
            Shape::Sphere(s) => s.surface(ray, hit),
            Shape::Plane(p) => p.surface(ray, hit),
            Shape::Triangle(t) => {
                let mut g = t.surface(hit);
                g.front_face = g.geom_normal.dot(ray.dir) < 0.0;
                g
            }
        }
    }

    /// World-space bounds `(min, max)`; `None` for unbounded shapes (planes).
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        match self {
            Shape::Sphere(s) => Some(s.bounds()),
            Shape::Plane(_) => None,
            Shape::Triangle(t) => Some(t.bounds()),
        }
    }
}
