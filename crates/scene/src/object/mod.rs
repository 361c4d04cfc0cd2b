//! `[[object]]` tables: one file per kind (as Mitsuba keeps one plugin per file), dispatched
//! from [`KINDS`]. A new kind is a file with its keys and shape constructor, one row in
//! [`KINDS`] and one arm in [`object`].

pub mod mesh;
pub mod parametric;
pub mod plane;
pub mod sphere;
pub mod transform;
pub mod triangle;

use crate::limits::Limits;
use crate::material::Materials;
use crate::toml_reader::{Result, Table};
use illum_geometry::{PlanarMap, Primitive};
use illum_math::{Vec2, Vec3A};
use transform::{TRANSFORM_KEYS, place, transform};

/// Every kind: its name, its own keys, whether it takes the parametric keys.
pub const KINDS: &[(&str, &[&str], bool)] = &[
    ("sphere", sphere::KEYS, false),
    ("plane", plane::KEYS, false),
    ("triangle", triangle::KEYS, false),
    ("mesh", mesh::KEYS, false),
    ("parametric_sphere", parametric::SPHERE_KEYS, true),
    ("torus", parametric::TORUS_KEYS, true),
    ("bezier_patch", parametric::BEZIER_KEYS, true),
    ("teapot", &[], true),
];

/// Keys every kind accepts besides its own and the transform.
const COMMON_KEYS: &[&str] = &["kind", "material", "name", "uv_origin", "uv_scale"];

/// The object's planar texture mapping (`uv_origin`, world point, default the origin;
/// `uv_scale`, world units per repeat along the two tangent axes, a number or a pair, > 0,
/// default 1): used where the surface has no coordinates of its own.
pub fn planar_map(t: &Table<'_, '_>) -> Result<PlanarMap> {
    let origin = t.or("uv_origin", Vec3A::ZERO, |v| v.vec3())?;
    let scale = t.or("uv_scale", Vec2::ONE, |v| {
        let s = match v.floats::<2>() {
            Ok(s) => Vec2::from(s),
            Err(_) => Vec2::splat(v.f32()?),
        };
        if s.x > 0.0 && s.y > 0.0 && s.is_finite() {
            Ok(s)
        } else {
            Err(v.error(format!("must be > 0, found {s}")))
        }
    })?;
    Ok(PlanarMap { origin, scale })
}

/// Adds the primitives of one `[[object]]`; returns its kind. Meshes may add their MTL
/// materials to `materials` and report what they stepped over in `warnings`.
pub fn object(
    t: &Table<'_, '_>,
    limits: &Limits,
    materials: &mut Materials,
    warnings: &mut Vec<String>,
    prims: &mut Vec<Primitive>,
) -> Result<&'static str> {
    let names: Vec<&'static str> = KINDS.iter().map(|k| k.0).collect();
    let kind = t.require("kind")?.choice(&names)?;
    let (_, keys, parametric) = KINDS
        .iter()
        .find(|k| k.0 == kind)
        .copied()
        .unwrap_or_default();
    let mut allowed: Vec<&str> = COMMON_KEYS.to_vec();
    allowed.extend_from_slice(keys);
    allowed.extend_from_slice(TRANSFORM_KEYS);
    if parametric {
        allowed.extend_from_slice(parametric::PARAMETRIC_KEYS);
    }
    t.check_keys(&allowed)?;
    let tr = transform(t)?;
    if kind == "mesh" {
        let (shape, material) = mesh::mesh(t, limits, materials, warnings)?;
        let key = tr.as_ref().map(|(_, key)| *key);
        let before = key.map_or(0, |_| mesh::zero_area_faces(&shape));
        let shape = place(t, shape, tr)?;
        // The OBJ reader warned about the faces without area in the file; a transform can
        // collapse more (a tiny scale), and the accelerator skips those too: say so here,
        // where the key that did it is known, so every skipped triangle has its warning.
        if let Some(key) = key {
            let after = mesh::zero_area_faces(&shape);
            if after > before {
                warnings.push(
                    t.error_at(
                        key,
                        format!(
                            "{} more triangle(s) have no area after the transform and are skipped",
                            after - before
                        ),
                    )
                    .one_line(),
                );
            }
        }
        prims.push(Primitive { shape, material });
        return Ok(kind);
    }
    let material = materials.reference(t)?;
    let shapes = match kind {
        "sphere" => vec![sphere::shape(t)?],
        "plane" => vec![plane::shape(t)?],
        "triangle" => vec![triangle::shape(t)?],
        "parametric_sphere" => parametric::sphere(t)?,
        "torus" => parametric::torus(t)?,
        "bezier_patch" => parametric::bezier(t, t.src.file)?,
        _ => parametric::teapot_patches(t)?,
    };
    for shape in shapes {
        prims.push(Primitive {
            shape: place(t, shape, tr)?,
            material,
        });
    }
    Ok(kind)
}
