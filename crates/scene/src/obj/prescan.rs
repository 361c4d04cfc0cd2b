//! The first pass over an OBJ file: checks, line by line, what the renderer relies on, naming
//! the file, line and column of the offending text — numbers that parse and are finite, faces
//! with at least three vertices, every index inside the elements defined so far (OBJ indices
//! are 1-based and negative ones count back from the last one: Wavefront's OBJ specification,
//! appendix B1) — and counts what the building pass will allocate.

use super::chunks::Chunk;
use crate::error::SceneError;
use crate::wavefront_text::{Line, Word, finite_number, index, located};
use illum_math::Vec3A;
use rayon::prelude::*;
use std::path::Path;

/// How many texture coordinates and normals the file defines and how many triangles its faces fan into
/// (so the building pass allocates each array once, exactly).
pub struct Prescan {
    pub texcoords: u64,
    pub normals: u64,
    pub triangles: u64,
    /// Per piece (`chunks.rs`), what the face pass needs to place its output.
    pub pieces: Vec<PieceFaces>,
}

/// The faces of one piece, counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PieceFaces {
    /// Triangles its faces fan into.
    pub triangles: u64,
    /// Of those, the triangles of faces without a normal at every corner (flat-shaded when
    /// some face of the file has normals).
    pub without_normals: u64,
    /// Some face has a normal at every corner / a texture coordinate at every corner.
    pub with_normals: bool,
    pub with_uvs: bool,
    /// The piece has `mtllib` or `usemtl` lines (read in order before the faces).
    pub material_lines: bool,
}

/// Checks the pieces in parallel, and writes the `v` and `vn` values it has parsed to check them
/// into `positions` and `normals` (`v x y z w` divided by `w`; each piece its own run, placed by
/// the counts before it): one parse of half the numbers of a typical mesh file instead of two.
/// The error is the one of the first bad line in the file (each piece stops at its first, and
/// the first piece with one wins).
pub fn prescan_obj(
    file: &Path,
    text: &[u8],
    chunks: &[Chunk],
    positions: &mut [Vec3A],
    normals: &mut [Vec3A],
) -> Result<Prescan, SceneError> {
    let mut runs = Vec::with_capacity(chunks.len());
    let (mut p_rest, mut n_rest) = (positions, normals);
    for c in chunks {
        let (ps, pr) = std::mem::take(&mut p_rest).split_at_mut(c.inside[0] as usize);
        let (ns, nr) = std::mem::take(&mut n_rest).split_at_mut(c.inside[2] as usize);
        runs.push((c, ps, ns));
        (p_rest, n_rest) = (pr, nr);
    }
    let scanned: Vec<Result<PieceFaces, SceneError>> = runs
        .into_par_iter()
        .map(|(c, ps, ns)| prescan_lines(file, text, c.lines(text), c.before, (ps, ns)))
        .collect();
    let pieces = scanned.into_iter().collect::<Result<Vec<_>, _>>()?;
    let total = pieces.iter().map(|p| p.triangles).sum();
    let counts = super::chunks::defined(chunks);
    Ok(Prescan {
        texcoords: counts[1] as u64,
        normals: counts[2] as u64,
        triangles: total,
        pieces,
    })
}

