//! The keys every object kind accepts to place it: `translate`, `rotate`, `scale`.

use crate::toml_reader::{Result, Table};
use illum_geometry::{Shape, Transform, TransformError};
use illum_math::{Mat3A, Vec3A};

pub const TRANSFORM_KEYS: &[&str] = &["translate", "rotate", "scale"];

/// `translate`, `rotate`, `scale` as one affine map `p ↦ T·R·S·p` (scale first, then rotate,
/// then translate — the usual TRS order). `rotate` is Euler angles in degrees `[x, y, z]`,
/// applied about x, then y, then z (fixed axes), or `{ axis = [x, y, z], degrees = a }`
/// (right-handed: counter-clockwise looking down the axis). `scale` is a number or `[sx, sy, sz]`.
pub fn transform(t: &Table<'_, '_>) -> Result<Option<(Transform, &'static str)>> {
    if !TRANSFORM_KEYS.iter().any(|k| t.has(k)) {
        return Ok(None);
    }
    let scale = match t.get("scale") {
        None => Vec3A::ONE,
        Some(v) => {
            let s = if v.array().is_ok() {
                v.vec3()?
            } else {
                Vec3A::splat(v.f32()?)
            };
            if s.cmpeq(Vec3A::ZERO).any() {
                return Err(v.error("a scale factor of 0 flattens the object"));
            }
            s
        }
    };
    let rotation = match t.get("rotate") {
        None => Mat3A::IDENTITY,
        Some(v) => {
            if let Ok(r) = v.table() {
                r.check_keys(&["axis", "degrees"])?;
                let axis = r.req("axis", |v| v.direction())?.normalize();
                let degrees = r.req("degrees", |v| v.f32())?;
                Mat3A::from_axis_angle(axis.into(), degrees.to_radians())
            } else {
                let [x, y, z] = v.floats::<3>()?;
                Mat3A::from_rotation_z(z.to_radians())
                    * Mat3A::from_rotation_y(y.to_radians())
                    * Mat3A::from_rotation_x(x.to_radians())
            }
        }
    };
    let translate = t.or("translate", Vec3A::ZERO, |v| v.vec3())?;
    let linear = rotation * Mat3A::from_diagonal(scale.into());
    let key = if t.has("scale") {
        "scale"
    } else if t.has("rotate") {
        "rotate"
    } else {
        "translate"
    };
    let tr = Transform::new(linear, translate).map_err(|e| t.error_at(key, e.to_string()))?;
    Ok(Some((tr, key)))
}

/// Applies the object's transform (if any) to `shape`, pointing at the key on failure.
pub fn place(
    t: &Table<'_, '_>,
    shape: Shape,
    tr: Option<(Transform, &'static str)>,
) -> Result<Shape> {
    let Some((tr, key)) = tr else {
        return Ok(shape);
    };
    shape.transformed(&tr).map_err(|e| {
        let msg = match e {
            TransformError::NotSimilarity => {
                format!("{e}; use a mesh or a bezier_patch for non-uniform scaling")
            }
            _ => e.to_string(),
        };
        t.error_at(key, msg)
    })
}
