//! `kind = "plane"`: given as `normal` + `offset` (n·p = offset), `equation` [a, b, c, d]
//! (ax + by + cz + d = 0) or three `points`.

use crate::toml_reader::{Result, Table};
use illum_geometry::{Plane, Shape};

pub const KEYS: &[&str] = &["normal", "offset", "equation", "points"];

pub fn shape(t: &Table<'_, '_>) -> Result<Shape> {
    plane(t).map(Shape::Plane)
}

fn plane(t: &Table<'_, '_>) -> Result<Plane> {
    let forms = [
        t.has("normal") || t.has("offset"),
        t.has("equation"),
        t.has("points"),
    ];
    match forms.iter().filter(|f| **f).count() {
        0 => {
            return Err(
                t.error("a plane needs one of: `normal` + `offset`, `equation`, or `points`")
            );
        }
        1 => {}
        _ => {
            let second = ["equation", "points"]
                .into_iter()
                .find(|k| t.has(k))
                .unwrap_or("points");
            return Err(t.get(second).map_or_else(
                || t.error("give a plane in one form only"),
                |v| v.error("give a plane in one form only: `normal` + `offset`, `equation`, or `points`"),
            ));
        }
    }
    if forms[0] {
        let nv = t.require("normal")?;
        let n = nv.direction()?;
        let offset = t.req("offset", |v| v.f32())?;
        Plane::from_normal_offset(n, offset).map_err(|e| nv.error(e.to_string()))
    } else if forms[1] {
        let v = t.require("equation")?;
        let [a, b, c, d] = v.floats::<4>()?;
        Plane::from_equation(a, b, c, d)
            .map_err(|e| v.error(format!("{e} ([a, b, c] of ax + by + cz + d = 0)")))
    } else {
        let v = t.require("points")?;
        let items = v.array()?;
        if items.len() != 3 {
            return Err(v.error(format!(
                "a plane through points needs exactly 3 points, found {}",
                items.len()
            )));
        }
        let p = [items[0].vec3()?, items[1].vec3()?, items[2].vec3()?];
        Plane::from_points(p[0], p[1], p[2]).map_err(|e| v.error(e.to_string()))
    }
}
