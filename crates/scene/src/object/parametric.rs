//! The parametric kinds — `parametric_sphere`, `torus`, `bezier_patch`, `teapot` — with their
//! accuracy/time knob (`tessellation`, `exact`): the lecture's `n = ∂p/∂u × ∂p/∂v`.

use crate::toml_reader::{Result, Table};
use illum_geometry::shape::parametric::{DEFAULT_TESSELLATION, parse_newell, teapot};
use illum_geometry::{BezierPatch, Parametric, ParametricSphere, ParametricSurface, Shape, Torus};
use illum_math::Vec3A;
use std::path::Path;
use std::sync::Arc;

/// Keys of every parametric kind.
pub const PARAMETRIC_KEYS: &[&str] = &["tessellation", "exact"];
pub const SPHERE_KEYS: &[&str] = &["center", "radius"];
pub const TORUS_KEYS: &[&str] = &["center", "axis", "major_radius", "minor_radius"];
pub const BEZIER_KEYS: &[&str] = &["control_points", "path"];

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

/// `kind = "parametric_sphere"`: `p(u,v) = c + r·(cos u sin v, cos u cos v, sin u)`.
pub fn sphere(t: &Table<'_, '_>) -> Result<Vec<Shape>> {
    let center = t.req("center", |v| v.vec3())?;
    let radius = t.req("radius", |v| v.positive())?;
    let s = ParametricSphere::new(center, radius).ok_or_else(|| t.error("invalid sphere"))?;
    Ok(vec![parametric(t, ParametricSurface::Sphere(s))?])
}

/// `kind = "torus"`: a ring torus (`minor_radius < major_radius`) about `axis`.
pub fn torus(t: &Table<'_, '_>) -> Result<Vec<Shape>> {
    let center = t.req("center", |v| v.vec3())?;
    let axis = t.or("axis", Vec3A::Y, |v| v.direction())?;
    let major = t.req("major_radius", |v| v.positive())?;
    let minor_v = t.require("minor_radius")?;
    let minor = minor_v.positive()?;
    if minor >= major {
        return Err(minor_v.error(format!(
            "must be smaller than major_radius ({major}): a self-intersecting (spindle) torus \
             is not supported"
        )));
    }
    let torus = Torus::new(center, axis, major, minor).ok_or_else(|| t.error("invalid torus"))?;
    Ok(vec![parametric(t, ParametricSurface::Torus(torus))?])
}

/// `kind = "bezier_patch"`: 16 `control_points` row by row, or a Newell patch file at `path`
/// (relative to the scene file).
pub fn bezier(t: &Table<'_, '_>, scene_file: &Path) -> Result<Vec<Shape>> {
    let patches = match (t.get("control_points"), t.get("path")) {
        (Some(_), Some(p)) => {
            return Err(p.error("give either `control_points` or `path`, not both"));
        }
        (None, None) => {
            return Err(t.error(
                "a bezier_patch needs `control_points` (16 points, row by row) or `path` (a \
                 Newell patch file)",
            ));
        }
        (Some(v), None) => {
            let items = v.array()?;
            if items.len() != 16 {
                return Err(v.error(format!(
                    "a bicubic patch has 16 control points, found {}",
                    items.len()
                )));
            }
            let mut pts = [Vec3A::ZERO; 16];
            for (p, item) in pts.iter_mut().zip(&items) {
                *p = item.vec3()?;
            }
            vec![
                BezierPatch::new(pts)
                    .ok_or_else(|| v.error("the control points do not span a surface"))?,
            ]
        }
        (None, Some(v)) => {
            let rel = v.str()?;
            let path = scene_file.parent().unwrap_or(Path::new(".")).join(rel);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| v.error(format!("cannot read patch file {}: {e}", path.display())))?;
            parse_newell(&text).map_err(|e| v.error(format!("{}: {e}", path.display())))?
        }
    };
    patches
        .into_iter()
        .map(|p| parametric(t, ParametricSurface::Bezier(Arc::new(p))))
        .collect()
}

/// `kind = "teapot"`: the Utah teapot, Newell's 32 bicubic patches (z up).
pub fn teapot_patches(t: &Table<'_, '_>) -> Result<Vec<Shape>> {
    teapot()
        .into_iter()
        .map(|p| parametric(t, ParametricSurface::Bezier(Arc::new(p))))
        .collect()
}
