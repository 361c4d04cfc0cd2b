//! The records of a ray–surface hit, from the cheapest to the full one: [`ShapeHit`] (what a
//! shape's intersection test returns), [`HitGeometry`] (the geometry at the winning hit) and
//! [`SurfaceHit`] (that geometry with the accelerator's ids, what shading reads).

use illum_math::{Vec2, Vec3A};

/// Index of a material in the scene's material table (owned by the shading crate's users).
pub type MaterialId = u32;

/// Everything shading needs about a hit, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Ray parameter of the hit (world units along the unit direction).
    pub t: f32,
    /// Hit point, re-projected onto the surface where the shape allows it.
    pub point: Vec3A,
    /// Conservative per-component bound on the absolute error of `point` (pbrt-v4 §6.8); spawned
    /// rays leave the surface by at least this much.
    pub point_error: Vec3A,
    /// Unit geometric normal with the shape's own orientation: outward for spheres and tori, the
    /// plane's normal as written, `(v1−v0)×(v2−v0)` for triangles, `∂p/∂u × ∂p/∂v` for
    /// parametric surfaces. Not flipped toward the ray.
    pub geom_normal: Vec3A,
    /// Unit shading normal, on the same side as `geom_normal` (equal to it for analytic shapes).
    pub shading_normal: Vec3A,
    /// The ray arrived from the side `geom_normal` points to (entering a closed shape). For
    /// spheres this comes from the root chosen, not from an f32 `n·d` that can be wrong at
    /// grazing angles.
    pub front_face: bool,
    /// Surface parameters where the hit yields them for free: barycentrics `(b1, b2)` for
    /// triangles, the normalised `(u, v)` in `[0, 1]²` for parametric surfaces. `(0, 0)` for
    /// implicit spheres, whose spherical coordinates (an atan2 and an acos per hit, read by no
    /// material) are computed on demand by [`crate::Sphere::uv_at`] from `geom_normal`, and for
    /// planes, which textures map from the point ([`crate::PlanarMap`]).
    pub uv: Vec2,
    /// Index of the primitive in the accelerator's input order.
    pub prim: u32,
    /// Which part of that primitive: the face of a mesh, the grid triangle of a parametric
    /// surface, 0 else (texture lookups read a mesh face's corner coordinates by it).
    pub sub: u32,
    pub material: MaterialId,
    /// A parametric surface's exact refinement did not apply and a documented fallback
    /// produced this hit or its normal (see `shape::parametric`): Newton did not converge or
    /// left its cell, or the normal was degenerate (a pole, a collapsed patch edge). Always
    /// `false` for other shapes. Renderers sum it for `--stats`.
    pub refine_fallback: bool,
}

/// The cheap part of a hit: enough to pick the closest one. The full [`crate::SurfaceHit`] is
/// built only for the winner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    pub t: f32,
    /// Shape-specific parameters carried to [`crate::Shape::surface`] (triangle barycentrics b1, b2;
    /// refined parametric hits: the normalised surface parameters).
    pub uv: Vec2,
    /// Which part of a composite shape was hit (a parametric surface's grid triangle); 0 else.
    /// Also the last tie-breaker between hits at the same `t`, so that every traversal order
    /// picks the same one.
    pub sub: u32,
    /// A parametric refinement fell back (see [`crate::shape::parametric`]); `uv` then holds barycentrics.
    pub fallback: bool,
}

impl ShapeHit {
    #[inline]
    pub fn new(t: f32, uv: Vec2) -> ShapeHit {
        ShapeHit {
            t,
            uv,
            sub: 0,
            fallback: false,
        }
    }
}

/// Geometry of a hit, before the accelerator adds its ids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitGeometry {
    pub point: Vec3A,
    pub point_error: Vec3A,
    pub geom_normal: Vec3A,
    pub shading_normal: Vec3A,
    pub uv: Vec2,
    /// See [`crate::SurfaceHit::refine_fallback`].
    pub refine_fallback: bool,
}
