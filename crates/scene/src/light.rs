//! `[[light]]` tables: point and directional lights with Phong's three colour terms, and
//! sphere and quad area lights of constant radiance.

use crate::toml_reader::{Result, Table};
use illum_math::{Rgb, Vec3A};
use illum_shading::{AreaLight, AreaShape, Light, LightKind};

pub const LIGHT_KEYS: &[&str] = &[
    "kind",
    "position",
    "direction",
    "ambient",
    "diffuse",
    "specular",
    "attenuation",
    "cast_shadows",
    "center",
    "radius",
    "corner",
    "edge_u",
    "edge_v",
    "radiance",
    "samples",
];

/// The keys only some kinds take, each with the kinds that take it.
const KIND_KEYS: &[(&str, &[&str])] = &[
    ("position", &["point"]),
    ("direction", &["directional"]),
    ("diffuse", &["point", "directional"]),
    ("specular", &["point", "directional"]),
    ("attenuation", &["point", "directional"]),
    ("center", &["sphere"]),
    ("radius", &["sphere"]),
    ("corner", &["quad"]),
    ("edge_u", &["quad"]),
    ("edge_v", &["quad"]),
    ("radiance", &["sphere", "quad"]),
    ("samples", &["sphere", "quad"]),
];

pub fn light(t: &Table<'_, '_>) -> Result<Light> {
    t.check_keys(LIGHT_KEYS)?;
    let kind_word = t
        .require("kind")?
        .choice(&["point", "directional", "sphere", "quad"])?;
    for (key, kinds) in KIND_KEYS {
        if let Some(v) = t.get(key)
            && !kinds.contains(&kind_word)
        {
            return Err(v.error(format!(
                "a {kind_word} light has no `{key}` (it belongs to {} lights)",
                kinds.join(" and ")
            )));
        }
    }
    let kind = match kind_word {
        "point" => LightKind::Point {
            position: t.req("position", |v| v.vec3())?,
        },
        "directional" => {
            let d = t.req("direction", |v| v.direction())?;
            LightKind::Directional {
                direction: illum_math::vector::normalize_or(d, -Vec3A::Y),
            }
        }
        "sphere" => {
            let center = t.req("center", |v| v.vec3())?;
            let radius = t.req("radius", |v| v.positive())?;
            let shape = AreaShape::sphere(center, radius)
                .ok_or_else(|| t.error_at("radius", "the sphere light's radius must be > 0"))?;
            area(t, shape)?
        }
        _ => {
            let corner = t.req("corner", |v| v.vec3())?;
            let edge_u = t.req("edge_u", |v| v.vec3())?;
            let edge_v = t.req("edge_v", |v| v.vec3())?;
            let shape = AreaShape::quad(corner, edge_u, edge_v).ok_or_else(|| {
                t.error_at(
                    "edge_v",
                    "degenerate quad: edge_u and edge_v must be non-zero and not parallel (edge_u × edge_v spans its area and gives the side it emits to)",
                )
            })?;
            area(t, shape)?
        }
    };
    if let LightKind::Area(_) = kind {
        let radiance = t.req("radiance", |v| v.rgb())?;
        return Ok(Light {
            kind,
            ambient: t.or("ambient", Rgb::ZERO, |v| v.rgb())?,
            diffuse: radiance,
            specular: radiance,
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows: t.or("cast_shadows", true, |v| v.bool())?,
        });
    }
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

/// An area light of `shape` with its optional `samples` (at least 1).
fn area(t: &Table<'_, '_>, shape: AreaShape) -> Result<LightKind> {
    let samples = t.opt("samples", |v| match v.u32()? {
        0 => Err(v.error("an area light needs at least 1 sample")),
        n => Ok(n),
    })?;
    Ok(LightKind::Area(AreaLight { shape, samples }))
}
