//! PLY meshes through the scene format: one mesh written as OBJ and as PLY (ASCII, binary
//! little and big endian) renders the same image bits; a shipped PLY with skipped properties
//! loads with its warnings; truncated and corrupt PLY files exit 2 with the file and the scene
//! key that named them.

mod common;
use common::*;
use std::path::Path;

fn scene(object: &str) -> String {
    grey_object_scene([0.0, 1.4, 2.2], [0.0, 0.1, 0.0], object)
}

/// A scratch directory `name` holding `s.toml`: the scene with `tests/data/colour_quads.ply`.
fn shipped_ply_scene(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let dir = scratch(name);
    let object = format!(
        "kind = \"mesh\"\npath = \"{}\"",
        data.join("colour_quads.ply").display()
    );
    let s = write(&dir, "s.toml", &scene(&object));
    (dir, s)
}

/// A bumpy 6×6 grid of quads over [-1, 1]², with analytic normals, plus one triangle: the
/// positions, the normals and the faces (quads and the triangle).
struct Mesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    faces: Vec<Vec<u32>>,
}

fn mesh() -> Mesh {
    let n = 7;
    let (mut positions, mut normals, mut faces) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..n {
            let x = -1.0 + 2.0 * i as f32 / (n - 1) as f32;
            let z = -1.0 + 2.0 * j as f32 / (n - 1) as f32;
            let y = 0.2 * (2.0 * x).sin() * (1.5 * z).cos();
            positions.push([x, y, z]);
            // n ∝ (−∂y/∂x, 1, −∂y/∂z); not normalised (the mesh normalises on use).
            let dx = 0.4 * (2.0 * x).cos() * (1.5 * z).cos();
            let dz = -0.3 * (2.0 * x).sin() * (1.5 * z).sin();
            normals.push([-dx, 1.0, -dz]);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let k = j * n + i;
            // Counter-clockwise seen from above (+y).
            faces.push(vec![k, k + n, k + n + 1, k + 1]);
        }
    }
    positions.push([0.0, 0.9, 0.0]);
    normals.push([0.0, 0.0, 1.0]);
    let top = positions.len() as u32 - 1;
    faces.push(vec![0, n - 1, top]);
    Mesh {
        positions,
        normals,
        faces,
    }
}

fn obj(m: &Mesh, with_normals: bool) -> String {
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    if with_normals {
        for n in &m.normals {
            s += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
        }
    }
    for f in &m.faces {
        let refs: Vec<String> = f
            .iter()
            .map(|k| match with_normals {
                true => format!("{0}//{0}", k + 1),
                false => (k + 1).to_string(),
            })
            .collect();
        s += &format!("f {}\n", refs.join(" "));
    }
    s
}

