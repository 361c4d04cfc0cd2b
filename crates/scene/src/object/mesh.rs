//! `kind = "mesh"`: an OBJ file (path relative to the scene file) with its MTL materials, or
//! every face in the object's `material` when it gives one (the MTL files are then optional);
//! or a PLY file (`.ply`, any case), whose faces take the object's `material`, else MTL's
//! default grey. An MTL material's `map_d` makes its faces a cut-out (solid where the image's
//! alpha is ≥ 0.5), which needs the OBJ's `vt` coordinates.

use crate::limits::Limits;
use crate::material::Materials;
use crate::mtl;
use crate::obj::{MtlUse, load_obj_with};
use crate::ply::load_ply;
use crate::toml_reader::{Result, Table, Value};
use illum_geometry::{AlphaMask, MaterialId, Shape, TriangleMesh};
use illum_math::Vec2;
use illum_shading::Wrap;
use std::path::Path;
use std::sync::Arc;

pub const KEYS: &[&str] = &["path"];

/// The mesh and the material of faces that name none; what loading stepped over goes to
/// `warnings`.
pub fn mesh(
    t: &Table<'_, '_>,
    limits: &Limits,
    materials: &mut Materials,
    warnings: &mut Vec<String>,
) -> Result<(Shape, MaterialId)> {
    let pv = t.require("path")?;
    let rel = pv.str()?;
    let path = t.src.file.parent().unwrap_or(Path::new(".")).join(rel);
    let scene_material = match t.get("material") {
        Some(_) => Some(materials.reference(t)?),
        None => None,
    };
    let stem = Path::new(rel)
        .file_name()
        .map_or_else(|| rel.to_string(), |n| n.to_string_lossy().into_owned());
    let is_ply = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    if is_ply {
        let material = scene_material
            .unwrap_or_else(|| materials.add(format!("{stem}:(default)"), mtl::default_material()));
        return Ok((ply_mesh(&pv, &path, limits, warnings)?, material));
    }
    let mtl_use = match scene_material {
        Some(_) => MtlUse::Optional,
        None => MtlUse::Required,
    };
    let obj = load_obj_with(&path, limits, mtl_use).map_err(|e| {
        // The OBJ's own error names its file and line; say which scene key led there.
        let mut wrapped = pv.error(format!("cannot load mesh: {e}"));
        wrapped.help = e.help;
        wrapped
    })?;
    warnings.extend(obj.warnings.iter().cloned());
    if obj.triangles.is_empty() {
        warnings.push(
            pv.error(format!(
                "{} has no faces: the object is empty",
                path.display()
            ))
            .one_line(),
        );
    }
    // Cut-out masks by material (MTL `map_d`).
    let mut masks: Vec<(MaterialId, Arc<AlphaMask>)> = Vec::new();
    let (default, face_materials) = match scene_material {
        Some(m) => (m, Vec::new()),
        None => {
            let first = materials.list.len() as MaterialId;
            for (i, m) in obj.materials.iter().enumerate() {
                if let Some(r) = &m.alpha_map {
                    let wrap = if r.clamp { Wrap::Clamp } else { Wrap::Repeat };
                    let mask = materials
                        .textures
                        .load_alpha(&r.path, wrap, limits)
                        .map_err(|why| pv.error(format!("cannot load mesh: {}", r.error(why))))?;
                    if obj.triangle_uvs.is_empty() {
                        warnings.push(
                            r.error(format!(
                                "{} has no texture coordinates (`vt`): the cut-out is not applied",
                                path.display()
                            ))
                            .one_line(),
                        );
                    } else {
                        masks.push((first + i as MaterialId, mask));
                    }
                }
                let mut material = mtl::material(m);
                let maps = [
                    (&m.ambient_map, &mut material.textures.ambient),
                    (&m.diffuse_map, &mut material.textures.diffuse),
                    (&m.specular_map, &mut material.textures.specular),
                ];
                for (map, slot) in maps {
                    let Some(r) = map else { continue };
                    let wrap = if r.clamp { Wrap::Clamp } else { Wrap::Repeat };
                    let t = materials
                        .textures
                        .load(&r.path, wrap, limits)
                        .map_err(|why| {
                            // Located at the MTL line; the scene key says which mesh led there.
                            pv.error(format!("cannot load mesh: {}", r.error(why)))
                        })?;
                    *slot = Some(t);
                }
                materials.add(format!("{stem}:{}", m.name), material);
            }
            // Faces before any `usemtl` (or naming no MTL material): MTL's default grey. A
            // mesh without faces gets it too, so its primitive names a material that exists.
            let default =
                if obj.triangle_materials.iter().any(Option::is_none) || obj.triangles.is_empty() {
                    materials.add(format!("{stem}:(default)"), mtl::default_material())
                } else {
                    first
                };
            let per_face: Vec<MaterialId> = obj
                .triangle_materials
                .iter()
                .map(|m| m.map_or(default, |i| first + i))
                .collect();
            // One material on every face: no per-face table (4 bytes per triangle).
            match per_face.first() {
                Some(&m) if per_face.iter().all(|&f| f == m) => (m, Vec::new()),
                _ => (default, per_face),
            }
        }
    };
    let mesh = TriangleMesh::new(
        obj.positions,
        obj.triangles,
        obj.normals,
        obj.triangle_normals,
        face_materials,
    )
    .and_then(|m| m.with_uvs(obj.uvs, obj.triangle_uvs))
    .map_err(|e| pv.error(format!("{}: {e}", path.display())))?
    .with_alpha_masks(masks);
    Ok((Shape::Mesh(Arc::new(mesh)), default))
}

/// A PLY mesh as a shape; its warnings go to `warnings`.
fn ply_mesh(
    pv: &Value<'_, '_>,
    path: &Path,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<Shape> {
    let ply = load_ply(path, limits).map_err(|e| {
        // The PLY's own error names its file and line; say which scene key led there.
        let mut wrapped = pv.error(format!("cannot load mesh: {e}"));
        wrapped.help = e.help;
        wrapped
    })?;
    warnings.extend(ply.warnings.iter().cloned());
    if ply.triangles.is_empty() {
        warnings.push(
            pv.error(format!(
                "{} has no faces: the object is empty",
                path.display()
            ))
            .one_line(),
        );
    }
    // Per-vertex normals: each corner's normal index is its position index.
    let normal_indices = if ply.normals.is_empty() {
        Vec::new()
    } else {
        ply.triangles.clone()
    };
    // Per-vertex texture coordinates likewise share the position indices.
    let uv_indices = if ply.uvs.is_empty() {
        Vec::new()
    } else {
        ply.triangles.clone()
    };
    let uvs = ply.uvs.iter().map(|&t| Vec2::from_array(t)).collect();
    let mesh = TriangleMesh::new(
        ply.positions,
        ply.triangles,
        ply.normals,
        normal_indices,
        Vec::new(),
    )
    .and_then(|m| m.with_uvs(uvs, uv_indices))
    .map_err(|e| pv.error(format!("{}: {e}", path.display())))?;
    Ok(Shape::Mesh(Arc::new(mesh)))
}

/// Faces of a mesh shape that have no area (the accelerator skips them).
pub fn zero_area_faces(shape: &Shape) -> usize {
    match shape {
        Shape::Mesh(m) => (0..m.len()).filter(|&f| m.triangle(f).is_none()).count(),
        _ => 0,
    }
}
