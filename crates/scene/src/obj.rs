//! OBJ/MTL meshes into validated triangles.
//!
//! Two passes over the text. The first checks, line by line, what the renderer relies on,
//! naming the file, line and column of the offending text: numbers that parse and are finite,
//! faces with at least three vertices, every index inside the vertices defined so far (OBJ
//! indices are 1-based and negative ones count back from the last vertex: Wavefront's OBJ
//! specification, appendix B1), and MTL colours that are finite and non-negative; it also
//! counts positions, normals and triangles. The estimated memory of the mesh
//! ([`crate::limits::mesh_bytes`]) is checked against the limits before anything is built.
//! The second pass parses straight into the mesh's arrays, each allocated once at its counted
//! size: polygons are fanned into triangles and each triangle must have an area, or the error
//! names the face's line. [`tobj`] parses the MTL files; it used to parse the OBJ too, but its
//! buffers (and a copy of the text it needed) were a transient of ~300 bytes per triangle, the
//! peak of a 1M-triangle render's load (docs/performance.md, "Memory").
//!
//! API for the scene loader (`[[object]] kind = "mesh"`): [`load_obj_with`] (or [`load_obj`]
//! with the default limits) returns an [`ObjMesh`]; `ObjMesh::triangle(i)` gives the vertices of
//! triangle `i`, already checked to build an `illum_geometry::Triangle`.

use crate::error::{Location, SceneError};
use crate::limits::Limits;
use illum_math::{Rgb, Vec3A};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A material from an MTL file (colours as written; `None` where the file is silent).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMaterial {
    pub name: String,
    /// `Ka`
    pub ambient: Option<Rgb>,
    /// `Kd`
    pub diffuse: Option<Rgb>,
    /// `Ks`
    pub specular: Option<Rgb>,
    /// `Ns`, the Phong exponent
    pub shininess: Option<f32>,
    /// `Ni`, the index of refraction
    pub ior: Option<f32>,
    /// `d`, opacity in [0, 1] (or `Tr` = 1 − d)
    pub dissolve: Option<f32>,
    /// `Tf`, the transmission filter colour
    pub transmission: Option<Rgb>,
    /// `illum`, the illumination model 0–10
    pub illum: Option<u8>,
}

/// A triangle mesh from an OBJ file: indexed positions, every triangle with an area.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMesh {
    pub file: PathBuf,
    pub positions: Vec<Vec3A>,
    /// Indices into `positions`, counter-clockwise as written (polygons fanned from their
    /// first vertex).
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
}

impl ObjMesh {
    /// The three vertices of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Vec3A; 3] {
        self.triangles[i].map(|k| self.positions[k as usize])
    }
}

/// Loads an OBJ file (and the MTL files it names, beside it) within the default limits.
pub fn load_obj(path: &Path) -> Result<ObjMesh, SceneError> {
    load_obj_with(path, &Limits::default())
}

/// Loads an OBJ file (and the MTL files it names, relative to its directory).
pub fn load_obj_with(path: &Path, limits: &Limits) -> Result<ObjMesh, SceneError> {
    let text = read_text(path, limits)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, path, limits, &|name: &Path| {
        let mtl = dir.join(name);
        let text = read_text(&mtl, limits)?;
        Ok((mtl, text))
    })
}

/// Parses OBJ text; `path` names it in errors. Every `mtllib` resolves to `mtl` (when given),
/// named `<path>.mtl` in errors: the form the fuzzer and tests use.
pub fn parse_obj_str(
    obj: &str,
    path: &Path,
    mtl: Option<&str>,
    limits: &Limits,
) -> Result<ObjMesh, SceneError> {
    parse(obj, path, limits, &|name: &Path| match mtl {
        Some(text) => Ok((path.with_extension("mtl"), text.to_string())),
        None => Err(SceneError::new(
            path,
            None,
            "mtllib",
            format!("no MTL text given for `mtllib {}`", name.display()),
        )),
    })
}

