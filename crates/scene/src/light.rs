//! `[[light]]` tables: point and directional lights with Phong's three colour terms.

use crate::toml_reader::{Result, Table};
use illum_math::{Rgb, Vec3A};
use illum_shading::{Light, LightKind};

pub const LIGHT_KEYS: &[&str] = &[
    "kind",
    "position",
    "direction",
    "ambient",
    "diffuse",
    "specular",
    "attenuation",
    "cast_shadows",
];

pub fn light(t: &Table<'_, '_>) -> Result<Light> {
    t.check_keys(LIGHT_KEYS)?;
    let kind = match t.require("kind")?.choice(&["point", "directional"])? {
        "point" => {
            if let Some(v) = t.get("direction") {
                return Err(v.error("a point light has a `position`, not a `direction`"));
            }
            LightKind::Point {
                position: t.req("position", |v| v.vec3())?,
            }
        }
        _ => {
            if let Some(v) = t.get("position") {
                return Err(v.error("a directional light has a `direction`, not a `position`"));
            }
            let d = t.req("direction", |v| v.direction())?;
            LightKind::Directional {
                direction: illum_math::vector::normalize_or(d, -Vec3A::Y),
            }
        }
    };
    let attenuation = t.or("attenuation", [1.0, 0.0, 0.0], |v| {
        let a = v.floats::<3>()?;
        if a.iter().any(|x| *x < 0.0) {
            return Err(v.error("attenuation coefficients [a, b, c] must not be negative"));
        }
        if a.iter().all(|x| *x == 0.0) {
            return Err(
                v.error("attenuation [0, 0, 0] would divide by zero; use [1, 0, 0] for none")
            );
        }
        Ok(a)
    })?;
    Ok(Light {
        kind,
        ambient: t.or("ambient", Rgb::ZERO, |v| v.rgb())?,
        diffuse: t.or("diffuse", Rgb::ONE, |v| v.rgb())?,
        specular: t.or("specular", Rgb::ONE, |v| v.rgb())?,
        attenuation,
        cast_shadows: t.or("cast_shadows", true, |v| v.bool())?,
    })
}
