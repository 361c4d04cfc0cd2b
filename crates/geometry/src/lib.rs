//! illum-geometry: what a ray can hit.
//!
//! Owns the shapes ([`shape`]), each with a robust intersection routine and an analytic normal
//! (the lecture's three ways: a plane's equation, an implicit surface's gradient, a parametric
//! surface's `∂p/∂u × ∂p/∂v`), the [`SurfaceHit`] record every shape fills the same way, and
//! the single accelerator ([`Accel`]) that answers closest-hit and shadow queries for the whole
//! scene. Shapes know their material only as an opaque [`MaterialId`]: materials live one crate up.
#![forbid(unsafe_code)]

pub mod accel;
pub mod hit;
pub mod shape;

pub use accel::{Accel, Primitive};
pub use hit::SurfaceHit;
pub use shape::{Plane, PlaneError, Shape, Sphere, Triangle};

/// Index of a material in the scene's material table (owned by the shading crate's users).
pub type MaterialId = u32;
