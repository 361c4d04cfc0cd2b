//! The second pass over an OBJ file, once the prescan has validated it and the vertex lines
//! are in place (`vertices.rs`): parses the faces straight into the arrays the mesh keeps, each
//! allocated once at its counted size (the OBJ bytes are the only transient;
//! docs/performance.md, "Memory").
//!
//! The semantics are tobj's (a common Rust OBJ reader, kept as the tests' reference):
//! `v x y z w` divides by `w`; `v x y z r g b` ignores the colour; `usemtl` selects among the
//! materials of the `mtllib` files read before it; `vt u v [w]` is a texture coordinate
//! (`w` ignored); `o`, `g`, `s`, `l` and `p` carry no surface. Polygons are fanned from their first vertex. Beyond tobj, what exporters write and
//! assimp, Blender, pbrt and Mitsuba accept is stepped over with one warning each: fan
//! triangles without area (a polygon that repeats a vertex, corners that coincide), `usemtl`
//! or `mtllib` without a name, and an unreadable MTL file when the scene gives the object its
//! material.

use super::chunks::Chunk;
use super::faces::{FaceArrays, FileFaces, PieceMaterials, read_faces};
use super::mesh::ObjMesh;
use super::prescan::Prescan;
use crate::error::SceneError;
use crate::mtl::parse_mtl;
use crate::wavefront_text::{Line, located, warning};
use illum_math::{Vec2, Vec3A};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Whether a mesh needs its MTL files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MtlUse {
    /// The faces take their materials from the MTL files: one that cannot be read is an error.
    Required,
    /// The scene gives the object its material: an MTL file that cannot be read is a warning.
    Optional,
}

/// Reads the MTL file an `mtllib` names: its path and bytes, or the path looked in and why it
/// could not be read.
pub type MtlReader<'a> = dyn Fn(&Path) -> Result<(PathBuf, Vec<u8>), (PathBuf, String)> + 'a;

pub struct Builder<'a> {
    file: &'a Path,
    text: &'a [u8],
    mtl_use: MtlUse,
    read_mtl: &'a MtlReader<'a>,
    mesh: ObjMesh,
    /// Vertex normals in the file, before the flat ones appended after them.
    file_normals: u64,
    /// Texture coordinates in the file, before the `(0, 0)` of faces without them.
    texcoords_in_file: u64,
    /// Flat normals of faces without vertex normals (in a file where some face has them); they
    /// go after the file's own normals: `normals[file_normals + k]`.
    flat: Vec<Vec3A>,
    any_normals: bool,
    /// Some face has texture coordinates (then every face gets a row of `triangle_uvs`).
    any_uvs: bool,
    /// Material index of each name (a later definition of a name wins, as in tobj).
    by_name: HashMap<String, u32>,
    current: Option<u32>,
    /// Fan triangles without area, and the line of the first.
    degenerate: (usize, u32),
}