/// A mesh or material file: a regular file within the memory limit, valid UTF-8.
fn read_text(path: &Path, limits: &Limits) -> Result<String, SceneError> {
    let fail = |m: String| SceneError::new(path, None, "", m);
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    if !meta.is_file() {
        return Err(fail("not a regular file".into()));
    }
    if meta.len() > limits.max_memory {
        return Err(fail(format!(
            "the file is {} bytes, more than the memory limit of {} bytes; raise it with \
             --max-memory",
            meta.len(),
            limits.max_memory
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
        located(path, &lossy, at..at + 1, "", "the file is not valid UTF-8")
    })
}

fn located(
    file: &Path,
    text: &str,
    span: Range<usize>,
    key: &str,
    message: impl Into<String>,
) -> SceneError {
    SceneError::new(file, Some(Location::from_span(text, span)), key, message)
}

/// A word of a line with its byte range in the whole text.
struct Word<'t> {
    text: &'t str,
    span: Range<usize>,
}

fn split_words(line: &str, line_start: usize) -> Vec<Word<'_>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in line
        .char_indices()
        .chain(std::iter::once((line.len(), ' ')))
    {
        match (c.is_whitespace(), start) {
            (true, Some(s)) => {
                out.push(Word {
                    text: &line[s..i],
                    span: line_start + s..line_start + i,
                });
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    out
}

/// Lines with their 1-based numbers and starting byte offsets.
fn lines(text: &str) -> impl Iterator<Item = (u32, usize, &str)> {
    let mut offset = 0;
    text.split('\n').enumerate().map(move |(i, l)| {
        let start = offset;
        offset += l.len() + 1;
        (i as u32 + 1, start, l.trim_end_matches('\r'))
    })
}

fn finite_number(file: &Path, text: &str, w: &Word<'_>, key: &str) -> Result<f32, SceneError> {
    let x: f32 = w.text.parse().map_err(|_| {
        located(
            file,
            text,
            w.span.clone(),
            key,
            format!("`{}` is not a number", w.text),
        )
    })?;
    if !x.is_finite() {
        return Err(located(
            file,
            text,
            w.span.clone(),
            key,
            format!("`{}` is not a finite number", w.text),
        ));
    }
    Ok(x)
}

/// What the line-by-line pass learns: how many positions and normals the file defines and how
/// many triangles its faces fan into (so the building pass allocates each array once, exactly).
struct Prescan {
    positions: u64,
    normals: u64,
    triangles: u64,
}

fn prescan_obj(file: &Path, text: &str) -> Result<Prescan, SceneError> {
    let mut counts = [0i64; 3]; // v, vt, vn defined so far
    let mut triangles = 0u64;
    for (_, start, line) in lines(text) {
        let ws = split_words(line, start);
        let Some(head) = ws.first() else { continue };
        let args = &ws[1..];
        let here = |span: Range<usize>, key: &str, m: String| located(file, text, span, key, m);
        let line_span = start..start + line.len();
        match head.text {
            "v" | "vn" | "vt" => {
                let allowed: &[usize] = match head.text {
                    "v" => &[3, 4, 6],
                    "vn" => &[3],
                    _ => &[2, 3],
                };
                if !allowed.contains(&args.len()) {
                    return Err(here(
                        line_span,
                        head.text,
                        format!(
                            "`{}` takes {} numbers, found {}",
                            head.text,
                            match head.text {
                                "v" => "x y z, x y z w or x y z r g b",
                                "vn" => "3",
                                _ => "2 or 3",
                            },
                            args.len()
                        ),
                    ));
                }
                for w in args {
                    finite_number(file, text, w, head.text)?;
                }
                if head.text == "v" && args.len() == 4 {
                    let w = finite_number(file, text, &args[3], "v")?;
                    if w == 0.0 {
                        return Err(here(
                            args[3].span.clone(),
                            "v",
                            "the weight w of a vertex must not be 0".into(),
                        ));
                    }
                }
                let slot = match head.text {
                    "v" => 0,
                    "vt" => 1,
                    _ => 2,
                };
                counts[slot] += 1;
            }
            "f" | "l" | "p" => {
                let least = match head.text {
                    "f" => 3,
                    "l" => 2,
                    _ => 1,
                };
                if args.len() < least {
                    return Err(here(
                        line_span,
                        head.text,
                        format!(
                            "a `{}` element needs at least {least} vertices, found {}",
                            head.text,
                            args.len()
                        ),
                    ));
                }
                for w in args {
                    check_face_vertex(file, text, w, head.text, &counts)?;
                }
                if head.text == "f" {
                    triangles += args.len() as u64 - 2;
                }
            }
            _ => {}
        }
    }
    Ok(Prescan {
        positions: counts[0] as u64,
        normals: counts[2] as u64,
        triangles,
    })
}

/// One `v`, `v/vt`, `v//vn` or `v/vt/vn` reference of a face, every index in range.
fn check_face_vertex(
    file: &Path,
    text: &str,
    w: &Word<'_>,
    key: &str,
    counts: &[i64; 3],
) -> Result<(), SceneError> {
    let parts: Vec<&str> = w.text.split('/').collect();
    let err = |m: String| located(file, text, w.span.clone(), key, m);
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(err(format!(
            "`{}` is not a vertex reference (v, v/vt, v//vn or v/vt/vn)",
            w.text
        )));
    }
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const WHATS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    for (slot, part) in parts.iter().enumerate() {
        if part.is_empty() {
            continue; // `v//vn`: no texture coordinate
        }
        let index: i64 = part
            .parse()
            .map_err(|_| err(format!("`{part}` in `{}` is not an index", w.text)))?;
        let defined = counts[slot];
        let resolved = if index < 0 {
            defined + 1 + index
        } else {
            index
        };
        if index == 0 {
            return Err(err(format!(
                "`{}`: OBJ indices start at 1 (0 is not a {})",
                w.text, WHAT[slot]
            )));
        }
        if resolved < 1 || resolved > defined {
            return Err(err(format!(
                "`{}` refers to {} {index}, but only {defined} {} are defined before this line",
                w.text, WHAT[slot], WHATS[slot]
            )));
        }
    }
    Ok(())
}

/// Checks MTL values the renderer relies on, with lines; returns nothing (tobj parses).
fn prescan_mtl(file: &Path, text: &str) -> Result<(), SceneError> {
    let mut in_material = false;
    for (_, start, line) in lines(text) {
        let ws = split_words(line, start);
        let Some(head) = ws.first() else { continue };
        let args = &ws[1..];
        let line_span = start..start + line.len();
        match head.text {
            "newmtl" => {
                if args.is_empty() {
                    return Err(located(
                        file,
                        text,
                        line_span,
                        "newmtl",
                        "a material needs a name",
                    ));
                }
                in_material = true;
            }
            "Ka" | "Kd" | "Ks" | "Ke" | "Tf" | "Ns" | "Ni" | "d" | "Tr" => {
                if !in_material {
                    return Err(located(
                        file,
                        text,
                        line_span,
                        head.text,
                        format!("`{}` before any `newmtl`", head.text),
                    ));
                }
                let colour = head.text.starts_with('K') || head.text == "Tf";
                let n = if colour { 3 } else { 1 };
                if args.len() != n {
                    return Err(located(
                        file,
                        text,
                        line_span,
                        head.text,
                        format!("`{}` takes {n} number(s), found {}", head.text, args.len()),
                    ));
                }
                for w in args {
                    let x = finite_number(file, text, w, head.text)?;
                    let ok = match head.text {
                        "Ni" => x > 0.0,
                        "d" | "Tr" => (0.0..=1.0).contains(&x),
                        _ => x >= 0.0,
                    };
                    if !ok {
                        let range = match head.text {
                            "Ni" => "> 0",
                            "d" | "Tr" => "in [0, 1]",
                            _ => "≥ 0",
                        };
                        return Err(located(
                            file,
                            text,
                            w.span.clone(),
                            head.text,
                            format!("`{}` must be {range}, found {x}", head.text),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

type MtlLoader<'a> = dyn Fn(&Path) -> Result<(PathBuf, String), SceneError> + 'a;

/// Materials of the `mtllib` files read so far, and the index of each name (a later
/// definition of a name wins, as in tobj).
#[derive(Default)]
struct Materials {
    list: Vec<tobj::Material>,
    by_name: HashMap<String, u32>,
}

/// The first four numbers of a prescanned `v`/`vn` line (NaN where absent, which the prescan
/// rules out) and how many the line has.
fn numbers<'t>(words: impl Iterator<Item = &'t str>) -> ([f32; 4], usize) {
    let mut x = [f32::NAN; 4];
    let mut n = 0;
    for w in words {
        if let Some(slot) = x.get_mut(n) {
            *slot = w.parse().unwrap_or(f32::NAN);
        }
        n += 1;
    }
    (x, n)
}

/// The text after an OBJ keyword (`mtllib`, `usemtl`): names may contain spaces.
fn rest_of_line<'t>(line: &'t str, keyword: &str) -> &'t str {
    line.trim_start()[keyword.len()..].trim()
}

/// Parses the text once the prescan has validated it, straight into the arrays the mesh keeps:
/// no copy of the text, no parser-side buffers to convert, every array allocated once at its
/// final size (the OBJ text is the only transient; docs/performance.md, "Memory").
///
/// The semantics are tobj's (the crate this replaced for geometry, and still used for MTL):
/// `v x y z w` divides by `w`; `v x y z r g b` ignores the colour; indices are 1-based and
/// negative ones count back from the last element defined before the line (Wavefront's OBJ
/// specification, appendix B1); `usemtl` selects among the materials of the `mtllib` files read
/// before it (an unknown name: no material); `o`, `g`, `s`, `vt`, `l` and `p` carry no
/// surface. Polygons are fanned from their first vertex. Positions are the file's, in file
/// order (tobj copied them per object).
fn parse(
    text: &str,
    file: &Path,
    limits: &Limits,
    mtl: &MtlLoader<'_>,
) -> Result<ObjMesh, SceneError> {
    let scan = prescan_obj(file, text)?;
    limits
        .check_mesh(file, scan.triangles)
        .map_err(|e| SceneError::new(file, None, "", e.message))?;
    let cap = |n: u64| usize::try_from(n).unwrap_or(0);
    let mut mesh = ObjMesh {
        file: file.to_path_buf(),
        positions: Vec::with_capacity(cap(scan.positions)),
        triangles: Vec::with_capacity(cap(scan.triangles)),
        triangle_lines: Vec::with_capacity(cap(scan.triangles)),
        triangle_materials: Vec::with_capacity(cap(scan.triangles)),
        materials: Vec::new(),
        normals: Vec::with_capacity(cap(scan.normals)),
        triangle_normals: Vec::new(),
    };
    // Flat normals of faces without vertex normals (in a file where some face has them) go
    // after the file's own normals: `normals[scan.normals + k]`.
    let mut flat: Vec<Vec3A> = Vec::new();
    let mut any_normals = false;
    let mut materials = Materials::default();
    let mut current: Option<u32> = None;
    // The first MTL error wins over geometry errors (as when tobj parsed the OBJ and reported
    // the MTL error after it); a degenerate face stops the geometry but not the scan for it.
    let mut mtl_error: Option<SceneError> = None;
    let mut geometry_error: Option<SceneError> = None;
    let mut counts = [0i64; 3]; // v, vt, vn defined so far
    let mut face = 0usize;
    let mut refs: Vec<(u32, Option<u32>)> = Vec::new();
    for (number, start, line) in lines(text) {
        let mut words = line.split_whitespace();
        let Some(head) = words.next() else { continue };
        match head {
            "mtllib" => {
                let name = rest_of_line(line, "mtllib");
                let loaded = mtl(Path::new(name)).and_then(|(path, text)| {
                    prescan_mtl(&path, &text)?;
                    tobj::load_mtl_buf(&mut text.as_bytes())
                        .map_err(|e| SceneError::new(&path, None, "", format!("MTL: {e}")))
                });
                match loaded {
                    Ok((list, by_name)) => {
                        let offset = materials.list.len() as u32;
                        materials.list.extend(list);
                        for (name, i) in by_name {
                            materials.by_name.insert(name, offset + i as u32);
                        }
                    }
                    Err(e) => {
                        mtl_error.get_or_insert(e);
                    }
                }
                continue;
            }
            _ if geometry_error.is_some() => continue,
            "v" => {
                let (x, n) = numbers(words);
                let mut p = Vec3A::new(x[0], x[1], x[2]);
                if n == 4 {
                    p /= x[3];
                }
                mesh.positions.push(p);
                counts[0] += 1;
            }
            "vt" => counts[1] += 1,
            "vn" => {
                let (x, _) = numbers(words);
                mesh.normals.push(Vec3A::new(x[0], x[1], x[2]));
                counts[2] += 1;
            }
            "usemtl" => {
                let name = rest_of_line(line, "usemtl");
                if name.is_empty() {
                    return Err(located(
                        file,
                        text,
                        start..start + line.len(),
                        "usemtl",
                        "`usemtl` needs a material name",
                    ));
                }
                current = materials.by_name.get(name).copied();
            }
            "f" => {
                face += 1;
                // The prescan checked every reference: each resolves inside `counts`.
                refs.clear();
                for w in words {
                    let mut parts = w.split('/');
                    let resolve = |part: Option<&str>, slot: usize| -> Option<u32> {
                        let i: i64 = part.filter(|p| !p.is_empty())?.parse().ok()?;
                        let k = if i < 0 { counts[slot] + i } else { i - 1 };
                        u32::try_from(k).ok()
                    };
                    let v = resolve(parts.next(), 0).unwrap_or(u32::MAX);
                    let _texcoord = parts.next();
                    refs.push((v, resolve(parts.next(), 2)));
                }
                let normals_given = refs.iter().all(|r| r.1.is_some());
                if normals_given && !any_normals {
                    // The first face with vertex normals: every face before it is flat.
                    any_normals = true;
                    mesh.triangle_normals.reserve_exact(cap(scan.triangles));
                    for t in &mesh.triangles {
                        let p = t.map(|i| mesh.positions[i as usize]);
                        flat.push((p[1] - p[0]).cross(p[2] - p[0]));
                        let k = (scan.normals + flat.len() as u64 - 1) as u32;
                        mesh.triangle_normals.push([k, k, k]);
                    }
                }
                for k in 1..refs.len().saturating_sub(1) {
                    let corners = [refs[0], refs[k], refs[k + 1]];
                    let t = corners.map(|r| r.0);
                    let at = |i: u32| mesh.positions.get(i as usize).copied();
                    let (Some(a), Some(b), Some(c)) = (at(t[0]), at(t[1]), at(t[2])) else {
                        return Err(located(
                            file,
                            text,
                            start..start + line.len(),
                            "f",
                            "a face refers to a vertex that does not exist",
                        ));
                    };
                    let p = [a, b, c];
                    if illum_geometry::Triangle::new(p[0], p[1], p[2]).is_none() {
                        let message = format!(
                            "face {face} is degenerate: its vertices {:?}, {:?}, {:?} are \
                             collinear or coincide, so it has no area",
                            p[0].to_array(),
                            p[1].to_array(),
                            p[2].to_array()
                        );
                        geometry_error =
                            Some(located(file, text, start..start + line.len(), "f", message));
                        break;
                    }
                    mesh.triangles.push(t);
                    mesh.triangle_lines.push(number);
                    mesh.triangle_materials.push(current);
                    if !any_normals {
                        continue;
                    }
                    if normals_given {
                        mesh.triangle_normals
                            .push(corners.map(|r| r.1.unwrap_or(0)));
                    } else {
                        // Flat: the face's own normal at its three corners (some other face of
                        // the file has vertex normals).
                        flat.push((p[1] - p[0]).cross(p[2] - p[0]));
                        let k = (scan.normals + flat.len() as u64 - 1) as u32;
                        mesh.triangle_normals.push([k, k, k]);
                    }
                }
            }
            _ => {}
        }
    }
    if let Some(e) = mtl_error.or(geometry_error) {
        return Err(e);
    }
    if any_normals {
        mesh.normals.extend(flat);
    } else {
        // Vertex normals are kept only when some face has them (geometric normals otherwise:
        // no interpolation cost, no memory).
        mesh.normals = Vec::new();
    }
    mesh.materials = materials
        .list
        .into_iter()
        .map(|m| ObjMaterial {
            name: m.name,
            ambient: m.ambient.map(Rgb::from),
            diffuse: m.diffuse.map(Rgb::from),
            specular: m.specular.map(Rgb::from),
            shininess: m.shininess,
            ior: m.optical_density,
            dissolve: m.dissolve.or_else(|| {
                let tr = m.unknown_param.get("Tr")?.trim().parse::<f32>().ok()?;
                Some(1.0 - tr)
            }),
            transmission: m.unknown_param.get("Tf").and_then(|v| {
                let c: Vec<f32> = v
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                (c.len() == 3).then(|| Rgb::new(c[0], c[1], c[2]))
            }),
            illum: m.illumination_model,
        })
        .collect();
    if !mesh.normals.iter().all(|n| n.is_finite()) {
        return Err(SceneError::new(
            file,
            None,
            "vn",
            "a vertex normal is not a finite number",
        ));
    }
    if mesh.positions.len() > u32::MAX as usize {
        return Err(SceneError::new(file, None, "v", "more than 2^32 vertices"));
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str =
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n";
    const MTL: &str = "newmtl red\nKa 0.1 0 0\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 32\n";

    fn parse_ok(obj: &str, mtl: Option<&str>) -> ObjMesh {
        parse_obj_str(obj, Path::new("m.obj"), mtl, &Limits::default())
            .unwrap_or_else(|e| panic!("{e}"))
    }

    fn parse_err(obj: &str, mtl: Option<&str>) -> String {
        parse_obj_str(obj, Path::new("m.obj"), mtl, &Limits::default())
            .expect_err("must fail")
            .to_string()
    }

    #[test]
    fn a_quad_fans_into_two_triangles_with_its_material() {
        let m = parse_ok(QUAD, Some(MTL));
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.triangle_lines, vec![7, 7]);
        assert_eq!(m.triangle_materials, vec![Some(0), Some(0)]);
        assert_eq!(m.materials[0].name, "red");
        assert_eq!(m.materials[0].diffuse, Some(Rgb::new(0.8, 0.1, 0.1)));
        assert_eq!(m.materials[0].shininess, Some(32.0));
        assert_eq!(
            m.triangle(1),
            [Vec3A::ZERO, Vec3A::new(1.0, 1.0, 0.0), Vec3A::Y]
        );
    }

    #[test]
    fn polylines_are_not_faces() {
        // The first crash of the `obj` fuzz target (fuzz/artifacts/obj/crash-b89038b7…), byte
        // for byte: tobj turned `l 1 2 3` into a triangle with no `f` line behind it.
        let input: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1 1.0\n0.5 0.5 \xd0\xf5\x99\xdf\
            \xce\xdf\xcd\xdf2 3\nf 1 3 4\nl 1 2 3\n";
        let text = String::from_utf8_lossy(input);
        let m = parse_ok(&text, None);
        assert_eq!(m.triangles.len(), 1);
        assert_eq!(m.triangle(0), [Vec3A::ZERO, Vec3A::Y, Vec3A::Z]);
        assert_eq!(m.triangle_lines, vec![6]);
        let m = parse_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\np 1 2 3\n", None);
        assert!(m.triangles.is_empty());
    }

    #[test]
    fn negative_indices_count_back() {
        let m = parse_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", None);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line_and_column() {
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", None);
        assert!(
            e.starts_with("m.obj:4:7: `f`:") && e.contains("only 3 vertices"),
            "{e}"
        );
        let e = parse_err("v 0 0 0\nv 1 nan 0\n", None);
        assert!(
            e.starts_with("m.obj:2:5: `v`:") && e.contains("finite"),
            "{e}"
        );
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", None);
        assert!(
            e.starts_with("m.obj:4:3:") && e.contains("start at 1"),
            "{e}"
        );
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 2 0 0\n\nf 1 2 3\n", None);
        assert!(e.starts_with("m.obj:5:1: `f`: face 1 is degenerate"), "{e}");
        let e = parse_err("v 0 0 0\nv 1 0 0\nf 1 2\n", None);
        assert!(
            e.starts_with("m.obj:3:1:") && e.contains("at least 3"),
            "{e}"
        );
        let e = parse_err("v 0 0\n", None);
        assert!(e.starts_with("m.obj:1:1:") && e.contains("found 2"), "{e}");
        let e = parse_err("v 0 0 0 0\n", None);
        assert!(e.contains("weight w"), "{e}");
        let e = parse_err("v 1 2 3\nf 1/x/1 1 1\n", None);
        assert!(e.starts_with("m.obj:2:3:"), "{e}");
    }

    #[test]
    fn mtl_errors_name_the_mtl_file_and_line() {
        let e = parse_err(QUAD, Some("newmtl red\nKd 0.8 -0.1 0.1\n"));
        assert!(
            e.starts_with("m.mtl:2:8: `Kd`:") && e.contains("≥ 0"),
            "{e}"
        );
        let e = parse_err(QUAD, Some("Kd 1 1 1\n"));
        assert!(
            e.starts_with("m.mtl:1:1:") && e.contains("before any `newmtl`"),
            "{e}"
        );
        let e = parse_err(QUAD, Some("newmtl red\nNi 0\n"));
        assert!(e.contains("`Ni` must be > 0"), "{e}");
        let e = parse_err(QUAD, None);
        assert!(e.contains("no MTL text"), "{e}");
    }

    #[test]
    fn the_memory_limit_is_checked_before_building() {
        let limits = Limits {
            max_memory: 100,
            ..Limits::default()
        };
        let e = parse_obj_str(QUAD, Path::new("m.obj"), Some(MTL), &limits)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2 triangles") && e.contains("--max-memory"),
            "{e}"
        );
    }

    #[test]
    fn files_must_be_regular() {
        let dir = std::env::temp_dir();
        let e = load_obj(&dir).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let e = load_obj(&dir.join("illum-no-such-mesh.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot read"), "{e}");
    }

    /// What tobj (the parser this one replaced) makes of `obj`: per triangle, its three
    /// positions, its corner normals (`None`: the mesh has none) and its material name.
    type Reference = Vec<([Vec3A; 3], Option<[Vec3A; 3]>, Option<String>)>;

    fn tobj_reference(obj: &str, mtl: &str) -> Reference {
        let options = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ignore_points: true,
            ignore_lines: true,
        };
        // tobj turns `l` polylines of 3+ vertices into faces: the old loader blanked them.
        let surfaces: String = obj
            .lines()
            .map(|l| match l.split_whitespace().next() {
                Some("l" | "p") => "",
                _ => l,
            })
            .collect::<Vec<_>>()
            .join("\n");
        let (models, materials) = tobj::load_obj_buf(&mut surfaces.as_bytes(), &options, |_| {
            tobj::load_mtl_buf(&mut mtl.as_bytes())
        })
        .unwrap();
        let materials = materials.unwrap();
        let any_normals = obj.lines().any(|l| l.starts_with("vn "));
        let mut out = Vec::new();
        for model in &models {
            let m = &model.mesh;
            let v = |i: u32| {
                let i = 3 * i as usize;
                Vec3A::new(m.positions[i], m.positions[i + 1], m.positions[i + 2])
            };
            let n = |i: u32| {
                let i = 3 * i as usize;
                Vec3A::new(m.normals[i], m.normals[i + 1], m.normals[i + 2])
            };
            let name = m.material_id.map(|i| materials[i].name.clone());
            let mut at = 0;
            let arities: Vec<u32> = if m.face_arities.is_empty() {
                vec![3; m.indices.len() / 3]
            } else {
                m.face_arities.clone()
            };
            for arity in arities {
                let idx = &m.indices[at..at + arity as usize];
                for k in 1..idx.len() - 1 {
                    let p = [v(idx[0]), v(idx[k]), v(idx[k + 1])];
                    // Faces without `vn` (in a file with normals) get some other vertex's
                    // normal from tobj; illum makes them flat (the caller replaces those).
                    let normals = any_normals.then(|| {
                        let ni = &m.normal_indices[at..at + arity as usize];
                        [n(ni[0]), n(ni[k]), n(ni[k + 1])]
                    });
                    out.push((p, normals, name.clone()));
                }
                at += arity as usize;
            }
        }
        out
    }

    fn ours(m: &ObjMesh) -> Reference {
        (0..m.triangles.len())
            .map(|i| {
                let normals = (!m.triangle_normals.is_empty())
                    .then(|| m.triangle_normals[i].map(|k| m.normals[k as usize]));
                let name = m.triangle_materials[i].map(|k| m.materials[k as usize].name.clone());
                (m.triangle(i), normals, name)
            })
            .collect()
    }

    #[test]
    fn the_parser_builds_what_tobj_built() {
        // Several objects and groups, material switches (an unknown name: none), negative
        // indices, `v x y z w`, texture coordinates, a quad, a pentagon,
        // comments, CRLF line ends, polylines and points: the same triangles, corner normals
        // and materials as tobj, bit for bit.
        let mtl = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n";
        let obj = "mtllib m.mtl\r\n# a comment\no first\nv 0 0 0\nv 1 0 0\nv 1 1 0 2\n\
                   v 0 1 0\nv 0.3 0.7 0.1\nvt 0 0\nvt 1 0\nvn 0 0 1\nvn 0.1 0 1\n\
                   usemtl red\nf 1/1/1 2/2/2 3//1 4//2\ng second\nusemtl nowhere\n\
                   f -5 -4 -1\nf 5 4 1\nl 1 2 3\np 1\nusemtl blue\nv 2 0 0\nv 2 1 0.5\n\
                   v 3 0.5 0.25\nv 2.5 -1 0\nf 6 7 8 9 2\ng fourth\ns 1\n\
                   f -3//-1 -2//-2 -1//-1\n";
        let m = parse_ok(obj, Some(mtl));
        let mut want = tobj_reference(obj, mtl);
        assert_eq!(want.len(), 2 + 1 + 1 + 3 + 1);
        let got = ours(&m);
        for (i, w) in want.iter_mut().enumerate() {
            if ![14, 29].contains(&m.triangle_lines[i]) {
                // No `vn` on the face: flat, the geometric normal at all three corners.
                let p = w.0;
                w.1 = Some([(p[1] - p[0]).cross(p[2] - p[0]); 3]);
            }
        }
        assert_eq!(got, want);
        assert_eq!(m.positions.len(), 9, "the file's positions, each once");
        assert_eq!(m.triangle_lines, vec![14, 14, 17, 18, 26, 26, 26, 29]);
        // No face with vertex normals: none kept, even though the file defines one.
        let flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\n";
        let m = parse_ok(flat, None);
        assert!(m.normals.is_empty() && m.triangle_normals.is_empty());
        assert_eq!(ours(&m)[0].0, tobj_reference(flat, "")[0].0);
        // A face without normals among faces with them is flat, face by face (tobj decided
        // per object).
        let mixed = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1 2 4\n";
        let m = parse_ok(mixed, None);
        assert_eq!(ours(&m)[0].1, Some([Vec3A::Z; 3]));
        assert_eq!(ours(&m)[1].1, Some([Vec3A::new(0.0, -1.0, 0.0); 3]));
        // Vertex colours are ignored (tobj refused a file where only some vertices had them).
        let m = parse_ok("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n", None);
        assert_eq!(m.triangle(0), [Vec3A::ZERO, Vec3A::X, Vec3A::Y]);
    }
}
