//! `kind = "triangle"`: one triangle, geometric normal `(p1 − p0) × (p2 − p0)`.

use crate::toml_reader::{Result, Table};
use illum_geometry::{Shape, Triangle};

pub const KEYS: &[&str] = &["vertices"];

pub fn shape(t: &Table<'_, '_>) -> Result<Shape> {
    let v = t.require("vertices")?;
    let items = v.array()?;
    if items.len() != 3 {
        return Err(v.error(format!("a triangle has 3 vertices, found {}", items.len())));
    }
    let p = [items[0].vec3()?, items[1].vec3()?, items[2].vec3()?];
    Triangle::new(p[0], p[1], p[2])
        .map(Shape::Triangle)
        .ok_or_else(|| {
            v.error("the three vertices are collinear or coincide: the triangle has no area")
        })
}