/// One piece: `counts` are the `v`, `vt`, `vn` defined before it; its positions and normals go
/// to `ps` and `ns`; returns its faces, counted.
fn prescan_lines<'t>(
    file: &Path,
    text: &'t [u8],
    lines: impl Iterator<Item = Line<'t>>,
    mut counts: [i64; 3],
    (ps, ns): (&mut [Vec3A], &mut [Vec3A]),
) -> Result<PieceFaces, SceneError> {
    let mut faces = PieceFaces::default();
    let (mut pi, mut ni) = (0, 0);
    for line in lines {
        let mut ws = line.word_iter();
        let Some(head) = ws.next() else {
            continue;
        };
        let Some(head) = head.str() else {
            continue;
        };
        let args = ws;
        let here = |key: &str, m: String| located(file, text, line.span(), key, m);
        match head {
            "v" | "vn" | "vt" => {
                let (allowed, spelled, slot): (&[usize], _, _) = match head {
                    "v" => (&[3, 4, 6], "x y z, x y z w or x y z r g b", 0),
                    "vt" => (&[2, 3], "2 or 3", 1),
                    _ => (&[3], "3", 2),
                };
                let n = args.clone().count();
                if !allowed.contains(&n) {
                    return Err(here(
                        head,
                        format!("`{head}` takes {spelled} numbers, found {n}"),
                    ));
                }
                let mut last = (0.0, 0..0);
                let mut x = [0.0f32; 4];
                for (k, w) in args.enumerate() {
                    last = (finite_number(file, text, &w, head)?, w.span);
                    if let Some(slot) = x.get_mut(k) {
                        *slot = last.0;
                    }
                }
                if head == "v" && n == 4 && last.0 == 0.0 {
                    return Err(located(
                        file,
                        text,
                        last.1,
                        "v",
                        "the weight w of a vertex must not be 0",
                    ));
                }
                let v = Vec3A::new(x[0], x[1], x[2]);
                match slot {
                    0 => {
                        ps[pi] = if n == 4 { v / x[3] } else { v };
                        pi += 1;
                    }
                    2 => {
                        ns[ni] = v;
                        ni += 1;
                    }
                    _ => {}
                }
                counts[slot] += 1;
            }
            "f" | "l" | "p" => {
                let least = match head {
                    "f" => 3,
                    "l" => 2,
                    _ => 1,
                };
                let n = args.clone().count();
                if n < least {
                    return Err(here(
                        head,
                        format!("a `{head}` element needs at least {least} vertices, found {n}"),
                    ));
                }
                let (mut normals, mut uvs) = (true, true);
                for w in args {
                    let [uv, normal] = check_face_vertex(file, text, &w, head, &counts)?;
                    uvs &= uv;
                    normals &= normal;
                }
                if head == "f" {
                    let fan = n as u64 - 2;
                    faces.triangles += fan;
                    faces.with_normals |= normals;
                    faces.with_uvs |= uvs;
                    if !normals {
                        faces.without_normals += fan;
                    }
                }
            }
            "mtllib" | "usemtl" => faces.material_lines = true,
            _ => {}
        }
    }
    Ok(faces)
}

/// One `v`, `v/vt`, `v//vn` or `v/vt/vn` reference of a face, every index in range; whether
/// it names a texture coordinate and a normal.
fn check_face_vertex(
    file: &Path,
    text: &[u8],
    w: &Word<'_>,
    key: &str,
    counts: &[i64; 3],
) -> Result<[bool; 2], SceneError> {
    let err = |m: String| located(file, text, w.span.clone(), key, m);
    // Quoted only in an error: escaping every reference of a 1M-face file cost a tenth of
    // its load.
    let shown = || w.shown();
    let not_a_reference = || {
        err(format!(
            "`{}` is not a vertex reference (v, v/vt, v//vn or v/vt/vn)",
            shown()
        ))
    };
    // The parts between slashes, split once (a fourth part is no reference).
    let mut parts: [&[u8]; 3] = [&[]; 3];
    let mut n = 0;
    for part in w.bytes.split(|&b| b == b'/') {
        *parts.get_mut(n).ok_or_else(not_a_reference)? = part;
        n += 1;
    }
    if w.bytes.first().is_none_or(|&b| b == b'/') {
        return Err(not_a_reference());
    }
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const WHATS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    for (slot, &part) in parts[..n].iter().enumerate() {
        if part.is_empty() {
            continue; // `v//vn`: no texture coordinate
        }
        let index: i64 = index(part).ok_or_else(|| {
            err(format!(
                "`{}` in `{}` is not an index",
                crate::error::escape_bytes(part),
                shown()
            ))
        })?;
        let defined = counts[slot];
        let resolved = if index < 0 {
            defined + 1 + index
        } else {
            index
        };
        if index == 0 {
            return Err(err(format!(
                "`{}`: OBJ indices start at 1 (0 is not a {})",
                shown(),
                WHAT[slot]
            )));
        }
        if resolved < 1 || resolved > defined {
            return Err(err(format!(
                "`{}` refers to {} {index}, but only {defined} {} are defined before this line",
                shown(),
                WHAT[slot],
                WHATS[slot]
            )));
        }
    }
    Ok([!parts[1].is_empty(), !parts[2].is_empty()])
}
