use super::*;
use std::path::Path;

fn limits() -> Limits {
    Limits {
        max_samples: u64::MAX,
        max_depth: 256,
        max_memory: 1 << 30,
    }
}

fn parse(bytes: &[u8]) -> Result<PlyMesh, SceneError> {
    parse_ply(bytes, Path::new("m.ply"), &limits())
}

/// A value of a binary record.
#[derive(Clone, Copy)]
enum V {
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    F32(f32),
    F64(f64),
}

fn put(out: &mut Vec<u8>, v: V, big: bool) {
    macro_rules! bytes {
        ($x:expr) => {
            if big {
                out.extend_from_slice(&$x.to_be_bytes())
            } else {
                out.extend_from_slice(&$x.to_le_bytes())
            }
        };
    }
    match v {
        V::I8(x) => bytes!(x),
        V::U8(x) => bytes!(x),
        V::I16(x) => bytes!(x),
        V::U16(x) => bytes!(x),
        V::I32(x) => bytes!(x),
        V::U32(x) => bytes!(x),
        V::F32(x) => bytes!(x),
        V::F64(x) => bytes!(x),
    }
}

/// Five vertices (position, normal, uv) and two faces: a quad and a triangle.
const POSITIONS: [[f32; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.5, 0.5, 1.0],
];
const NORMALS: [[f32; 3]; 5] = [
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.6, 0.8],
    [0.0, 0.0, 1.0],
    [0.6, 0.0, 0.8],
];
const UVS: [[f32; 2]; 5] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.25]];
const FACES: [&[u32]; 2] = [&[0, 1, 2, 3], &[1, 4, 2]];

fn header(format: &str, uv: [&str; 2], index: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment made by illum's tests\nelement vertex 5\n\
         property float x\nproperty float y\nproperty float z\nproperty float nx\n\
         property float ny\nproperty float nz\nproperty float {}\nproperty float {}\n\
         property uchar red\nelement face 2\nproperty list {index} vertex_indices\n\
         end_header\n",
        uv[0], uv[1]
    )
}

fn ascii(uv: [&str; 2]) -> Vec<u8> {
    let mut s = header("ascii", uv, "uchar int");
    for i in 0..5 {
        let (p, n, t) = (POSITIONS[i], NORMALS[i], UVS[i]);
        s += &format!(
            "{} {} {} {} {} {} {} {} 200\n",
            p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]
        );
    }
    for f in FACES {
        let idx: Vec<String> = f.iter().map(u32::to_string).collect();
        s += &format!("{} {}\n", f.len(), idx.join(" "));
    }
    s.into_bytes()
}

/// The mesh in binary with the index list written as `count`/`item` through `index`.
fn binary(big: bool, list: &str, index: impl Fn(u32) -> V, count: impl Fn(usize) -> V) -> Vec<u8> {
    let format = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut out = header(format, ["u", "v"], list).into_bytes();
    for i in 0..5 {
        for c in POSITIONS[i].iter().chain(&NORMALS[i]).chain(&UVS[i]) {
            put(&mut out, V::F32(*c), big);
        }
        put(&mut out, V::U8(200), big);
    }
    for f in FACES {
        put(&mut out, count(f.len()), big);
        for &k in f {
            put(&mut out, index(k), big);
        }
    }
    out
}

fn expected() -> (Vec<Vec3A>, Vec<[u32; 3]>) {
    (
        POSITIONS.iter().map(|p| Vec3A::from_array(*p)).collect(),
        vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]],
    )
}

fn check(m: &PlyMesh) {
    let (p, t) = expected();
    assert_eq!(m.positions, p);
    assert_eq!(
        m.triangles, t,
        "the quad is fanned from its first vertex, as OBJ does"
    );
    let n: Vec<Vec3A> = NORMALS.iter().map(|n| Vec3A::from_array(*n)).collect();
    assert_eq!(m.normals, n);
    assert_eq!(m.uvs, UVS.to_vec());
}

#[test]
fn ascii_and_both_binary_orders_give_the_same_mesh() {
    let a = parse(&ascii(["u", "v"])).unwrap();
    check(&a);
    for big in [false, true] {
        let b = parse(&binary(
            big,
            "uchar int",
            |k| V::I32(k as i32),
            |n| V::U8(n as u8),
        ));
        let b = b.unwrap_or_else(|e| panic!("big endian {big}: {e}"));
        check(&b);
        assert_eq!(b.positions, a.positions);
    }
    assert_eq!(
        a.warnings,
        vec!["m.ply:4: `vertex`: vertex properties not read: red"],
        "the skipped colour, at its element's header line"
    );
}

