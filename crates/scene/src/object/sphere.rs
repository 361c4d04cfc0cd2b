//! `kind = "sphere"`: the implicit sphere `|p − c| = r`.

use crate::toml_reader::{Result, Table};
use illum_geometry::{Shape, Sphere};

pub const KEYS: &[&str] = &["center", "radius"];

pub fn shape(t: &Table<'_, '_>) -> Result<Shape> {
    let center = t.req("center", |v| v.vec3())?;
    let radius = t.req("radius", |v| v.positive())?;
    Sphere::new(center, radius)
        .map(Shape::Sphere)
        .ok_or_else(|| t.error("invalid sphere"))
}
