//! The `f` and `vt` lines, read piece by piece in parallel straight into the mesh's
//! per-triangle arrays: each piece writes its own run of every array, placed by the counts the
//! prescan made per piece (`PieceFaces`) and by the `v`, `vt`, `vn` defined before it
//! (`chunks.rs`). What follows the file's order — the material each `usemtl` selects, read with
//! the `mtllib` files before it — is settled first, in one sequential pass over the few pieces
//! that have such lines; the flat normals of faces without vertex normals are numbered in file
//! order by the same prefix counts. The result is the one pass's, whatever the cut
//! (`tests::any_cut_builds_what_one_piece_builds`).

use super::chunks::Chunk;
use super::prescan::PieceFaces;
use crate::error::SceneError;
use crate::wavefront_text::{index, located, numbers};
use illum_math::{Vec2, Vec3A};
use rayon::prelude::*;
use std::path::Path;

/// What the whole file decided before the faces are read.
pub struct FileFaces<'a> {
    pub file: &'a Path,
    pub text: &'a [u8],
    pub positions: &'a [Vec3A],
    /// Some face has a normal / a texture coordinate at every corner: then every triangle gets
    /// a row of normal / coordinate indices.
    pub any_normals: bool,
    pub any_uvs: bool,
    /// `vn` and `vt` lines in the file (flat normals go after the first; the `(0, 0)` of faces
    /// without coordinates at index `texcoords`).
    pub normals: u64,
    pub texcoords: u64,
}

/// The per-triangle arrays and the arrays the face pass fills, at their final lengths.
pub struct FaceArrays<'m> {
    pub triangles: &'m mut [[u32; 3]],
    pub lines: &'m mut [u32],
    pub materials: &'m mut [Option<u32>],
    /// Empty unless `any_uvs` / `any_normals`.
    pub uv_rows: &'m mut [[u32; 3]],
    pub normal_rows: &'m mut [[u32; 3]],
    /// The flat normals (empty unless `any_normals`) and the texture coordinates.
    pub flat: &'m mut [Vec3A],
    pub texcoords: &'m mut [Vec2],
}

/// One piece's materials: the one in force at its start, then the one after each of its
/// `usemtl` lines, in order.
#[derive(Clone, Debug, Default)]
pub struct PieceMaterials {
    pub start: Option<u32>,
    pub after_usemtl: Vec<Option<u32>>,
}

/// Fills `out` from every piece in parallel; returns the fan triangles without area and the
/// line of the first.
pub fn read_faces(
    f: &FileFaces<'_>,
    chunks: &[Chunk],
    pieces: &[PieceFaces],
    materials: &[PieceMaterials],
    out: FaceArrays<'_>,
) -> Result<(usize, u32), SceneError> {
    let FaceArrays {
        mut triangles,
        mut lines,
        materials: mut mats,
        mut uv_rows,
        mut normal_rows,
        mut flat,
        mut texcoords,
    } = out;
    // Cut every array into the pieces' runs.
    let mut jobs = Vec::with_capacity(chunks.len());
    let mut flat_before = 0u64;
    for ((c, p), m) in chunks.iter().zip(pieces).zip(materials) {
        let t = p.triangles as usize;
        let flats = if f.any_normals {
            p.without_normals as usize
        } else {
            0
        };
        let run = FaceArrays {
            triangles: cut(&mut triangles, t),
            lines: cut(&mut lines, t),
            materials: cut(&mut mats, t),
            uv_rows: cut(&mut uv_rows, if f.any_uvs { t } else { 0 }),
            normal_rows: cut(&mut normal_rows, if f.any_normals { t } else { 0 }),
            flat: cut(&mut flat, flats),
            texcoords: cut(&mut texcoords, c.inside[1] as usize),
        };
        let first_flat = f.normals + flat_before;
        flat_before += flats as u64;
        jobs.push((c, m, first_flat, run));
    }
    let results: Vec<Result<(usize, u32), SceneError>> = jobs
        .into_par_iter()
        .map(|(c, m, first_flat, run)| piece(f, c, m, first_flat, run))
        .collect();
    let mut degenerate = (0, 0);
    for r in results {
        let (n, line) = r?;
        if degenerate.0 == 0 {
            degenerate.1 = line;
        }
        degenerate.0 += n;
    }
    Ok(degenerate)
}

/// The first `n` elements of `rest`, which keeps the others.
fn cut<'m, T>(rest: &mut &'m mut [T], n: usize) -> &'m mut [T] {
    let (head, tail) = std::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

/// One piece, in line order; `first_flat` is the index its first flat normal takes.
fn piece(
    f: &FileFaces<'_>,
    c: &Chunk,
    m: &PieceMaterials,
    first_flat: u64,
    out: FaceArrays<'_>,
) -> Result<(usize, u32), SceneError> {
    let mut counts = c.before;
    let mut current = m.start;
    let mut usemtl = m.after_usemtl.iter();
    let (mut t, mut flats, mut vt) = (0usize, 0usize, 0usize);
    let mut degenerate = (0usize, 0u32);
    // Per corner of the current face: position, texture coordinate, normal.
    let mut refs: Vec<(u32, Option<u32>, Option<u32>)> = Vec::new();
    let none = f.texcoords as u32;
    for line in c.lines(f.text) {
        match line.head() {
            b"v" => counts[0] += 1,
            b"vn" => counts[2] += 1,
            b"vt" => {
                let (x, _) = numbers(line.bytes);
                out.texcoords[vt] = Vec2::new(x[0], x[1]);
                vt += 1;
                counts[1] += 1;
            }
            // The sequential pass read this line; it recorded what it selects.
            b"usemtl" => current = usemtl.next().copied().flatten(),
            b"f" => {
                // The prescan checked every reference: each resolves inside `counts`.
                refs.clear();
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
                    refs.push((v, vt, resolve(parts.next(), 2)));
                }
                let normals_given = refs.iter().all(|r| r.2.is_some());
                for k in 1..refs.len().saturating_sub(1) {
                    let corners = [refs[0], refs[k], refs[k + 1]];
                    let tri = corners.map(|r| r.0);
                    let at = |i: u32| f.positions.get(i as usize).copied();
                    let (Some(a), Some(b), Some(c)) = (at(tri[0]), at(tri[1]), at(tri[2])) else {
                        return Err(located(
                            f.file,
                            f.text,
                            line.span(),
                            "f",
                            "a face refers to a vertex that does not exist",
                        ));
                    };
                    // Kept in the mesh: the accelerator skips it and counts it
                    // (`bvh.mesh_degenerate_skipped`), so that count and the warning agree.
                    if illum_geometry::Triangle::new(a, b, c).is_none() {
                        if degenerate.0 == 0 {
                            degenerate.1 = line.number;
                        }
                        degenerate.0 += 1;
                    }
                    out.triangles[t] = tri;
                    out.lines[t] = line.number;
                    out.materials[t] = current;
                    if f.any_uvs {
                        // A face without coordinates: the appended (0, 0) at every corner.
                        out.uv_rows[t] = corners.map(|r| r.1.unwrap_or(none));
                    }
                    if f.any_normals {
                        out.normal_rows[t] = if normals_given {
                            corners.map(|r| r.2.unwrap_or(0))
                        } else {
                            // Flat: the face's own normal at its three corners (some other
                            // face of the file has vertex normals).
                            out.flat[flats] = (b - a).cross(c - a);
                            flats += 1;
                            [(first_flat + flats as u64 - 1) as u32; 3]
                        };
                    }
                    t += 1;
                }
            }
            _ => {}
        }
    }
    Ok(degenerate)
}
