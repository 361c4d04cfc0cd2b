//! PLY meshes (Turk 1994, "The PLY Polygon File Format"; the layout pbrt-v4 and Mitsuba 3
//! read): ASCII, binary little endian and binary big endian, through the `ply-rs-bw` crate's
//! header parser and per-element readers.
//!
//! Read: the `vertex` element's `x y z` (any scalar type), `nx ny nz` (all three or none), a UV
//! pair (`u v`, `s t`, `texture_u texture_v` or `texture_s texture_t`, the first present), and
//! the `face` element's `vertex_indices` (or `vertex_index`) list of any integer types.
//! Polygons are fanned from their first vertex, as the OBJ reader does, so a quad gives the
//! same two triangles in both formats. Everything else — other properties, other elements — is
//! stepped over with one warning each, and faces without area are kept and counted in one
//! warning (the accelerator skips them), as for OBJ.
//!
//! Before anything is allocated the header's counts are checked against the bytes that follow
//! it (each element takes at least a known number of bytes) and the triangle estimate against
//! the memory limit, so a header that claims 4 billion faces is an error, not an allocation.
//! Errors name the file and, in an ASCII file, the line; in a binary file the element and its
//! byte offset.

mod body;
mod element;
mod header;

use crate::error::SceneError;
use crate::limits::Limits;
use crate::wavefront_text::warning;
use body::{Body, Place};
use element::{Face, NX, Skip, Vertex, X};
use header::Layout;
use illum_math::Vec3A;
use std::path::{Path, PathBuf};

/// A triangle mesh from a PLY file: indexed positions with optional per-vertex normals and UVs.
#[derive(Clone, Debug, PartialEq)]
pub struct PlyMesh {
    pub file: PathBuf,
    pub positions: Vec<Vec3A>,
    /// Indices into `positions` (and into `normals`, `uvs` when present), polygons fanned from
    /// their first vertex. Triangles without area are kept (and counted in `warnings`).
    pub triangles: Vec<[u32; 3]>,
    /// One per vertex, or empty.
    pub normals: Vec<Vec3A>,
    /// One (u, v) per vertex, or empty.
    pub uvs: Vec<[f32; 2]>,
    /// What loading stepped over, one located line each.
    pub warnings: Vec<String>,
}

