//! OBJ meshes into triangles, in two passes over the file's bytes, each over ~1 MB pieces of it
//! in parallel (`chunks`) with the results of one sequential pass: `prescan` checks every line
//! the renderer relies on, counts what to allocate and writes the `v` and `vn` values it parsed
//! into place; the estimated memory of the mesh ([`crate::limits::mesh_bytes`]) is checked
//! against the limits; then `build` reads the `mtllib` and `usemtl` lines in order (the MTL
//! files through [`crate::mtl`]) and `faces` the faces and `vt` lines straight into the mesh's
//! arrays. A separate pass keeps the building one free of checks and of parser-side buffers.
//!
//! API for the scene loader (`[[object]] kind = "mesh"`): [`load_obj_with`] (or [`load_obj`]
//! with the default limits) returns an [`ObjMesh`].

mod build;
mod chunks;
mod faces;
mod mesh;
mod prescan;

pub use build::MtlUse;
pub use mesh::ObjMesh;

use crate::error::SceneError;
use crate::limits::Limits;
use build::{Builder, MtlReader};
use illum_math::Vec3A;
use std::path::Path;

/// Loads an OBJ file (and the MTL files it needs, beside it) within the default limits.
pub fn load_obj(path: &Path) -> Result<ObjMesh, SceneError> {
    load_obj_with(path, &Limits::default(), MtlUse::Required)
}

/// Loads an OBJ file (and the MTL files it names, relative to its directory).
pub fn load_obj_with(path: &Path, limits: &Limits, mtl_use: MtlUse) -> Result<ObjMesh, SceneError> {
    let bytes = read_file(path, limits).map_err(|m| SceneError::new(path, None, "", m))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let read_mtl = |name: &Path| {
        let mtl = dir.join(name);
        match read_file(&mtl, limits) {
            Ok(bytes) => Ok((mtl, bytes)),
            Err(why) => Err((mtl, why)),
        }
    };
    parse(&bytes, path, limits, mtl_use, &read_mtl)
}

/// Parses OBJ bytes; `path` names them in errors. Every `mtllib` resolves to `mtl` (when
/// given), named `<path>.mtl` in errors: the form the fuzzer and tests use.
pub fn parse_obj(
    obj: &[u8],
    path: &Path,
    mtl: Option<&[u8]>,
    limits: &Limits,
) -> Result<ObjMesh, SceneError> {
    let mtl_path = path.with_extension("mtl");
    let read_mtl = |_: &Path| match mtl {
        Some(bytes) => Ok((mtl_path.clone(), bytes.to_vec())),
        None => Err((mtl_path.clone(), "no MTL text given".to_string())),
    };
    parse(obj, path, limits, MtlUse::Required, &read_mtl)
}

/// A mesh or material file: a regular file within the memory limit, as bytes (or why not).
fn read_file(path: &Path, limits: &Limits) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read the file: {e}"))?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > limits.max_memory {
        return Err(format!(
            "the file is {} bytes, more than the memory limit of {} bytes; raise it with \
             --max-memory",
            meta.len(),
            limits.max_memory
        ));
    }
    read_in_parallel(path, meta.len()).map_err(|e| format!("cannot read the file: {e}"))
}

/// The file's `len` bytes, large files in pieces read by the pool at once: copying a 77 MB file
/// out of the page cache on one thread was a twentieth of a 1M-triangle load.
#[cfg_attr(not(unix), allow(unused_variables))]
fn read_in_parallel(path: &Path, len: u64) -> std::io::Result<Vec<u8>> {
    const PIECE: usize = 8 << 20;
    #[cfg(unix)]
    if let Ok(len) = usize::try_from(len)
        && len > PIECE
    {
        use rayon::prelude::*;
        use std::os::unix::fs::FileExt;
        let file = std::fs::File::open(path)?;
        let mut bytes = vec![0u8; len];
        bytes
            .par_chunks_mut(PIECE)
            .enumerate()
            .try_for_each(|(k, piece)| file.read_exact_at(piece, (k * PIECE) as u64))?;
        return Ok(bytes);
    }
    std::fs::read(path)
}

/// The two passes: check and count, check the memory limit, build.
fn parse(
    text: &[u8],
    file: &Path,
    limits: &Limits,
    mtl_use: MtlUse,
    read_mtl: &MtlReader<'_>,
) -> Result<ObjMesh, SceneError> {
    parse_pieces(text, file, limits, mtl_use, read_mtl, chunks::chunks(text))
}

/// [`parse_obj`] over pieces of about `piece_bytes` (tests: any cut builds the same mesh).
#[cfg(test)]
fn parse_obj_in_pieces(
    obj: &[u8],
    path: &Path,
    mtl: &[u8],
    piece_bytes: usize,
) -> Result<ObjMesh, SceneError> {
    let mtl_path = path.with_extension("mtl");
    let read_mtl = |_: &Path| Ok((mtl_path.clone(), mtl.to_vec()));
    let pieces = chunks::chunks_of(obj, piece_bytes);
    parse_pieces(
        obj,
        path,
        &Limits::default(),
        MtlUse::Required,
        &read_mtl,
        pieces,
    )
}

fn parse_pieces(
    text: &[u8],
    file: &Path,
    limits: &Limits,
    mtl_use: MtlUse,
    read_mtl: &MtlReader<'_>,
    pieces: Vec<chunks::Chunk>,
) -> Result<ObjMesh, SceneError> {
    // Sized by the pieces' line counts: at most 16 bytes per `v` or `vn` line of a file already
    // within the memory limit.
    let defined = chunks::defined(&pieces);
    let cap = |n: i64| usize::try_from(n).unwrap_or(0);
    let mut positions = vec![Vec3A::ZERO; cap(defined[0])];
    let mut normals = vec![Vec3A::ZERO; cap(defined[2])];
    let scan = prescan::prescan_obj(file, text, &pieces, &mut positions, &mut normals)?;
    limits
        .check_mesh(file, scan.triangles)
        .map_err(|e| SceneError::new(file, None, "", e.message))?;
    let vertices = (positions, normals);
    let mut builder = Builder::new(file, text, &scan, vertices, mtl_use, read_mtl);
    builder.faces(&pieces, &scan)?;
    builder.finish()
}

#[cfg(test)]
mod tests;