impl<'a> Builder<'a> {
    pub fn new(
        file: &'a Path,
        text: &'a [u8],
        scan: &Prescan,
        (positions, normals): (Vec<Vec3A>, Vec<Vec3A>),
        mtl_use: MtlUse,
        read_mtl: &'a MtlReader<'a>,
    ) -> Builder<'a> {
        Builder {
            file,
            text,
            mtl_use,
            read_mtl,
            mesh: ObjMesh {
                file: file.to_path_buf(),
                positions,
                triangles: Vec::new(),
                triangle_lines: Vec::new(),
                triangle_materials: Vec::new(),
                materials: Vec::new(),
                normals,
                triangle_normals: Vec::new(),
                uvs: Vec::new(),
                triangle_uvs: Vec::new(),
                warnings: Vec::new(),
            },
            file_normals: scan.normals,
            texcoords_in_file: scan.texcoords,
            flat: Vec::new(),
            any_normals: false,
            any_uvs: false,
            by_name: HashMap::new(),
            current: None,
            degenerate: (0, 0),
        }
    }

    /// The faces (and `vt` lines): first the `mtllib` and `usemtl` lines in file order, in the
    /// pieces that have them, for the material each piece starts with and each `usemtl`
    /// selects; then every piece in parallel (`faces.rs`).
    pub fn faces(&mut self, chunks: &[Chunk], scan: &Prescan) -> Result<(), SceneError> {
        let mut materials = Vec::with_capacity(chunks.len());
        for (c, p) in chunks.iter().zip(&scan.pieces) {
            let mut m = PieceMaterials {
                start: self.current,
                after_usemtl: Vec::new(),
            };
            if p.material_lines {
                for line in c.lines(self.text) {
                    match line.head() {
                        b"mtllib" => self.mtllib(&line)?,
                        b"usemtl" => {
                            self.usemtl(&line);
                            m.after_usemtl.push(self.current);
                        }
                        _ => {}
                    }
                }
            }
            materials.push(m);
        }
        self.any_normals = scan.pieces.iter().any(|p| p.with_normals);
        self.any_uvs = scan.pieces.iter().any(|p| p.with_uvs);
        let n = usize::try_from(scan.triangles).unwrap_or(0);
        let rows = |on: bool| if on { vec![[0u32; 3]; n] } else { Vec::new() };
        let flat_count: u64 = scan.pieces.iter().map(|p| p.without_normals).sum();
        let mesh = &mut self.mesh;
        mesh.triangles = vec![[0; 3]; n];
        mesh.triangle_lines = vec![0; n];
        mesh.triangle_materials = vec![None; n];
        mesh.triangle_uvs = rows(self.any_uvs);
        mesh.triangle_normals = rows(self.any_normals);
        self.flat = if self.any_normals {
            vec![Vec3A::ZERO; usize::try_from(flat_count).unwrap_or(0)]
        } else {
            Vec::new()
        };
        mesh.uvs = vec![Vec2::ZERO; usize::try_from(self.texcoords_in_file).unwrap_or(0)];
        let file = FileFaces {
            file: self.file,
            text: self.text,
            positions: &mesh.positions,
            any_normals: self.any_normals,
            any_uvs: self.any_uvs,
            normals: self.file_normals,
            texcoords: self.texcoords_in_file,
        };
        let out = FaceArrays {
            triangles: &mut mesh.triangles,
            lines: &mut mesh.triangle_lines,
            materials: &mut mesh.triangle_materials,
            uv_rows: &mut mesh.triangle_uvs,
            normal_rows: &mut mesh.triangle_normals,
            flat: &mut self.flat,
            texcoords: &mut mesh.uvs,
        };
        self.degenerate = read_faces(&file, chunks, &scan.pieces, &materials, out)?;
        Ok(())
    }

    /// `mtllib NAME`: the MTL file beside the OBJ.
    fn mtllib(&mut self, line: &Line<'_>) -> Result<(), SceneError> {
        let name = line.rest();
        if name.is_empty() {
            self.warn(line, "mtllib", "`mtllib` without a file name: ignored");
            return Ok(());
        }
        let here = |m: String| located(self.file, self.text, line.span(), "mtllib", m);
        let read = (self.read_mtl)(Path::new(&*name));
        let parsed = match read {
            Ok((path, bytes)) => parse_mtl(&path, &bytes, &mut self.mesh.warnings),
            Err((path, why)) => Err(here(format!(
                "cannot read the MTL file `{name}` (looked in {}): {why}",
                path.display()
            ))),
        };
        match (parsed, self.mtl_use) {
            (Ok(list), _) => {
                for m in list {
                    let index = self.mesh.materials.len() as u32;
                    self.by_name.insert(m.name.clone(), index);
                    self.mesh.materials.push(m);
                }
                Ok(())
            }
            (Err(e), MtlUse::Required) => Err(e),
            (Err(e), MtlUse::Optional) => {
                self.mesh.warnings.push(format!(
                    "{} (not needed: the object's `material` is used)",
                    e.one_line()
                ));
                Ok(())
            }
        }
    }

    fn warn(&mut self, line: &Line<'_>, key: &str, message: &str) {
        let w = warning(self.file, line.number, key, message);
        self.mesh.warnings.push(w);
    }

    /// `usemtl NAME`: the material of the faces that follow (an unknown name: none).
    fn usemtl(&mut self, line: &Line<'_>) {
        let name = line.rest();
        if name.is_empty() {
            let m = "`usemtl` without a name: the faces that follow get the default material";
            self.warn(line, "usemtl", m);
            self.current = None;
            return;
        }
        self.current = self.by_name.get(&*name).copied();
    }

    /// The mesh, with its warnings.
    pub fn finish(mut self) -> Result<ObjMesh, SceneError> {
        let mesh = &mut self.mesh;
        if self.any_normals {
            mesh.normals.extend(self.flat);
        } else {
            // Vertex normals are kept only when some face has them (geometric normals
            // otherwise: no interpolation cost, no memory).
            mesh.normals = Vec::new();
        }
        if !self.any_uvs {
            mesh.uvs = Vec::new();
        } else if mesh
            .triangle_uvs
            .iter()
            .flatten()
            .any(|&k| u64::from(k) == self.texcoords_in_file)
        {
            mesh.uvs.push(Vec2::ZERO);
        }
        if !mesh.uvs.iter().all(|t| t.is_finite()) {
            return Err(SceneError::new(
                self.file,
                None,
                "vt",
                "a texture coordinate is not a finite number",
            ));
        }
        if let (n @ 1.., line) = self.degenerate {
            let m = format!(
                "{n} triangle(s) without area skipped (a polygon repeating a vertex, or corners \
                 that coincide or are collinear); the first comes from this face"
            );
            mesh.warnings.push(warning(self.file, line, "f", &m));
        }
        if !mesh.normals.iter().all(|n| n.is_finite()) {
            return Err(SceneError::new(
                self.file,
                None,
                "vn",
                "a vertex normal is not a finite number",
            ));
        }
        if mesh.positions.len() > u32::MAX as usize {
            return Err(SceneError::new(
                self.file,
                None,
                "v",
                "more than 2^32 vertices",
            ));
        }
        Ok(self.mesh)
    }
}
