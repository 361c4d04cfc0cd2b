//! The object kinds beyond the foundation's sphere, plane and triangle: parametric surfaces
//! (the lecture's `n = ∂p/∂u × ∂p/∂v`), the Utah teapot, and the transform keys every object
//! kind accepts.

use crate::doc::{Result, Table, Value};
use illum_geometry::shape::parametric::{parse_newell, teapot};
use illum_geometry::{
    BezierPatch, Parametric, ParametricSphere, ParametricSurface, Shape, Torus, Transform,
    TransformError,
};
use illum_math::{Mat3A, Vec3A};
use std::path::Path;
use std::sync::Arc;

/// Keys every object kind accepts to place it.
pub const TRANSFORM_KEYS: &[&str] = &["translate", "rotate", "scale"];
/// Keys of the parametric kinds: the accuracy/time knob.
pub const PARAMETRIC_KEYS: &[&str] = &["tessellation", "exact"];
/// Default grid resolution of parametric surfaces (cells per unit parameter range; see
/// `illum_geometry::Parametric::new`).
pub const DEFAULT_TESSELLATION: u32 = 16;

fn positive(v: &Value<'_, '_>) -> Result<f32> {
    let x = v.f32()?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(v.error(format!("must be > 0, found {x}")))
    }
}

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
    let tr = Transform::new(linear, translate).map_err(|e| {
        t.get(key)
            .map_or_else(|| t.error(e.to_string()), |v| v.error(e.to_string()))
    })?;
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
        t.get(key)
            .map_or_else(|| t.error(msg.clone()), |v| v.error(msg.clone()))
    })
}

fn parametric(t: &Table<'_, '_>, surface: ParametricSurface) -> Result<Shape> {
    let tessellation = t.or("tessellation", DEFAULT_TESSELLATION, |v| {
        let n = v.u32()?;
        if (2..=4096).contains(&n) {
            Ok(n)
        } else {
            Err(v.error(format!("must be between 2 and 4096, found {n}")))
        }
    })?;
    let exact = t.or("exact", true, |v| v.bool())?;
    Parametric::new(surface, tessellation, exact)
        .map(Shape::Parametric)
        .ok_or_else(|| t.error("the surface is degenerate at this tessellation"))
}

/// The shapes of one parametric object (`teapot` gives 32 patches).
pub fn parametric_shapes(kind: &str, t: &Table<'_, '_>, scene_file: &Path) -> Result<Vec<Shape>> {
    match kind {
        "parametric_sphere" => {
            let center = t.req("center", |v| v.vec3())?;
            let radius = t.req("radius", positive)?;
            let s =
                ParametricSphere::new(center, radius).ok_or_else(|| t.error("invalid sphere"))?;
            Ok(vec![parametric(t, ParametricSurface::Sphere(s))?])
        }
        "torus" => {
            let center = t.req("center", |v| v.vec3())?;
            let axis = t.or("axis", Vec3A::Y, |v| v.direction())?;
            let major = t.req("major_radius", positive)?;
            let minor_v = t.require("minor_radius")?;
            let minor = positive(&minor_v)?;
            if minor >= major {
                return Err(minor_v.error(format!("must be smaller than major_radius ({major}): a self-intersecting (spindle) torus is not supported")));
            }
            let torus =
                Torus::new(center, axis, major, minor).ok_or_else(|| t.error("invalid torus"))?;
            Ok(vec![parametric(t, ParametricSurface::Torus(torus))?])
        }
        "bezier_patch" => {
            let patches = match (t.get("control_points"), t.get("path")) {
                (Some(_), Some(p)) => return Err(p.error("give either `control_points` or `path`, not both")),
                (None, None) => return Err(t.error("a bezier_patch needs `control_points` (16 points, row by row) or `path` (a Newell patch file)")),
                (Some(v), None) => {
                    let items = v.array()?;
                    if items.len() != 16 {
                        return Err(v.error(format!("a bicubic patch has 16 control points, found {}", items.len())));
                    }
                    let mut pts = [Vec3A::ZERO; 16];
                    for (p, item) in pts.iter_mut().zip(&items) {
                        *p = item.vec3()?;
                    }
                    vec![BezierPatch::new(pts).ok_or_else(|| v.error("the control points do not span a surface"))?]
                }
                (None, Some(v)) => {
                    let rel = v.str()?;
                    let path = scene_file.parent().unwrap_or(Path::new(".")).join(rel);
                    let text = std::fs::read_to_string(&path).map_err(|e| v.error(format!("cannot read patch file {}: {e}", path.display())))?;
                    parse_newell(&text).map_err(|e| v.error(format!("{}: {e}", path.display())))?
                }
            };
            patches
                .into_iter()
                .map(|p| parametric(t, ParametricSurface::Bezier(Arc::new(p))))
                .collect()
        }
        _ => teapot()
            .into_iter()
            .map(|p| parametric(t, ParametricSurface::Bezier(Arc::new(p))))
            .collect(),
    }
}
