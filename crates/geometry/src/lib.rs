//! illum-geometry: what a ray can hit.
//!
//! Owns the shapes ([`shape`]), each with a robust intersection routine and an analytic normal
//! (the lecture's three ways: a plane's equation, an implicit surface's gradient, a parametric
//! surface's `∂p/∂u × ∂p/∂v`), the [`SurfaceHit`] record every shape fills the same way, the
//! affine [`Transform`] the scene loader places shapes with, and the single accelerator
//! ([`Accel`], one obvhs BVH) that answers closest-hit and shadow queries for the whole scene,
//! with a brute-force reference ([`accel::BruteForce`]) it is tested against. Shapes know their
//! material only as an opaque [`MaterialId`]: materials live one crate up.
// `deny`, not `forbid`: `accel/wide.rs` alone allows the one call into its AVX2 traversal loops,
// after detecting the CPU (its module doc names the benchmark that shows the need).
#![deny(unsafe_code)]
// `!(x > 0.0)` is how this crate rejects NaN together with the failing range (docs/robustness.md
// case 11: the negation of a strict test is the NaN-safe one); clippy's suggested `partial_cmp`
// hides that intent.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod hit;
pub mod shape;
#[cfg(test)]
mod test_support;
pub mod transform;
pub mod uv;

pub use accel::{Accel, BruteForce, BuildSettings, BuildStats, BvhQuality, MemoryStats, Primitive};
pub use hit::{MaterialId, SurfaceHit};
pub use shape::{
    AlphaMask, BezierPatch, MeshError, NewellError, Parametric, ParametricSphere,
    ParametricSurface, Plane, PlaneError, Shape, Sphere, Torus, Triangle, TriangleMesh,
};
pub use transform::{Transform, TransformError};
pub use uv::{PlanarMap, UvFootprint, texture_uv};
