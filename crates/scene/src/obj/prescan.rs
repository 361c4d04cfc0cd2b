//! The first pass over an OBJ file: checks, line by line, what the renderer relies on, naming
//! the file, line and column of the offending text — numbers that parse and are finite, faces
//! with at least three vertices, every index inside the elements defined so far (OBJ indices
//! are 1-based and negative ones count back from the last one: Wavefront's OBJ specification,
//! appendix B1) — and counts what the building pass will allocate.

use crate::error::SceneError;
use crate::wavefront_text::{Word, finite_number, lines, located};
use std::path::Path;

/// How many positions, texture coordinates and normals the file defines and how many triangles its faces fan into
/// (so the building pass allocates each array once, exactly).
pub struct Prescan {
    pub positions: u64,
    pub texcoords: u64,
    pub normals: u64,
    pub triangles: u64,
}

pub fn prescan_obj(file: &Path, text: &[u8]) -> Result<Prescan, SceneError> {
    let mut counts = [0i64; 3]; // v, vt, vn defined so far
    let mut triangles = 0u64;
    for line in lines(text) {
        let ws = line.words();
        let Some(head) = ws.first().and_then(Word::str) else {
            continue;
        };
        let args = &ws[1..];
        let here = |key: &str, m: String| located(file, text, line.span(), key, m);
        match head {
            "v" | "vn" | "vt" => {
                let (allowed, spelled, slot): (&[usize], _, _) = match head {
                    "v" => (&[3, 4, 6], "x y z, x y z w or x y z r g b", 0),
                    "vt" => (&[2, 3], "2 or 3", 1),
                    _ => (&[3], "3", 2),
                };
                if !allowed.contains(&args.len()) {
                    return Err(here(
                        head,
                        format!("`{head}` takes {spelled} numbers, found {}", args.len()),
                    ));
                }
                for w in args {
                    finite_number(file, text, w, head)?;
                }
                if head == "v"
                    && args.len() == 4
                    && finite_number(file, text, &args[3], "v")? == 0.0
                {
                    return Err(located(
                        file,
                        text,
                        args[3].span.clone(),
                        "v",
                        "the weight w of a vertex must not be 0",
                    ));
                }
                counts[slot] += 1;
            }
            "f" | "l" | "p" => {
                let least = match head {
                    "f" => 3,
                    "l" => 2,
                    _ => 1,
                };
                if args.len() < least {
                    return Err(here(
                        head,
                        format!(
                            "a `{head}` element needs at least {least} vertices, found {}",
                            args.len()
                        ),
                    ));
                }
                for w in args {
                    check_face_vertex(file, text, w, head, &counts)?;
                }
                if head == "f" {
                    triangles += args.len() as u64 - 2;
                }
            }
            _ => {}
        }
    }
    Ok(Prescan {
        positions: counts[0] as u64,
        texcoords: counts[1] as u64,
        normals: counts[2] as u64,
        triangles,
    })
}

/// One `v`, `v/vt`, `v//vn` or `v/vt/vn` reference of a face, every index in range.
fn check_face_vertex(
    file: &Path,
    text: &[u8],
    w: &Word<'_>,
    key: &str,
    counts: &[i64; 3],
) -> Result<(), SceneError> {
    let err = |m: String| located(file, text, w.span.clone(), key, m);
    let shown = w.shown();
    let parts: Vec<&[u8]> = w.bytes.split(|&b| b == b'/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(err(format!(
            "`{shown}` is not a vertex reference (v, v/vt, v//vn or v/vt/vn)"
        )));
    }
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const WHATS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    for (slot, part) in parts.iter().enumerate() {
        if part.is_empty() {
            continue; // `v//vn`: no texture coordinate
        }
        let index: i64 = std::str::from_utf8(part)
            .ok()
            .and_then(|p| p.parse().ok())
            .ok_or_else(|| {
                err(format!(
                    "`{}` in `{shown}` is not an index",
                    crate::error::escape_bytes(part)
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
                "`{shown}`: OBJ indices start at 1 (0 is not a {})",
                WHAT[slot]
            )));
        }
        if resolved < 1 || resolved > defined {
            return Err(err(format!(
                "`{shown}` refers to {} {index}, but only {defined} {} are defined before this line",
                WHAT[slot], WHATS[slot]
            )));
        }
    }
    Ok(())
}
