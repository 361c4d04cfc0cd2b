//! Meshes, parametric surfaces and transforms through the scene format: what renders, what the
//! stats say, and bad OBJ/MTL input located at its file and line.

mod common;
use common::*;
use std::path::Path;

fn scene(object: &str) -> String {
    grey_object_scene([0.0, 1.5, 5.0], [0.0, 0.5, 0.0], object)
}

const CUBE_OBJ: &str = "mtllib cube.mtl\nv -0.5 0 -0.5\nv 0.5 0 -0.5\nv 0.5 1 -0.5\nv -0.5 1 -0.5\nv -0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 1 0.5\nv -0.5 1 0.5\nusemtl mirror\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n";
const CUBE_MTL: &str =
    "newmtl mirror\nKa 0.1 0.1 0.1\nKd 0.2 0.2 0.2\nKs 0.8 0.8 0.8\nNs 50\nillum 3\n";

fn stats(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn mtl_materials_map_onto_the_model_and_meshes_render() {
    let dir = scratch("mesh_mtl");
    write(&dir, "cube.obj", CUBE_OBJ);
    write(&dir, "cube.mtl", CUBE_MTL);
    let s = write(
        &dir,
        "s.toml",
        &scene("kind = \"mesh\"\npath = \"cube.obj\""),
    );
    let json = dir.join("s.json");
    render(&s, &dir.join("s.exr"), &["--stats", json.to_str().unwrap()]);
    let st = stats(&json);
    assert_eq!(
        st["bvh"]["mesh_triangles"], 12,
        "6 quads fanned into 12 triangles"
    );
    assert!(
        st["rays"]["reflection"].as_u64().unwrap() > 0,
        "MTL illum 3 → mirror reflection weighted by Ks"
    );
    assert_eq!(st["nonfinite_samples"], 0);
    // With an overriding material the mesh is no longer a mirror.
    let s = write(
        &dir,
        "o.toml",
        &scene("kind = \"mesh\"\npath = \"cube.obj\"\nmaterial = \"grey\""),
    );
    render(&s, &dir.join("o.exr"), &["--stats", json.to_str().unwrap()]);
    assert_eq!(
        stats(&json)["rays"]["reflection"],
        0,
        "the object's material overrides the MTL"
    );
}

#[test]
fn translating_a_mesh_equals_moving_its_vertices() {
    let dir = scratch("mesh_translate");
    write(&dir, "cube.obj", CUBE_OBJ);
    write(&dir, "cube.mtl", CUBE_MTL);
    let moved: String = CUBE_OBJ
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) => {
                let v: Vec<f32> = rest
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                format!("v {} {} {}\n", v[0] + 1.0, v[1] - 2.0, v[2] + 0.5)
            }
            None => format!("{l}\n"),
        })
        .collect();
    write(&dir, "moved.obj", &moved);
    let a = write(
        &dir,
        "a.toml",
        &scene("kind = \"mesh\"\npath = \"cube.obj\"\ntranslate = [1.0, -2.0, 0.5]"),
    );
    let b = write(
        &dir,
        "b.toml",
        &scene("kind = \"mesh\"\npath = \"moved.obj\""),
    );
    render(&a, &dir.join("a.exr"), &[]);
    render(&b, &dir.join("b.exr"), &[]);
    assert!(
        read_exr(&dir.join("a.exr")).2 == read_exr(&dir.join("b.exr")).2,
        "translate = exact vertex offsets"
    );
}

#[test]
fn parametric_kinds_and_the_teapot_render_finite_images() {
    let dir = scratch("parametric");
    for (i, obj) in [
        "kind = \"teapot\"\nmaterial = \"grey\"\ntessellation = 4\nrotate = [-90.0, 0.0, 0.0]\nscale = 0.3",
        "kind = \"torus\"\ncenter = [0.0, 0.5, 0.0]\nmajor_radius = 0.8\nminor_radius = 0.3\nmaterial = \"grey\"",
        "kind = \"parametric_sphere\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.7\nmaterial = \"grey\"\nexact = false\ntessellation = 6",
        "kind = \"bezier_patch\"\nmaterial = \"grey\"\ncontrol_points = [[0,0,0],[1,0,0],[2,0,0],[3,0,0],[0,1,0],[1,1,2],[2,1,2],[3,1,0],[0,2,0],[1,2,2],[2,2,2],[3,2,0],[0,3,0],[1,3,0],[2,3,0],[3,3,0]]\ntranslate = [-1.5, -1.0, -1.0]",
    ]
    .iter()
    .enumerate()
    {
        let s = write(&dir, &format!("p{i}.toml"), &scene(obj));
        let json = dir.join(format!("p{i}.json"));
        render(&s, &dir.join(format!("p{i}.exr")), &["--stats", json.to_str().unwrap()]);
        let st = stats(&json);
        assert_eq!(st["nonfinite_samples"], 0, "{obj}");
        assert!(st["bvh"]["grid_triangles"].as_u64().unwrap() > 0, "{obj}: tessellated into the BVH");
        let (_, _, px) = read_exr(&dir.join(format!("p{i}.exr")));
        assert!(px.iter().any(|p| p[0] > 0.05), "{obj}: something is visible");
    }
}

