//! OBJ/MTL meshes into validated triangles.
//!
//! [`tobj`] does the parsing; it reports errors without a place (`face parse error`), so a
//! line-by-line pass runs first and checks what the renderer relies on, naming the file, line
//! and column of the offending text: numbers that parse and are finite, faces with at least
//! three vertices, every index inside the vertices defined so far (OBJ indices are 1-based and
//! negative ones count back from the last vertex: Wavefront's OBJ specification, appendix B1),
//! and MTL colours that are finite and non-negative. After `tobj` has built the mesh, polygons
//! are fanned into triangles and each triangle must have an area, or the error names the face's
//! line.
//!
//! The estimated memory of the mesh ([`crate::limits::mesh_bytes`]) is checked against the
//! limits after counting faces and before building anything.
//!
//! API for the scene loader (`[[object]] kind = "mesh"`): [`load_obj_with`] (or [`load_obj`]
//! with the default limits) returns an [`ObjMesh`]; `ObjMesh::triangle(i)` gives the vertices of
//! triangle `i`, already checked to build an `illum_geometry::Triangle`.

use crate::error::{Location, SceneError};
use crate::limits::Limits;
use illum_math::{Rgb, Vec3A};
use std::cell::RefCell;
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
    /// Vertex normals (`vn`), and per triangle the normal index of each corner. Empty when no
    /// face has normals; a face without them, in a mesh where others have them, gets its
    /// geometric normal at all three corners (flat shading, as written).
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

/// What the line-by-line pass learns: the line of each face (in file order) and the number of
/// triangles the faces fan into.
struct Prescan {
    face_lines: Vec<u32>,
    triangles: u64,
}

fn prescan_obj(file: &Path, text: &str) -> Result<Prescan, SceneError> {
    let mut counts = [0i64; 3]; // v, vt, vn defined so far
    let mut face_lines = Vec::new();
    let mut triangles = 0u64;
    for (number, start, line) in lines(text) {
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
                    face_lines.push(number);
                    triangles += args.len() as u64 - 2;
                }
            }
            _ => {}
        }
    }
    Ok(Prescan {
        face_lines,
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

    // tobj calls the loader once per `mtllib`; the first error is kept and returned.
    let mtl_error: RefCell<Option<SceneError>> = RefCell::new(None);
    let loader = |name: &Path| -> tobj::MTLLoadResult {
        let result = mtl(name).and_then(|(path, text)| {
            prescan_mtl(&path, &text)?;
            tobj::load_mtl_buf(&mut text.as_bytes())
                .map_err(|e| SceneError::new(&path, None, "", format!("MTL: {e}")))
        });
        result.map_err(|e| {
            mtl_error.borrow_mut().get_or_insert(e);
            tobj::LoadError::MaterialParseError
        })
    };
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // tobj parses `l` (polyline) elements with the face parser and keeps those of three or more
    // vertices as polygons (`ignore_lines` drops only two-vertex ones); the OBJ specification
    // makes them curves, never surfaces. Found by the `obj` fuzz target: such a "face" had no
    // line of its own. They and `p` (points) are blanked before tobj sees the text.
    let surfaces_only: String = lines(text)
        .map(|(_, _, l)| {
            let head = l.split_whitespace().next();
            if matches!(head, Some("l") | Some("p")) {
                ""
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let (models, materials) = tobj::load_obj_buf(&mut surfaces_only.as_bytes(), &options, loader)
        .map_err(|e| SceneError::new(file, None, "", format!("OBJ: {e}")))?;
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let materials = materials.map_err(|e| SceneError::new(file, None, "", format!("MTL: {e}")))?;

    let mut mesh = ObjMesh {
        file: file.to_path_buf(),
        positions: Vec::new(),
        triangles: Vec::new(),
        triangle_lines: Vec::new(),
        triangle_materials: Vec::new(),
        normals: Vec::new(),
        triangle_normals: Vec::new(),
        materials: materials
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
            .collect(),
    };
    // Vertex normals are kept only when some face has them (geometric normals otherwise: no
    // interpolation cost, no memory).
    let any_normals = models.iter().any(|m| {
        !m.mesh.normal_indices.is_empty() && m.mesh.normal_indices.len() == m.mesh.indices.len()
    });
    let mut face = 0usize;
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u64;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3A::new(p[0], p[1], p[2])),
        );
        let material = m.material_id.map(|i| i as u32);
        let normal_base = mesh.normals.len() as u64;
        let has_normals = !m.normal_indices.is_empty() && m.normal_indices.len() == m.indices.len();
        if has_normals {
            mesh.normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3A::new(n[0], n[1], n[2])),
            );
        }
        let mut at = 0usize;
        let arities: Box<dyn Iterator<Item = u32>> = if m.face_arities.is_empty() {
            Box::new(std::iter::repeat_n(3, m.indices.len() / 3))
        } else {
            Box::new(m.face_arities.iter().copied())
        };
        for arity in arities {
            let Some(&line) = scan.face_lines.get(face) else {
                return Err(SceneError::new(
                    file,
                    None,
                    "f",
                    "OBJ: the parser found more faces than there are `f` lines",
                ));
            };
            face += 1;
            let idx = m
                .indices
                .get(at..at + arity as usize)
                .ok_or_else(|| SceneError::new(file, None, "f", "OBJ: face indices out of step"))?;
            let nidx = if has_normals {
                m.normal_indices.get(at..at + arity as usize)
            } else {
                None
            };
            at += arity as usize;
            for k in 1..idx.len().saturating_sub(1) {
                let t = [idx[0], idx[k], idx[k + 1]].map(|i| (base + u64::from(i)) as u32);
                let p = t.map(|i| mesh.positions[i as usize]);
                if illum_geometry::Triangle::new(p[0], p[1], p[2]).is_none() {
                    let message = format!(
                        "face {face} is degenerate: its vertices {:?}, {:?}, {:?} are collinear \
                         or coincide, so it has no area",
                        p[0].to_array(),
                        p[1].to_array(),
                        p[2].to_array()
                    );
                    let span = line_span(text, line).unwrap_or(0..0);
                    return Err(located(file, text, span, "f", message));
                }
                mesh.triangles.push(t);
                mesh.triangle_lines.push(line);
                mesh.triangle_materials.push(material);
                match nidx {
                    _ if !any_normals => {}
                    Some(n) => mesh
                        .triangle_normals
                        .push([n[0], n[k], n[k + 1]].map(|i| (normal_base + u64::from(i)) as u32)),
                    None => {
                        // Flat: the face's own normal at its three corners (some other face of
                        // the file has vertex normals).
                        let flat = (p[1] - p[0]).cross(p[2] - p[0]);
                        mesh.normals.push(flat);
                        let i = mesh.normals.len() as u32 - 1;
                        mesh.triangle_normals.push([i, i, i]);
                    }
                }
            }
        }
    }
    if face != scan.face_lines.len() {
        return Err(SceneError::new(
            file,
            None,
            "f",
            format!(
                "OBJ: the parser found {face} faces where illum counted {} `f` lines",
                scan.face_lines.len()
            ),
        ));
    }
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

/// Byte span of 1-based line `line` (None for 0 or past the end).
fn line_span(text: &str, line: u32) -> Option<Range<usize>> {
    lines(text)
        .find(|(n, _, _)| *n == line)
        .map(|(_, start, l)| start..start + l.len())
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
}
