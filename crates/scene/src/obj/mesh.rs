//! The mesh an OBJ file loads into.

use crate::mtl::ObjMaterial;
use illum_math::{Vec2, Vec3A};
use std::path::PathBuf;

/// A triangle mesh from an OBJ file: indexed positions and the MTL materials its faces use.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMesh {
    pub file: PathBuf,
    pub positions: Vec<Vec3A>,
    /// Indices into `positions`, counter-clockwise as written (polygons fanned from their
    /// first vertex). Triangles without area are kept (and named in `warnings`): the
    /// accelerator skips and counts them.
    pub triangles: Vec<[u32; 3]>,
    /// The 1-based OBJ line of the face each triangle comes from.
    pub triangle_lines: Vec<u32>,
    /// Index into `materials` (`usemtl`), per triangle.
    pub triangle_materials: Vec<Option<u32>>,
    pub materials: Vec<ObjMaterial>,
    /// Vertex normals (`vn`, then the flat normals below), and per triangle the normal index of
    /// each corner. Empty when no face has normals; a face without them, in a mesh where others
    /// have them, gets its geometric normal at all three corners (flat shading, as written).
    pub normals: Vec<Vec3A>,
    pub triangle_normals: Vec<[u32; 3]>,
    /// Texture coordinates (`vt u v`, `v` up; a third `w` is ignored), and per triangle the
    /// coordinate index of each corner. Empty when no face has them; a face without them, in
    /// a mesh where others have them, gets `(0, 0)` at all three corners.
    pub uvs: Vec<Vec2>,
    pub triangle_uvs: Vec<[u32; 3]>,
    /// What loading stepped over, one located line each (`FILE:LINE: message`).
    pub warnings: Vec<String>,
}

impl ObjMesh {
    /// The three vertices of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Vec3A; 3] {
        self.triangles[i].map(|k| self.positions[k as usize])
    }
}
