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

use super::mesh::ObjMesh;
use super::prescan::Prescan;
use crate::error::SceneError;
use crate::mtl::parse_mtl;
use crate::wavefront_text::{Line, index, located, numbers, warning};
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
    counts: [i64; 3], // v, vt, vn defined so far
    /// Per corner of the current face: position, texture coordinate, normal.
    refs: Vec<(u32, Option<u32>, Option<u32>)>,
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
        let cap = |n: u64| usize::try_from(n).unwrap_or(0);
        Builder {
            file,
            text,
            mtl_use,
            read_mtl,
            mesh: ObjMesh {
                file: file.to_path_buf(),
                positions,
                triangles: Vec::with_capacity(cap(scan.triangles)),
                triangle_lines: Vec::with_capacity(cap(scan.triangles)),
                triangle_materials: Vec::with_capacity(cap(scan.triangles)),
                materials: Vec::new(),
                normals,
                triangle_normals: Vec::new(),
                uvs: Vec::with_capacity(cap(scan.texcoords)),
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
            counts: [0; 3],
            refs: Vec::new(),
            degenerate: (0, 0),
        }
    }

    /// One line of the file.
    pub fn line(&mut self, line: &Line<'_>) -> Result<(), SceneError> {
        match line.head() {
            b"mtllib" => self.mtllib(line)?,
            // Positions and normals are already in place (`vertices.rs`): only counted here,
            // to resolve negative indices.
            b"v" => self.counts[0] += 1,
            b"vt" => {
                let (x, _) = numbers(line.bytes);
                self.mesh.uvs.push(Vec2::new(x[0], x[1]));
                self.counts[1] += 1;
            }
            b"vn" => self.counts[2] += 1,
            b"usemtl" => self.usemtl(line),
            b"f" => self.face(line)?,
            _ => {}
        }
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

    /// `f v v v …`: fanned from its first vertex into triangles.
    fn face(&mut self, line: &Line<'_>) -> Result<(), SceneError> {
        // The prescan checked every reference: each resolves inside `counts`.
        self.refs.clear();
        let counts = self.counts;
        let words = line
            .bytes
            .split(u8::is_ascii_whitespace)
            .filter(|w| !w.is_empty());
        for w in words.skip(1) {
            let mut parts = w.split(|&b| b == b'/');
            let resolve = |part: Option<&[u8]>, slot: usize| -> Option<u32> {
                let i = index(part.filter(|p| !p.is_empty())?)?;
                let k = if i < 0 { counts[slot] + i } else { i - 1 };
                u32::try_from(k).ok()
            };
            let v = resolve(parts.next(), 0).unwrap_or(u32::MAX);
            let vt = resolve(parts.next(), 1);
            self.refs.push((v, vt, resolve(parts.next(), 2)));
        }
        let normals_given = self.refs.iter().all(|r| r.2.is_some());
        if normals_given && !self.any_normals {
            self.first_face_with_normals();
        }
        let uvs_given = self.refs.iter().all(|r| r.1.is_some());
        if uvs_given && !self.any_uvs {
            self.first_face_with_uvs();
        }
        for k in 1..self.refs.len().saturating_sub(1) {
            let corners = [self.refs[0], self.refs[k], self.refs[k + 1]];
            let t = corners.map(|r| r.0);
            let at = |i: u32| self.mesh.positions.get(i as usize).copied();
            let (Some(a), Some(b), Some(c)) = (at(t[0]), at(t[1]), at(t[2])) else {
                return Err(located(
                    self.file,
                    self.text,
                    line.span(),
                    "f",
                    "a face refers to a vertex that does not exist",
                ));
            };
            // Kept in the mesh: the accelerator skips it and counts it
            // (`bvh.mesh_degenerate_skipped`), so that count and this warning agree.
            if illum_geometry::Triangle::new(a, b, c).is_none() {
                if self.degenerate.0 == 0 {
                    self.degenerate.1 = line.number;
                }
                self.degenerate.0 += 1;
            }
            let mesh = &mut self.mesh;
            mesh.triangles.push(t);
            mesh.triangle_lines.push(line.number);
            mesh.triangle_materials.push(self.current);
            if self.any_uvs {
                // A face without coordinates: the appended (0, 0) at every corner.
                let none = self.texcoords_in_file as u32;
                mesh.triangle_uvs.push(corners.map(|r| r.1.unwrap_or(none)));
            }
            if !self.any_normals {
                continue;
            }
            if normals_given {
                mesh.triangle_normals
                    .push(corners.map(|r| r.2.unwrap_or(0)));
            } else {
                // Flat: the face's own normal at its three corners (some other face of the
                // file has vertex normals).
                let k = self.flat_normal((b - a).cross(c - a));
                self.mesh.triangle_normals.push([k; 3]);
            }
        }
        Ok(())
    }

    /// The first face with vertex normals: every face before it becomes flat.
    fn first_face_with_normals(&mut self) {
        self.any_normals = true;
        self.mesh
            .triangle_normals
            .reserve_exact(self.mesh.triangles.capacity());
        for i in 0..self.mesh.triangles.len() {
            let p = self.mesh.triangle(i);
            let k = self.flat_normal((p[1] - p[0]).cross(p[2] - p[0]));
            self.mesh.triangle_normals.push([k; 3]);
        }
    }

    /// The first face with texture coordinates: every face before it gets `(0, 0)`.
    fn first_face_with_uvs(&mut self) {
        self.any_uvs = true;
        let none = self.file_uvs_end();
        let mesh = &mut self.mesh;
        mesh.triangle_uvs.reserve_exact(mesh.triangles.capacity());
        mesh.triangle_uvs.resize(mesh.triangles.len(), [none; 3]);
    }

    /// The index of the `(0, 0)` coordinate appended after the file's own at the end.
    fn file_uvs_end(&self) -> u32 {
        self.texcoords_in_file as u32
    }

    fn flat_normal(&mut self, n: Vec3A) -> u32 {
        self.flat.push(n);
        (self.file_normals + self.flat.len() as u64 - 1) as u32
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
