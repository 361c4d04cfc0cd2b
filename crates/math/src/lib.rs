//! illum-math: the bottom of the crate stack.
//!
//! Owns the vector types every other crate uses (re-exported from glam, so one glam minor is
//! pinned for the whole workspace — obvhs has `Vec3A` in its API), the [`Ray`] type with its
//! validity invariant (finite origin, finite non-zero unit direction), floating-point error
//! bounds in the style of pbrt-v4 §6.8 ([`float`]), guarded vector operations ([`vector`]) and
//! robust ray spawning ([`spawn`]); the randomized tests' generator ([`xorshift`]). Nothing here knows about shapes, materials or images.
#![forbid(unsafe_code)]

pub mod float;
pub mod ray;
pub mod spawn;
pub mod vector;
pub mod xorshift;

pub use glam::{Mat3A, Vec2, Vec3, Vec3A};
pub use ray::Ray;

/// Linear RGB radiance or reflectance, one f32 per channel (x = red, y = green, z = blue).
pub type Rgb = Vec3A;