#[test]
fn index_lists_of_every_integer_width_are_read() {
    type Writers = (&'static str, fn(u32) -> V, fn(usize) -> V);
    let widths: [Writers; 6] = [
        ("char char", |k| V::I8(k as i8), |n| V::I8(n as i8)),
        ("uchar uchar", |k| V::U8(k as u8), |n| V::U8(n as u8)),
        ("short short", |k| V::I16(k as i16), |n| V::I16(n as i16)),
        ("ushort ushort", |k| V::U16(k as u16), |n| V::U16(n as u16)),
        ("int uint", |k| V::U32(k), |n| V::I32(n as i32)),
        ("uint32 int32", |k| V::I32(k as i32), |n| V::U32(n as u32)),
    ];
    for (list, index, count) in widths {
        for big in [false, true] {
            let m = parse(&binary(big, list, index, count))
                .unwrap_or_else(|e| panic!("list {list}, big endian {big}: {e}"));
            check(&m);
        }
    }
}

#[test]
fn every_uv_spelling_is_read() {
    for uv in [
        ["u", "v"],
        ["s", "t"],
        ["texture_u", "texture_v"],
        ["texture_s", "texture_t"],
    ] {
        let m = parse(&ascii(uv)).unwrap_or_else(|e| panic!("{uv:?}: {e}"));
        assert_eq!(m.uvs, UVS.to_vec(), "{uv:?}");
    }
}

#[test]
fn positions_only_with_double_coordinates_and_extra_elements() {
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
                property double z\nelement face 1\nproperty list uchar uint vertex_index\n\
                property int flags\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n\
                end_header\n0 0 0\n1 0 0\n0 1 0\n\n3 0 1 2 7\n0 1\n";
    let m = parse(text.as_bytes()).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    assert!(m.normals.is_empty() && m.uvs.is_empty());
    assert_eq!(
        m.warnings,
        vec![
            "m.ply:10: `edge`: element `edge` (1 entries) is not read",
            "m.ply:7: `face`: face properties not read: flags",
        ]
    );
}

#[test]
fn degenerate_faces_are_kept_and_counted_once() {
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 3\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n3 0 0 1\n4 0 1 2 1\n";
    let m = parse(text.as_bytes()).unwrap();
    assert_eq!(
        m.triangles.len(),
        4,
        "kept: the accelerator skips and counts them"
    );
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert!(
        m.warnings[0].starts_with("m.ply:13: `face`: 4 triangle(s) without area skipped"),
        "{:?}",
        m.warnings
    );
}

fn error(bytes: &[u8]) -> String {
    match parse(bytes) {
        Ok(_) => panic!("accepted: {}", String::from_utf8_lossy(bytes)),
        Err(e) => e.to_string(),
    }
}

const TRI_HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
                          property float y\nproperty float z\nelement face 1\n\
                          property list uchar int vertex_indices\nend_header\n";

#[test]
fn bad_values_are_located_errors() {
    let with = |body: &str| format!("{TRI_HEADER}{body}").into_bytes();
    let e = error(&with("0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n"));
    assert!(
        e.starts_with("m.ply:11:1: `vertex`: `vertex` element 1:"),
        "{e}"
    );
    let e = error(&with("0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"));
    assert!(
        e.starts_with("m.ply:13:1: `face`: face 0: refers to vertex 3, but the file has 3"),
        "{e}"
    );
    let e = error(&with("0 0 0\n1 0 0\n0 1 0\n2 0 1\n"));
    assert!(
        e.contains("face 0: a face needs at least 3 vertices, found 2"),
        "{e}"
    );
    let e = error(&with("0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"));
    assert!(e.contains("face 0: the vertex index -1 is negative"), "{e}");
    let e = error(&with("0 0 0\n1 0 0\n0 1 0\n\n\n\n"));
    assert!(e.contains("after 0 of the 1 `face` elements"), "{e}");
    let e = error(&with("0 0 0\n1e39 0 0\n0 1 0\n3 0 1 2\n"));
    assert!(
        e.contains("vertex 1: the position is not a finite number"),
        "{e}"
    );
    let e = error(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n");
    assert!(
        e.starts_with("m.ply:3:1: `vertex`: the `vertex` element needs a scalar property `z`"),
        "{e}"
    );
    let e = error(b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar float vertex_indices\nend_header\n");
    assert!(
        e.contains("`vertex_indices` must be a list of integers"),
        "{e}"
    );
    let e = error(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n");
    assert!(e.starts_with("m.ply:4:1: not a PLY header"), "{e}");
    let e = error(b"solid cube\nfacet normal 0 0 1\n");
    assert!(e.contains("not a PLY header"), "{e}");
    let e = error(b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n");
    assert!(e.contains("declares no `vertex` element"), "{e}");
}

#[test]
fn header_counts_beyond_the_file_are_refused_before_allocating() {
    // 4 billion vertices of 12 bytes in a file of a few bytes: no 48 GB allocation.
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    b.extend_from_slice(&[0; 24]);
    let e = error(&b);
    assert!(
        e.starts_with("m.ply:3:1: `vertex`: the header declares 4000000000 `vertex` elements"),
        "{e}"
    );
    let e = error(format!("{}0 0 0\n", TRI_HEADER.replace("vertex 3", "vertex 300")).as_bytes());
    assert!(e.contains("cannot hold them"), "{e}");
    // The memory limit, from the face count, before any face is read.
    let small = Limits {
        max_memory: 300,
        ..limits()
    };
    let faces = ascii(["u", "v"]);
    let e = parse_ply(&faces, Path::new("m.ply"), &small).unwrap_err();
    assert!(e.message.contains("--max-memory"), "{e}");
}

#[test]
fn a_binary_nan_is_refused() {
    let mut b = binary(false, "uchar int", |k| V::I32(k as i32), |n| V::U8(n as u8));
    let at = header("binary_little_endian", ["u", "v"], "uchar int").len() + 4;
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = error(&b);
    assert!(
        e.contains("vertex 0: the position is not a finite number (at byte"),
        "{e}"
    );
}

/// Every prefix of each file and a few thousand single-byte corruptions: an error or a mesh,
/// never a panic (the scene loader turns the error into exit 2).
#[test]
fn truncated_and_corrupted_files_never_panic() {
    let files = [
        ascii(["u", "v"]),
        binary(false, "uchar int", |k| V::I32(k as i32), |n| V::U8(n as u8)),
        binary(true, "ushort uint", V::U32, |n| V::U16(n as u16)),
    ];
    for f in &files {
        let head = f.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        for len in 0..f.len() {
            let r = parse(&f[..len]);
            // Cut inside the body: the counts no longer fit or the last element is short.
            let complete = len == f.len() - 1 && f[len] == b'\n';
            if len > head && !complete {
                assert!(
                    r.is_err(),
                    "a file cut at {len} of {} was accepted",
                    f.len()
                );
            }
        }
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1d);
        for _ in 0..3000 {
            let state = rng.next_u64();
            let mut g = f.clone();
            let at = (state % g.len() as u64) as usize;
            g[at] = (state >> 32) as u8;
            let _ = parse(&g);
        }
    }
}

#[test]
fn big_endian_doubles_and_a_vertex_list_after_the_faces() {
    // Faces before vertices (legal): their degenerate triangles are counted at the end.
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement face 2\n\
                  property list uchar ushort vertex_indices\nelement vertex 3\n\
                  property double x\nproperty double y\nproperty double z\nend_header\n"
        .to_vec();
    for f in [[0u16, 1, 2], [0, 0, 1]] {
        put(&mut b, V::U8(3), true);
        for k in f {
            put(&mut b, V::U16(k), true);
        }
    }
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.25, 0.0]] {
        for c in p {
            put(&mut b, V::F64(c), true);
        }
    }
    let m = parse(&b).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 0, 1]]);
    assert_eq!(m.positions[2], Vec3A::new(0.0, 0.25, 0.0));
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert!(m.warnings[0].starts_with("m.ply: `face`: 1 triangle(s) without area"));
}

#[test]
fn crlf_line_ends_read_the_same() {
    let text = String::from_utf8(ascii(["u", "v"]))
        .unwrap()
        .replace('\n', "\r\n");
    let m = parse(text.as_bytes()).unwrap();
    check(&m);
}