/// Loads a PLY file within the limits (the file itself must fit in `max_memory`).
pub fn load_ply(path: &Path, limits: &Limits) -> Result<PlyMesh, SceneError> {
    let err = |m: String| SceneError::new(path, None, "", m);
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    if !meta.is_file() {
        return Err(err("not a regular file".into()));
    }
    if meta.len() > limits.max_memory {
        return Err(err(format!(
            "the file is {} bytes, more than the memory limit of {} bytes; raise it with \
             --max-memory",
            meta.len(),
            limits.max_memory
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    parse_ply(&bytes, path, limits)
}

/// Parses PLY bytes; `path` names them in errors and warnings.
pub fn parse_ply(bytes: &[u8], path: &Path, limits: &Limits) -> Result<PlyMesh, SceneError> {
    let layout = header::read(bytes, path)?;
    limits
        .check_mesh(path, layout.face_count() as u64)
        .map_err(|e| SceneError::new(path, None, "face", e.message))?;
    let mut reader = Reader::new(path, bytes, &layout);
    let mut body = Body::new(bytes, &layout);
    // Elements in file order; the header check made `vertex` and `face` the ones to read.
    for (name, def) in &layout.header.elements {
        for i in 0..def.count {
            match name.as_str() {
                "vertex" => {
                    let (v, place) = body.next::<Vertex>(path, def, i)?;
                    reader.vertex(&v, &place, i)?;
                }
                "face" => {
                    let (f, place) = body.next::<Face>(path, def, i)?;
                    reader.face(&f, &place, i)?;
                }
                _ => {
                    body.next::<Skip>(path, def, i)?;
                }
            }
        }
    }
    reader.finish(limits)
}

/// The mesh as it fills, with what the warnings need.
struct Reader<'a> {
    file: &'a Path,
    bytes: &'a [u8],
    layout: &'a Layout,
    mesh: PlyMesh,
    /// Fan triangles without area, and where the first came from.
    degenerate: (usize, Option<Place>),
}

impl<'a> Reader<'a> {
    fn new(file: &'a Path, bytes: &'a [u8], layout: &'a Layout) -> Reader<'a> {
        let vertices = layout.vertex_count();
        // The header's counts were checked against the file's size: these are bounded by it.
        let mut mesh = PlyMesh {
            file: file.to_path_buf(),
            positions: Vec::with_capacity(vertices),
            triangles: Vec::with_capacity(layout.face_count()),
            normals: Vec::new(),
            uvs: Vec::new(),
            warnings: layout.warnings.clone(),
        };
        if layout.normals {
            mesh.normals.reserve_exact(vertices);
        }
        if layout.uv.is_some() {
            mesh.uvs.reserve_exact(vertices);
        }
        Reader {
            file,
            bytes,
            layout,
            mesh,
            degenerate: (0, None),
        }
    }

    fn vertex(&mut self, v: &Vertex, place: &Place, i: usize) -> Result<(), SceneError> {
        let p = Vec3A::new(v.values[X], v.values[X + 1], v.values[X + 2]);
        if !p.is_finite() {
            return Err(place.error(
                self.file,
                self.bytes,
                "vertex",
                format!("vertex {i}: the position is not a finite number"),
            ));
        }
        self.mesh.positions.push(p);
        if self.layout.normals {
            let n = Vec3A::new(v.values[NX], v.values[NX + 1], v.values[NX + 2]);
            if !n.is_finite() {
                return Err(place.error(
                    self.file,
                    self.bytes,
                    "vertex",
                    format!("vertex {i}: the normal is not a finite number"),
                ));
            }
            self.mesh.normals.push(n);
        }
        if let Some(slot) = self.layout.uv {
            let uv = [v.values[slot], v.values[slot + 1]];
            if !uv.iter().all(|c| c.is_finite()) {
                return Err(place.error(
                    self.file,
                    self.bytes,
                    "vertex",
                    format!("vertex {i}: the texture coordinate is not a finite number"),
                ));
            }
            self.mesh.uvs.push(uv);
        }
        Ok(())
    }

    fn face(&mut self, f: &Face, place: &Place, i: usize) -> Result<(), SceneError> {
        let vertices = self.layout.vertex_count();
        let here = |m: String| place.error(self.file, self.bytes, "face", format!("face {i}: {m}"));
        if let Some(v) = f.negative {
            return Err(here(format!("the vertex index {v} is negative")));
        }
        if f.indices.len() < 3 {
            return Err(here(format!(
                "a face needs at least 3 vertices, found {}",
                f.indices.len()
            )));
        }
        if let Some(&v) = f.indices.iter().find(|&&v| v as usize >= vertices) {
            return Err(here(format!(
                "refers to vertex {v}, but the file has {vertices} vertices (indices start at 0)"
            )));
        }
        let loaded = self.mesh.positions.len() == vertices;
        for k in 1..f.indices.len() - 1 {
            let t = [f.indices[0], f.indices[k], f.indices[k + 1]];
            // Faces before the vertices (legal, rare) are checked in `finish`.
            if loaded && self.no_area(t) {
                self.count_degenerate(Some(place.clone()));
            }
            self.mesh.triangles.push(t);
        }
        Ok(())
    }

    fn no_area(&self, t: [u32; 3]) -> bool {
        let p = t.map(|k| self.mesh.positions[k as usize]);
        illum_geometry::Triangle::new(p[0], p[1], p[2]).is_none()
    }

    fn count_degenerate(&mut self, place: Option<Place>) {
        if self.degenerate.0 == 0 {
            self.degenerate.1 = place;
        }
        self.degenerate.0 += 1;
    }

    fn finish(mut self, limits: &Limits) -> Result<PlyMesh, SceneError> {
        let faces_first = match (&self.layout.vertex, &self.layout.face) {
            (Some(v), Some(f)) => f.position < v.position,
            _ => false,
        };
        if faces_first {
            for i in 0..self.mesh.triangles.len() {
                if self.no_area(self.mesh.triangles[i]) {
                    self.count_degenerate(None);
                }
            }
        }
        // Polygons beyond triangles fan into more triangles than faces: the limit again.
        limits
            .check_mesh(self.file, self.mesh.triangles.len() as u64)
            .map_err(|e| SceneError::new(self.file, None, "face", e.message))?;
        if let (n @ 1.., first) = &self.degenerate {
            let m = format!(
                "{n} triangle(s) without area skipped (a polygon repeating a vertex, or corners \
                 that coincide or are collinear)"
            );
            let w = match first {
                Some(Place::Line { number, .. }) => warning(
                    self.file,
                    *number,
                    "face",
                    &format!("{m}; the first is here"),
                ),
                Some(Place::Byte { element, offset }) => crate::error::located_line(
                    self.file,
                    None,
                    "face",
                    &format!("{m}; the first comes from face {element} (byte {offset})"),
                ),
                None => crate::error::located_line(self.file, None, "face", &m),
            };
            self.mesh.warnings.push(w);
        }
        if self.mesh.positions.len() > u32::MAX as usize {
            return Err(SceneError::new(
                self.file,
                None,
                "vertex",
                "more than 2^32 vertices",
            ));
        }
        Ok(self.mesh)
    }
}

#[cfg(test)]
mod tests;