fn ply_header(m: &Mesh, format: &str, with_normals: bool) -> String {
    let mut s = format!(
        "ply\nformat {format} 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\n",
        m.positions.len()
    );
    if with_normals {
        s += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    s += &format!(
        "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        m.faces.len()
    );
    s
}

fn vertex(m: &Mesh, i: usize, with_normals: bool) -> Vec<f32> {
    let mut v = m.positions[i].to_vec();
    if with_normals {
        v.extend_from_slice(&m.normals[i]);
    }
    v
}

fn ply_ascii(m: &Mesh, with_normals: bool) -> Vec<u8> {
    let mut s = ply_header(m, "ascii", with_normals);
    for i in 0..m.positions.len() {
        let v: Vec<String> = vertex(m, i, with_normals)
            .iter()
            .map(f32::to_string)
            .collect();
        s += &(v.join(" ") + "\n");
    }
    for f in &m.faces {
        let idx: Vec<String> = f.iter().map(u32::to_string).collect();
        s += &format!("{} {}\n", f.len(), idx.join(" "));
    }
    s.into_bytes()
}

fn ply_binary(m: &Mesh, big: bool, with_normals: bool) -> Vec<u8> {
    let format = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut out = ply_header(m, format, with_normals).into_bytes();
    let order = |b: [u8; 4]| {
        if big { b } else { [b[3], b[2], b[1], b[0]] }
    };
    for i in 0..m.positions.len() {
        for c in vertex(m, i, with_normals) {
            out.extend_from_slice(&order(c.to_be_bytes()));
        }
    }
    for f in &m.faces {
        out.push(f.len() as u8);
        for &k in f {
            out.extend_from_slice(&order(k.to_be_bytes()));
        }
    }
    out
}

fn render_mesh(dir: &Path, name: &str, bytes: &[u8]) -> Vec<[u32; 3]> {
    std::fs::write(dir.join(name), bytes).unwrap();
    let s = write(
        dir,
        &format!("{name}.toml"),
        &scene(&format!(
            "kind = \"mesh\"\npath = \"{name}\"\nmaterial = \"grey\""
        )),
    );
    let out = dir.join(format!("{name}.exr"));
    let o = render(&s, &out, &[]);
    assert!(
        !stderr(&o).contains("warning"),
        "{name}: no warning expected: {}",
        stderr(&o)
    );
    bits(&read_exr(&out).2)
}

#[test]
fn the_same_mesh_as_ply_and_as_obj_gives_the_same_image_bits() {
    let dir = scratch("ply_equals_obj");
    let m = mesh();
    for with_normals in [true, false] {
        let tag = if with_normals { "smooth" } else { "flat" };
        let reference = render_mesh(
            &dir,
            &format!("{tag}.obj"),
            obj(&m, with_normals).as_bytes(),
        );
        let lit = reference.iter().filter(|p| p[0] != 0).count();
        assert!(
            lit > reference.len() / 3,
            "{tag}: the mesh covers the view ({lit} lit)"
        );
        for (name, bytes) in [
            (format!("{tag}.ply"), ply_ascii(&m, with_normals)),
            (format!("{tag}-le.ply"), ply_binary(&m, false, with_normals)),
            (format!("{tag}-be.ply"), ply_binary(&m, true, with_normals)),
        ] {
            let got = render_mesh(&dir, &name, &bytes);
            assert!(got == reference, "{name} renders other bits than the OBJ");
        }
    }
    // The interpolated normals change the picture: the comparison above can fail.
    let smooth = render_mesh(&dir, "s2.ply", &ply_ascii(&m, true));
    let flat = render_mesh(&dir, "f2.ply", &ply_ascii(&m, false));
    assert!(smooth != flat, "normals are read");
}

#[test]
fn the_shipped_ply_loads_with_its_warnings() {
    let (dir, s) = shipped_ply_scene("ply_shipped");
    let json = dir.join("s.json");
    let o = render(&s, &dir.join("s.exr"), &["--stats", json.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(
        err.contains("colour_quads.ply:4: `vertex`: vertex properties not read: red, green, blue"),
        "{err}"
    );
    assert!(
        err.contains("colour_quads.ply:27: `face`: 1 triangle(s) without area skipped"),
        "{err}"
    );
    let st = read_stats(&json);
    assert_eq!(
        st["bvh"]["mesh_triangles"], 5,
        "two quads and a triangle → 5 triangles"
    );
    assert_eq!(
        st["bvh"]["mesh_degenerate_skipped"], 1,
        "the accelerator skips the triangle the warning counts"
    );
    assert_eq!(st["nonfinite_samples"], 0);
}

#[test]
fn truncated_and_corrupt_ply_files_exit_2_naming_the_file_and_the_key() {
    let dir = scratch("ply_bad");
    let m = mesh();
    let good = ply_binary(&m, false, true);
    let s = write(
        &dir,
        "s.toml",
        &scene("kind = \"mesh\"\npath = \"bad.ply\"\nmaterial = \"grey\""),
    );
    let text = String::from_utf8(ply_ascii(&m, false)).unwrap();
    let last = text.trim_end().rfind('\n').unwrap();
    let out_of_range = format!("{}\n3 0 1 999\n", &text[..last]).into_bytes();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..good.len() - 3].to_vec(), "truncated"),
        ("header only", good[..good.len() / 8].to_vec(), ""),
        (
            "garbage",
            (0..4000u32).map(|i| (i * 7919 % 251) as u8).collect(),
            "not a PLY header",
        ),
        ("empty", Vec::new(), "not a PLY header"),
        ("index out of range", out_of_range, "refers to vertex 999"),
    ];
    for (what, bytes, says) in cases {
        std::fs::write(dir.join("bad.ply"), &bytes).unwrap();
        let o = try_render(&s, &dir.join("s.exr"), &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: exit 2; {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(
            err.contains("s.toml:") && err.contains("`object[0].path`: cannot load mesh: "),
            "{what}: the scene key that named the file: {err}"
        );
        assert!(err.contains("bad.ply"), "{what}: the file: {err}");
        assert!(err.contains(says), "{what}: {says:?} in {err}");
    }
}

#[test]
fn texture_coordinates_reach_the_mesh() {
    let (_, s) = shipped_ply_scene("ply_uvs");
    let loaded = illum_scene::load_file(&s).unwrap();
    let mesh = loaded
        .scene
        .world
        .primitives
        .iter()
        .find_map(|p| match &p.shape {
            illum_geometry::Shape::Mesh(m) => Some(m.clone()),
            _ => None,
        })
        .expect("a mesh");
    assert!(mesh.has_uvs());
    // Face `4 0 3 2 1` fans into (0, 3, 2) and (0, 2, 1); `texture_u texture_v` of those vertices.
    let uv = |u: f32, v: f32| illum_math::Vec2::new(u, v);
    assert_eq!(
        mesh.corner_uvs(0),
        Some([uv(0.0, 0.0), uv(0.0, 0.5), uv(0.5, 0.5)])
    );
    // The fifth triangle is the face `3 3 6 2` (the two quads gave four).
    assert_eq!(
        mesh.corner_uvs(4),
        Some([uv(0.0, 0.5), uv(0.5, 1.0), uv(0.5, 0.5)])
    );
}

/// A quad with texture coordinates rotated a quarter turn (so the planar mapping of a mesh
/// without them gives another picture), as OBJ `vt` and as PLY `u v`: the same image bits.
#[test]
fn a_textured_quad_renders_the_same_from_ply_and_obj() {
    let dir = scratch("ply_textured");
    image::RgbImage::from_fn(4, 4, |x, y| {
        image::Rgb([
            (60 * x + 20) as u8,
            (60 * y + 20) as u8,
            if x == y { 255 } else { 0 },
        ])
    })
    .save(dir.join("grid.png"))
    .unwrap();
    let p = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let t = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    let mut obj = String::new();
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
         property float z\nproperty float s\nproperty float t\nelement face 1\n\
         property list uchar int vertex_indices\nend_header\n",
    );
    for i in 0..4 {
        obj += &format!(
            "v {} {} {}\nvt {} {}\n",
            p[i][0], p[i][1], p[i][2], t[i][0], t[i][1]
        );
        ply += &format!(
            "{} {} {} {} {}\n",
            p[i][0], p[i][1], p[i][2], t[i][0], t[i][1]
        );
    }
    obj += "f 1/1 4/4 3/3 2/2\n";
    ply += "4 0 3 2 1\n";
    write(&dir, "q.obj", &obj);
    write(&dir, "q.ply", &ply);
    let mut images = Vec::new();
    for file in ["q.obj", "q.ply"] {
        let text = SceneText::new(32, 32)
            .orthographic_camera([0.0, 3.0, 0.001], [0.0; 3], 2.2)
            .point_light([0.0, 4.0, 0.0])
            .phong("tex", [0.2; 3], [0.8; 3], [0.0; 3], 1.0)
            .key("diffuse_texture", "grid.png")
            .table(format!(
                "[[object]]\nkind = \"mesh\"\npath = \"{file}\"\nmaterial = \"tex\""
            ));
        let s = write(&dir, &format!("{file}.toml"), &text.text());
        let out = dir.join(format!("{file}.exr"));
        render(&s, &out, &[]);
        images.push(read_exr(&out).2);
    }
    let colours: std::collections::BTreeSet<[u32; 3]> = bits(&images[0]).into_iter().collect();
    assert!(
        colours.len() > 8,
        "the texture shows ({} colours)",
        colours.len()
    );
    assert!(bits(&images[0]) == bits(&images[1]), "PLY u v = OBJ vt");
}