/// `(scene object, OBJ text, file the message must name with a line, words it must contain)`.
#[test]
fn bad_meshes_are_located_errors() {
    let dir = scratch("bad_meshes");
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "bad_index.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "bad_index.obj:4:",
            "7",
        ),
        (
            "nan.obj",
            "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
            "nan.obj:2:",
            "finite",
        ),
    ];
    for (file, obj, at, says) in cases {
        write(&dir, file, obj);
        let s = write(
            &dir,
            "s.toml",
            &scene(&format!(
                "kind = \"mesh\"\npath = \"{file}\"\nmaterial = \"grey\""
            )),
        );
        let o = try_render(&s, &dir.join("x.png"), &["--quiet"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: exit 2; {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        assert!(err.contains(at), "{file}: names {at}: {err}");
        assert!(err.contains(says), "{file}: says {says}: {err}");
        assert!(
            err.contains("s.toml:") && err.contains("object[0].path"),
            "{file}: names the scene key too: {err}"
        );
    }
    // A missing OBJ, and an OBJ without MTL and without a material.
    let s = write(
        &dir,
        "m.toml",
        &scene("kind = \"mesh\"\npath = \"nowhere.obj\"\nmaterial = \"grey\""),
    );
    let o = try_render(&s, &dir.join("x.png"), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("nowhere.obj") && stderr(&o).contains("m.toml:"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn duplicated_faces_are_dropped_with_a_counted_warning() {
    let dir = scratch("dup_faces");
    write(
        &dir,
        "dup.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 3\nf 1 2 3\n",
    );
    let s = write(
        &dir,
        "s.toml",
        &scene("kind = \"mesh\"\npath = \"dup.obj\"\nmaterial = \"grey\""),
    );
    let json = dir.join("s.json");
    let o = render(&s, &dir.join("s.png"), &["--stats", json.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("warning: 2 duplicate primitive(s) dropped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stats(&json)["bvh"]["duplicates_dropped"], 2);
}

#[test]
fn bad_parametric_and_transform_keys_are_located() {
    let dir = scratch("bad_parametric");
    let cases = [
        (
            "kind = \"torus\"\ncenter = [0,0,0]\nmajor_radius = 0.5\nminor_radius = 0.7\nmaterial = \"grey\"",
            "object[0].minor_radius",
            "smaller than major_radius",
        ),
        (
            "kind = \"teapot\"\nmaterial = \"grey\"\ntessellation = 1",
            "object[0].tessellation",
            "between 2 and 4096",
        ),
        (
            "kind = \"sphere\"\ncenter = [0,0,0]\nradius = 1.0\nmaterial = \"grey\"\nscale = [1.0, 2.0, 1.0]",
            "object[0].scale",
            "similarity",
        ),
        (
            "kind = \"teapot\"\nmaterial = \"grey\"\nscale = 0.0",
            "object[0].scale",
            "flattens",
        ),
        (
            "kind = \"bezier_patch\"\nmaterial = \"grey\"\ncontrol_points = [[0,0,0]]",
            "object[0].control_points",
            "16 control points",
        ),
        (
            "kind = \"teapot\"\nmaterial = \"grey\"\nrotate = { axis = [0,0,0], degrees = 30.0 }",
            "object[0].rotate.axis",
            "non-zero",
        ),
    ];
    for (i, (obj, key, says)) in cases.iter().enumerate() {
        let s = write(&dir, &format!("c{i}.toml"), &scene(obj));
        let o = try_render(&s, &dir.join("x.png"), &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{obj}: {err}");
        assert!(
            err.contains(&format!("c{i}.toml:")) && err.contains(key) && err.contains(says),
            "{obj}: want {key} / {says}: {err}"
        );
    }
}

/// A scene in `dir` with one mesh object from tests/data (and the object's `material`, when
/// given), loaded through the library: its warnings are what the commands print.
fn load_data_mesh(
    dir: &Path,
    obj: &str,
    material: Option<&str>,
) -> Result<illum_scene::LoadedScene, illum_scene::SceneError> {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");
    let object = match material {
        Some(m) => format!("kind = \"mesh\"\npath = \"{data}{obj}\"\nmaterial = \"{m}\""),
        None => format!("kind = \"mesh\"\npath = \"{data}{obj}\""),
    };
    let s = write(dir, "s.toml", &scene(&object));
    illum_scene::load_file(&s)
}

/// [`load_data_mesh`] in a scratch directory of its own, which must load.
fn loads(test: &str, obj: &str, material: Option<&str>) -> illum_scene::LoadedScene {
    load_data_mesh(&scratch(test), obj, material).unwrap_or_else(|e| panic!("{e}"))
}

fn data_file(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/").to_string() + name
}

#[test]
fn a_fan_that_repeats_vertices_or_corners_that_coincide_are_skipped_and_counted_once() {
    let loaded = loads("exporter_degenerate", "degenerate_fan.obj", None);
    assert_eq!(
        loaded.warnings,
        vec![format!(
            "{}:9: `f`: 3 triangle(s) without area skipped (a polygon repeating a vertex, or \
             corners that coincide or are collinear); the first comes from this face",
            data_file("degenerate_fan.obj")
        )]
    );
    let b = loaded.scene.world.accel.stats();
    assert_eq!(
        (b.mesh_triangles, b.mesh_degenerate_skipped),
        (2, 3),
        "the accelerator's count is the warning's"
    );
}

#[test]
fn names_and_comments_that_are_not_utf8_load_lossily() {
    let loaded = loads("exporter_latin1", "latin1.obj", None);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    // `usemtl` found the MTL's material through the same lossy name: its red `Kd`.
    let i = loaded
        .material_names
        .iter()
        .position(|n| n == "latin1.obj:rouge_\u{fffd}t\u{fffd}")
        .unwrap_or_else(|| panic!("{:?}", loaded.material_names));
    let w = &loaded.scene.world;
    assert_eq!(w.materials[i].diffuse, illum_math::Rgb::new(0.9, 0.1, 0.1));
    assert_eq!(w.primitives[0].material, i as u32, "every face in it");
    assert_eq!(w.materials.len(), i + 1, "no default material needed");
}

#[test]
fn ni_0_is_a_warning_and_ior_1() {
    let loaded = loads("exporter_ni0", "ni_zero.obj", None);
    assert_eq!(
        loaded.warnings,
        vec![format!(
            "{}:3: `Ni`: an index of refraction of 0 has no meaning: using 1 (no refraction)",
            data_file("ni_zero.mtl")
        )]
    );
    let m = loaded.scene.world.materials.last().unwrap();
    assert_eq!((m.ior, m.diffuse), (1.0, illum_math::Rgb::splat(0.5)));
}

#[test]
fn usemtl_without_a_name_is_a_warning_and_the_default_material() {
    let loaded = loads("exporter_usemtl", "usemtl_blank.obj", None);
    let usemtl = format!(
        "{}:8: `usemtl`: `usemtl` without a name: the faces that follow get the default material",
        data_file("usemtl_blank.obj")
    );
    assert!(loaded.warnings.contains(&usemtl), "{:?}", loaded.warnings);
    assert_eq!(
        loaded.material_names[1..],
        ["usemtl_blank.obj:glass", "usemtl_blank.obj:(default)"]
    );
    let grey = loaded.scene.world.materials.last().unwrap();
    assert_eq!(
        grey.diffuse,
        illum_math::Rgb::splat(0.8),
        "MTL's default Kd"
    );
}

#[test]
fn a_missing_mtl_is_a_warning_when_the_scene_gives_the_material() {
    let dir = scratch("missing_mtl");
    let loaded =
        load_data_mesh(&dir, "missing_mtl.obj", Some("grey")).unwrap_or_else(|e| panic!("{e}"));
    let looked = data_file("nowhere.mtl");
    let says = format!("`mtllib`: cannot read the MTL file `nowhere.mtl` (looked in {looked})",);
    let obj = data_file("missing_mtl.obj");
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let w = &loaded.warnings[0];
    assert!(
        w.starts_with(&format!("{obj}:1: {says}: "))
            && w.ends_with("(not needed: the object's `material` is used)"),
        "{w}"
    );
    assert_eq!(loaded.scene.world.primitives[0].material, 0, "grey");
    // Without the scene's material the MTL is needed: an error at the `mtllib` line.
    let e = load_data_mesh(&dir, "missing_mtl.obj", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("{obj}:1:1: {says}")) && e.contains("object[0].path"),
        "{e}"
    );
}

#[test]
fn an_obj_without_mtl_or_scene_material_gets_the_default_grey() {
    let loaded = loads("no_mtl", "no_mtl.obj", None);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(
        loaded.material_names.last().unwrap(),
        "no_mtl.obj:(default)"
    );
    let m = &loaded.scene.world.materials[loaded.scene.world.primitives[0].material as usize];
    assert_eq!(
        (m.ambient, m.diffuse, m.specular),
        (
            illum_math::Rgb::ZERO,
            illum_math::Rgb::splat(0.8),
            illum_math::Rgb::ZERO
        )
    );
}

#[test]
fn an_empty_obj_loads_with_a_warning() {
    let loaded = loads("empty_obj", "empty.obj", Some("grey"));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let w = &loaded.warnings[0];
    // `path = …` in `scene()`: the line after the object's kind.
    let line = scene("kind = \"mesh\"").lines().count() + 1;
    assert!(
        w.starts_with(&format!(
            "{}:{line}: `object[0].path`: ",
            Path::new(env!("CARGO_TARGET_TMPDIR"))
                .join("empty_obj/s.toml")
                .display()
        )) && w.ends_with("empty.obj has no faces: the object is empty"),
        "{w}"
    );
    assert_eq!(loaded.scene.world.accel.stats().mesh_triangles, 0);
    // Without a scene material too, and it renders (its primitive names a real material).
    let loaded = loads("empty_obj_mtl", "empty.obj", None);
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let s = Path::new(env!("CARGO_TARGET_TMPDIR")).join("empty_obj_mtl/s.toml");
    render(&s, &s.with_extension("png"), &[]);
}

/// No byte below 0x20 but the newline, no DEL, no invalid UTF-8: what a terminal cannot misread.
fn printable(s: &[u8]) -> bool {
    std::str::from_utf8(s).is_ok() && !s.iter().any(|&b| (b < 0x20 && b != b'\n') || b == 0x7f)
}

#[test]
fn binary_obj_and_scene_files_are_quoted_with_escapes() {
    let dir = scratch("binary_files");
    let obj = data_file("binary.obj");
    let s = write(
        &dir,
        "s.toml",
        &scene(&format!(
            "kind = \"mesh\"\npath = \"{obj}\"\nmaterial = \"grey\""
        )),
    );
    let o = run(&["check", s.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(printable(&o.stderr), "{:?}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(&format!("{obj}:2:5: `v`:"))
            && err.contains("2 | v 1 \\x00\\x1b[2J\\xff\\xfe 0"),
        "{err}"
    );
    // A scene that is not UTF-8, and one whose valid UTF-8 holds a terminal escape.
    let mut bytes = scene("kind = \"sphere\"").into_bytes();
    bytes.extend_from_slice(b"name = \"\xff\x1b]0;pwned\x07\"\n");
    std::fs::write(dir.join("b.toml"), &bytes).unwrap();
    let o = run(&["check", dir.join("b.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(printable(&o.stderr), "{:?}", stderr(&o));
    assert!(
        stderr(&o).contains("name = \"\\xff\\x1b]0;pwned\\x07\""),
        "{}",
        stderr(&o)
    );
    let text = scene("kind = \"sphere\"\nnamé\u{1b}[31m = 1");
    let c = write(&dir, "c.toml", &text);
    let o = run(&["check", c.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(printable(&o.stderr), "{:?}", stderr(&o));
    assert!(stderr(&o).contains("namé\\x1b[31m"), "{}", stderr(&o));
}

#[test]
fn a_transform_that_collapses_triangles_adds_one_warning_at_its_key() {
    let dir = scratch("collapsing_transform");
    let data = data_file("degenerate_fan.obj");
    // At x = 1e9 the f32 spacing is 64: the unit quad's corners x = 0 and x = 1 land on one
    // value, so the fan's two good triangles lose their area too.
    let object = format!("kind = \"mesh\"\npath = \"{data}\"\ntranslate = [1e9, 0.0, 0.0]");
    let s = write(&dir, "s.toml", &scene(&object));
    let loaded = illum_scene::load_file(&s).unwrap_or_else(|e| panic!("{e}"));
    let b = loaded.scene.world.accel.stats();
    assert_eq!((b.mesh_triangles, b.mesh_degenerate_skipped), (0, 5));
    assert_eq!(loaded.warnings.len(), 2, "{:?}", loaded.warnings);
    let line = loaded.warnings[1].as_str();
    assert!(
        line.contains("`object[0].translate`")
            && line.contains("2 more triangle(s) have no area after the transform"),
        "{line}"
    );
}

#[test]
fn the_commands_print_each_skipped_triangle_warning_once() {
    let dir = scratch("fan_warning_once");
    let object = format!(
        "kind = \"mesh\"\npath = \"{}\"",
        data_file("degenerate_fan.obj")
    );
    let s = write(&dir, "s.toml", &scene(&object));
    let out = dir.join("fan.png");
    let o = try_render(&s, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("without area").count(), 1, "{err}");
    assert!(!err.contains("zero-area"), "{err}");
    let o = run(&["check", s.to_str().unwrap()]);
    let listed = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(listed.matches("without area").count(), 1, "{listed}");
}
