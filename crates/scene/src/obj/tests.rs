use super::*;
use illum_math::{Rgb, Vec3A};

const QUAD: &str = "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n";
const MTL: &str = "newmtl red\nKa 0.1 0 0\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 32\n";

fn parse_bytes(obj: &[u8], mtl: Option<&[u8]>) -> ObjMesh {
    parse_obj(obj, Path::new("m.obj"), mtl, &Limits::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn parse_ok(obj: &str, mtl: Option<&str>) -> ObjMesh {
    parse_bytes(obj.as_bytes(), mtl.map(str::as_bytes))
}

fn parse_err(obj: &str, mtl: Option<&str>) -> String {
    parse_obj(
        obj.as_bytes(),
        Path::new("m.obj"),
        mtl.map(str::as_bytes),
        &Limits::default(),
    )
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
    // A polyline (`l`) or points (`p`) with three vertices carry no surface: tobj reads
    // `l 1 2 3` as a triangle, which would give a triangle no `f` line stands behind.
    let input: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1 1.0\n0.5 0.5 \xd0\xf5\x99\xdf\
        \xce\xdf\xcd\xdf2 3\nf 1 3 4\nl 1 2 3\n";
    let m = parse_bytes(input, None);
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
    // (OBJ text, how the error starts, what it says)
    let cases = [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "m.obj:4:7: `f`:",
            "only 3 vertices",
        ),
        ("v 0 0 0\nv 1 nan 0\n", "m.obj:2:5: `v`:", "finite"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "m.obj:4:3:",
            "start at 1",
        ),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", "m.obj:3:1:", "at least 3"),
        ("v 0 0\n", "m.obj:1:1:", "found 2"),
        ("v 0 0 0 0\n", "m.obj:1:9:", "weight w"),
        (
            "v 1 2 3\nf 1/x/1 1 1\n",
            "m.obj:2:3:",
            "`x` in `1/x/1` is not an index",
        ),
    ];
    for (obj, at, says) in cases {
        let e = parse_err(obj, None);
        assert!(e.starts_with(at) && e.contains(says), "{obj:?}: {e}");
    }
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
    let e = parse_err(QUAD, Some("newmtl red\nNi -1\n"));
    assert!(e.starts_with("m.mtl:2:4: `Ni`: `Ni` must be > 0"), "{e}");
    let e = parse_err(QUAD, None);
    assert!(
        e.starts_with("m.obj:1:1: `mtllib`: cannot read the MTL file `quad.mtl` (looked in m.mtl)")
            && e.contains("no MTL text"),
        "{e}"
    );
}

#[test]
fn the_memory_limit_is_checked_before_building() {
    let limits = Limits {
        max_memory: 100,
        ..Limits::default()
    };
    let e = parse_obj(
        QUAD.as_bytes(),
        Path::new("m.obj"),
        Some(MTL.as_bytes()),
        &limits,
    )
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

/// What tobj (a common Rust OBJ reader, the reference here) makes of `obj`: per triangle, its three
/// positions, its corner normals (`None`: the mesh has none) and its material name.
type Reference = Vec<([Vec3A; 3], Option<[Vec3A; 3]>, Option<String>)>;

fn tobj_reference(obj: &str, mtl: &str) -> Reference {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // tobj turns `l` polylines of 3+ vertices into faces; illum does not, so blank them.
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
fn the_parser_builds_what_tobj_builds() {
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
    // A face without normals among faces with them is flat, face by face (tobj decides
    // per object).
    let mixed = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1 2 4\n";
    let m = parse_ok(mixed, None);
    assert_eq!(ours(&m)[0].1, Some([Vec3A::Z; 3]));
    assert_eq!(ours(&m)[1].1, Some([Vec3A::new(0.0, -1.0, 0.0); 3]));
    // Vertex colours are ignored (tobj refuses a file where only some vertices have them).
    let m = parse_ok("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n", None);
    assert_eq!(m.triangle(0), [Vec3A::ZERO, Vec3A::X, Vec3A::Y]);
}

#[test]
fn zero_area_fan_triangles_are_kept_for_the_accelerator_and_named_once() {
    // `f 1 2 2 3`: the fan's first triangle repeats vertex 2; `f 1 4 2`: v4 coincides with v1.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 0\nf 1 2 2 3\nf 1 4 2\nf 1 2 3\n";
    let m = parse_ok(obj, None);
    assert_eq!(
        m.triangles,
        vec![[0, 1, 1], [0, 1, 2], [0, 3, 1], [0, 1, 2]]
    );
    assert_eq!(
        m.warnings,
        vec![
            "m.obj:5: `f`: 2 triangle(s) without area skipped (a polygon repeating a vertex, or \
             corners that coincide or are collinear); the first comes from this face"
        ]
    );
}

#[test]
fn nameless_usemtl_and_mtllib_are_warnings() {
    let obj = "mtllib\nmtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n\
               usemtl   \nf 1 2 3\n";
    let m = parse_ok(obj, Some(MTL));
    assert_eq!(m.triangle_materials, vec![Some(0), None]);
    assert_eq!(m.warnings.len(), 2, "{:?}", m.warnings);
    assert!(
        m.warnings[0].starts_with("m.obj:1: `mtllib`: "),
        "{:?}",
        m.warnings
    );
    assert!(
        m.warnings[1].starts_with("m.obj:8: `usemtl`: "),
        "{:?}",
        m.warnings
    );
}

/// A mesh file of several parallel pieces (`chunks.rs`, about 1 MB each): strips of quads
/// whose faces use negative indices and normals defined further back, so a piece that
/// counted wrongly would resolve them to other vertices.
fn strip_file(rows: usize) -> String {
    let mut s = String::from("# strip\n");
    for r in 0..rows {
        let y = r as f32 * 0.25;
        s += &format!("v 0 {y} 0\nv 1 {y} 0\nv 1 {y} 1\nv 0 {y} 1 2\nvn 0 1 {r}\n");
        s += "f -4//-1 -3//-1 -2//-1 -1//-1\n";
    }
    s
}

#[test]
fn a_file_read_in_parallel_pieces_builds_what_one_pass_builds() {
    let rows = 60_000; // 3.4 MB: four pieces
    let text = strip_file(rows);
    assert!(super::chunks::chunks(text.as_bytes()).len() >= 3);
    let m = parse_ok(&text, None);
    assert_eq!(m.triangles.len(), 2 * rows);
    assert_eq!((m.positions.len(), m.normals.len()), (4 * rows, rows));
    for r in [0, 1, rows / 2, rows - 1] {
        let v = 4 * r as u32;
        assert_eq!(m.triangles[2 * r + 1], [v, v + 2, v + 3]);
        assert_eq!(m.triangle_normals[2 * r], [r as u32; 3]);
        assert_eq!(m.triangle_lines[2 * r], 7 + 6 * r as u32);
        let y = r as f32 * 0.25;
        // `v x y z w` divided by its weight 2.
        assert_eq!(m.positions[4 * r + 3], Vec3A::new(0.0, y, 1.0) / 2.0);
        assert_eq!(m.normals[r], Vec3A::new(0.0, 1.0, r as f32));
    }
}

#[test]
fn a_bad_line_in_a_later_piece_is_named_and_the_first_bad_line_wins() {
    let rows = 60_000;
    let text = strip_file(rows);
    let lines: Vec<&str> = text.lines().collect();
    // One bad index in the third megabyte, one bad number after it.
    let (first, second) = (6 * 40_000, 6 * 50_000);
    let broken: String = lines
        .iter()
        .enumerate()
        .map(|(i, l)| match i {
            _ if i == first => "f -4//-1 -3//-1 -2//-1 -1//99999\n".to_string(),
            _ if i == second => "v 0 zero 0\n".to_string(),
            _ => format!("{l}\n"),
        })
        .collect();
    let e = parse_err(&broken, None);
    assert!(
        e.contains(&format!("m.obj:{}:", first + 1)),
        "names line {}: {e}",
        first + 1
    );
    // The line is row 39,999's face: 40,000 normals before it, counted across the pieces.
    assert!(
        e.contains("refers to normal 99999, but only 40000 normals are defined"),
        "{e}"
    );
    let only_second: String = broken.replacen("-1//99999", "-1//-1", 1);
    let e = parse_err(&only_second, None);
    assert!(e.contains(&format!("m.obj:{}:", second + 1)), "{e}");
    assert!(e.contains("`zero` is not a number"), "{e}");
}

#[test]
fn any_cut_builds_what_one_piece_builds() {
    // Everything whose reading depends on what came before: negative indices, materials
    // switched (by name, to an unknown name, by a nameless `usemtl`) and an `mtllib` read
    // midway, faces with and without normals (flat normals numbered in file order) and
    // coordinates, polygons, zero-area fans. Cut into pieces down to one line each, the mesh,
    // its warnings included, is the one piece's.
    let mtl = b"newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n";
    let mut obj = String::from("# cuts\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\n");
    for r in 0..40 {
        let y = r as f32;
        obj += &format!(
            "v 0 {y} 1\nv 1 {y} 1.5\nv 1 {} 2\nv 0 {} 1\n",
            y + 1.0,
            y + 1.0
        );
        obj += &format!("vt {} 0\nvt 1 {}\nvn 0 0 1\nvn 0.5 0.5 {r}\n", r % 3, r % 5);
        match r % 7 {
            0 => obj += "mtllib m.mtl\nusemtl red\n",
            2 => obj += "usemtl blue\n",
            4 => obj += "usemtl\n",
            5 => obj += "usemtl green\n",
            _ => {}
        }
        obj += "f -4/-2/-1 -3/-1/-2 -2/-2/-1 -1/-1/-2\n";
        obj += "f -4 -3 -2\n";
        obj += "f -4//-1 -4//-1 -3//-2\n";
        if r % 3 == 0 {
            obj += "f -1/-1 -2/-2 -3/-1 -4/-2 -1/-1\n";
        }
    }
    let whole = super::parse_obj_in_pieces(obj.as_bytes(), Path::new("m.obj"), mtl, 1 << 20)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!whole.triangle_normals.is_empty() && !whole.triangle_uvs.is_empty());
    assert!(whole.warnings.len() >= 2, "{:?}", whole.warnings);
    for piece_bytes in [1000, 97, 1] {
        let cut = super::parse_obj_in_pieces(obj.as_bytes(), Path::new("m.obj"), mtl, piece_bytes)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            cut == whole,
            "pieces of {piece_bytes} bytes build another mesh"
        );
    }
}

#[test]
fn a_large_file_read_in_pieces_is_the_file() {
    // 20 MB and a few bytes: three pieces, the last one short; a pattern that no piece shares.
    let path = std::env::temp_dir().join(format!("illum-read-{}.bin", std::process::id()));
    let bytes: Vec<u8> = (0..20_000_003u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(&path, &bytes).unwrap();
    let got = super::read_in_parallel(&path, bytes.len() as u64).unwrap();
    // A file shorter than it was measured is an error, not a zero-padded read.
    let short = super::read_in_parallel(&path, bytes.len() as u64 + 1);
    std::fs::remove_file(&path).unwrap();
    assert!(got == bytes, "the bytes read differ");
    assert!(short.is_err());
}
