//! `illum compare` and `illum study` through the real binary, on small generated scenes.

mod common;
use common::*;
use std::path::Path;

/// The mirror-and-glass scene of `scenes/mirror-glass.toml` at a small size.
fn mirror_glass(width: u32, height: u32) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/mirror-glass.toml"
    ))
    .unwrap();
    text.replace("width = 640", &format!("width = {width}"))
        .replace("height = 360", &format!("height = {height}"))
}

/// Diffuse and glossy only: nothing reflects or transmits.
fn diffuse() -> String {
    SceneText::new(40, 30)
        .camera([0.0, 1.0, 4.0], [0.0, 0.5, 0.0])
        .point_light([2.0, 4.0, 3.0])
        .key("ambient", [0.1; 3])
        .phong("m", [0.3, 0.2, 0.1], [0.6, 0.3, 0.2], [0.5; 3], 20.0)
        .sphere([0.0, 0.6, 0.0], 0.6, "m")
        .plane([0.0, 1.0, 0.0], 0.0, "m")
        .text()
}

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        // Labels and values hold no commas or quotes, so a plain split reads them.
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        Csv { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }
    fn get(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }
    fn num(&self, row: usize, name: &str) -> f64 {
        let v = self.get(row, name);
        if v == "inf" {
            f64::INFINITY
        } else {
            v.parse().unwrap_or_else(|_| panic!("{name} = {v:?}"))
        }
    }
    fn row_of(&self, label: &str) -> usize {
        let c = self.col("label");
        self.rows
            .iter()
            .position(|r| r[c] == label)
            .unwrap_or_else(|| panic!("no row {label}"))
    }
}

/// `illum ARGS…`, which must succeed.
fn succeeds(args: &[&str]) {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

/// `illum ARGS…`, which must fail as bad input (exit 2); its stderr.
fn bad_input(args: &[&str]) -> String {
    let o = run(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    stderr(&o)
}

/// `illum study SCENE -o OUT --repeat 1 --quiet EXTRA…`, which must succeed; its `study.csv`.
fn study(scene: &Path, out: &Path, extra: &[&str]) -> Csv {
    let (scene, dir) = (scene.to_str().unwrap(), out.to_str().unwrap());
    succeeds(&[&["study", scene, "-o", dir, "--repeat", "1", "-q"], extra].concat());
    Csv::read(&out.join("study.csv"))
}

/// `illum compare SCENE -o OUT --quiet EXTRA…`, which must succeed; its `compare.json`.
fn compare(scene: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let (scene, dir) = (scene.to_str().unwrap(), out.to_str().unwrap());
    succeeds(&[&["compare", scene, "-o", dir, "-q"], extra].concat());
    serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap()
}

#[test]
fn study_quick_writes_an_ordered_csv_with_a_zero_error_reference() {
    let dir = scratch("study_quick");
    let scene = write(&dir, "scene.toml", &mirror_glass(48, 32));
    let out = dir.join("out");
    let csv = study(
        &scene,
        &out,
        &["--quick", "--threads", "2", "--reference", "ladder"],
    );
    for knob in ["integrator", "max_depth", "min_weight", "spp"] {
        csv.col(knob);
    }
    for col in [
        "seconds",
        "rays_camera",
        "rays_shadow",
        "rays_reflection",
        "rays_refraction",
        "rmse",
        "relmse",
        "psnr",
        "flip",
    ] {
        csv.col(col);
    }
    // The quick ladder, in the documented order; the local row has the depth it renders
    // with (none: 0).
    let expect = [
        ("integrator", "local", "0", "1"),
        ("max_depth", "whitted", "0", "1"),
        ("max_depth", "whitted", "1", "1"),
        ("max_depth", "whitted", "2", "1"),
        ("min_weight", "whitted", "2", "1"),
        ("spp", "whitted", "2", "4"),
    ];
    assert_eq!(csv.rows.len(), expect.len());
    for (i, (sweep, integrator, depth, spp)) in expect.iter().enumerate() {
        assert_eq!(csv.get(i, "index"), i.to_string());
        assert_eq!(csv.get(i, "sweep"), *sweep, "row {i}");
        assert_eq!(csv.get(i, "integrator"), *integrator, "row {i}");
        assert_eq!(csv.get(i, "max_depth"), *depth, "row {i}");
        assert_eq!(csv.get(i, "spp"), *spp, "row {i}");
    }
    assert!((csv.num(4, "min_weight") - 1.0 / 255.0).abs() < 1e-9);
    assert_eq!(csv.num(3, "min_weight"), 0.0);
    assert_eq!(csv.num(0, "min_weight"), 0.0);
    assert_eq!(csv.num(0, "deepest_level"), 0.0);
    // The reference is the last row (the most accurate setting) and only it.
    for i in 0..csv.rows.len() {
        assert_eq!(csv.get(i, "reference"), (i == 5).to_string(), "row {i}");
    }
    assert_eq!(csv.num(5, "rmse"), 0.0);
    assert_eq!(csv.num(5, "relmse"), 0.0);
    assert_eq!(csv.get(5, "psnr"), "inf");
    assert_eq!(csv.num(5, "flip"), 0.0);
    // Every other row differs from a 4-spp reference, and depth helps on this scene.
    for i in 0..5 {
        assert!(csv.num(i, "rmse") > 0.0, "row {i}");
        assert!(csv.num(i, "psnr").is_finite(), "row {i}");
    }
    assert!(csv.num(1, "rmse") > csv.num(2, "rmse"));
    assert!(csv.num(2, "rmse") > csv.num(3, "rmse"));
    // Local and depth 0 are the same image: the local integrator is Whitted without
    // secondary rays.
    assert_eq!(csv.get(0, "rmse"), csv.get(1, "rmse"));
    assert_eq!(csv.num(0, "rays_reflection"), 0.0);
    assert_eq!(csv.num(5, "rays_camera"), 48.0 * 32.0 * 4.0);
    // The reference row is on the Pareto front (nothing has less error).
    assert_eq!(csv.get(5, "pareto"), "true");

    // The other files.
    let svg = std::fs::read_to_string(out.join("study.svg")).unwrap();
    assert!(svg.trim_start().starts_with("<svg"), "{}", &svg[..60]);
    let png = read_png(&out.join("study.png"));
    assert_eq!(png.dimensions(), (1000, 640));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("data:image/png;base64,"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(out.join("reference.exr").is_file());
    let (w, h, _) = read_exr(&out.join("reference.exr"));
    assert_eq!((w, h), (48, 32));
}

#[test]
fn study_against_a_given_reference_and_bad_references() {
    let dir = scratch("study_reference");
    let scene = write(&dir, "scene.toml", &mirror_glass(32, 24));
    let reference = dir.join("ref.exr");
    render(
        &scene,
        &reference,
        &[
            "--integrator",
            "whitted",
            "--max-depth",
            "2",
            "--min-weight",
            "0",
        ],
    );
    let out = dir.join("out");
    let csv = study(
        &scene,
        &out,
        &["--quick", "--reference", reference.to_str().unwrap()],
    );
    // No ladder row is the reference; the row equal to the given image has zero error.
    assert!((0..csv.rows.len()).all(|i| csv.get(i, "reference") == "false"));
    let same = csv.row_of("whitted d2 w0 1spp");
    assert_eq!(csv.num(same, "rmse"), 0.0);
    assert_eq!(csv.get(same, "psnr"), "inf");
    assert!(csv.num(csv.row_of("whitted d2 w0 4spp"), "rmse") > 0.0);
    assert!(!out.join("reference.exr").exists());

    // A reference of another size, a missing one, a PNG: bad input, exit 2, before rendering.
    let small = dir.join("small.exr");
    render(&scene, &small, &["--width", "8", "--height", "8"]);
    for bad in [small, dir.join("missing.exr"), dir.join("scene.toml")] {
        let bad = bad.to_str().unwrap();
        let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
        let e = bad_input(&[
            "study",
            scene,
            "-o",
            out,
            "--quick",
            "-q",
            "--reference",
            bad,
        ]);
        assert!(e.contains(bad), "{e}");
    }
}

/// The expected shape on a Whitted scene: error falls with depth until the longest
/// specular chain that matters, then stays; adaptive depth control reaches the full-depth error
/// with fewer rays (times are not asserted: they belong in benchmarks).
#[test]
fn study_shape_on_the_mirror_glass_scene() {
    let dir = scratch("study_shape");
    let scene = write(&dir, "scene.toml", &mirror_glass(64, 36));
    let csv = study(&scene, &dir.join("out"), &["--reference", "ladder"]);
    assert_eq!(csv.rows.len(), 21, "8 + 13 rows (the ladder's docs)");
    let depth = |d: u32| csv.num(csv.row_of(&format!("whitted d{d} w0 1spp")), "rmse");
    // Falls while specular chains are cut: d0 → d1 (mirror, glass surface), d1 → d2 (through
    // the glass), d2 → d3 (the mirror seen in the glass and vice versa). The errors are against
    // a 64-spp reference, so every 1-spp row keeps the same aliasing floor.
    for d in 0..3 {
        assert!(
            depth(d + 1) < 0.995 * depth(d),
            "d{d} {} → {}",
            depth(d),
            depth(d + 1)
        );
    }
    assert!(depth(1) < 0.9 * depth(0) && depth(2) < 0.9 * depth(1));
    // Never rises by more than noise, and is flat beyond depth 5.
    for d in 0..8 {
        assert!(depth(d + 1) <= depth(d) * 1.001, "d{d}");
    }
    for d in 5..=8 {
        assert!((depth(d) - depth(8)).abs() <= 0.002 * depth(8), "d{d}");
    }
    // Adaptive depth control at POV-Ray's 1/255: the same error, fewer rays.
    let full = csv.row_of("whitted d8 w0 1spp");
    let adc = csv.row_of("whitted d8 w1/255 1spp");
    assert!((csv.num(adc, "rmse") - csv.num(full, "rmse")).abs() <= 0.002 * csv.num(full, "rmse"));
    assert!(csv.num(adc, "rays_total") < 0.9 * csv.num(full, "rays_total"));
    assert!(csv.num(adc, "rays_saved_by_adc") > 0.0);
    // More samples, less error, down to the reference.
    let spp = |n: u32| csv.num(csv.row_of(&format!("whitted d8 w0 {n}spp")), "rmse");
    assert!(spp(4) < csv.num(full, "rmse") && spp(16) < spp(4));
    assert_eq!(spp(64), 0.0);
    // Adaptive anti-aliasing: a stricter threshold never costs fewer samples, and even the
    // loosest beats one sample per pixel (it refines exactly the edges).
    let aa = |t: &str| csv.row_of(&format!("whitted d8 w0 aa{t}"));
    assert!(
        csv.num(aa("0.2"), "rmse") < csv.num(full, "rmse"),
        "adaptive AA lowers the error"
    );
    assert!(csv.num(aa("0.02"), "rmse") <= csv.num(aa("0.2"), "rmse") * 1.001);
    assert!(csv.num(aa("0.02"), "rays_camera") >= csv.num(aa("0.2"), "rays_camera"));
}

#[test]
fn compare_writes_every_output_with_consistent_numbers() {
    let dir = scratch("compare_mirror_glass");
    let (w, h) = (60u32, 34u32);
    let scene = write(&dir, "scene.toml", &mirror_glass(w, h));
    let out = dir.join("out");
    let json = compare(&scene, &out, &["--threads", "2"]);
    for f in [
        "local_phong.exr",
        "local_phong.png",
        "local_blinn.exr",
        "local_blinn.png",
        "whitted.exr",
        "whitted.png",
        "side_by_side.png",
        "compare.json",
        "compare.md",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let sbs = read_png(&out.join("side_by_side.png"));
    assert_eq!(sbs.width(), 3 * w + 2 * 6);
    assert!(sbs.height() > h);
    let renders = json["renders"].as_array().unwrap();
    let names: Vec<&str> = renders
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["local_phong", "local_blinn", "whitted"]);
    let whitted = &renders[2];
    assert_eq!(whitted["error_vs_whitted"]["rmse"], 0.0);
    assert_eq!(whitted["error_vs_whitted"]["psnr"], "inf");
    assert!(whitted["rays"]["reflection"].as_u64().unwrap() > 0);
    assert!(whitted["rays"]["refraction"].as_u64().unwrap() > 0);
    assert_eq!(renders[0]["rays"]["reflection"], 0);
    assert_eq!(renders[0]["model"], "phong");
    assert_eq!(renders[1]["model"], "blinn");

    // RMSE and relMSE recomputed here in f64 from the EXR files agree with the JSON.
    let (_, _, local) = read_exr(&out.join("local_phong.exr"));
    let (_, _, reference) = read_exr(&out.join("whitted.exr"));
    let (mut se, mut rel) = (0.0f64, 0.0f64);
    for (a, b) in local.iter().zip(&reference) {
        for c in 0..3 {
            let (v, r) = (f64::from(a[c]), f64::from(b[c]));
            se += (v - r).powi(2);
            rel += (v - r).powi(2) / (r + 0.01).powi(2);
        }
    }
    let n = 3.0 * local.len() as f64;
    let e = &renders[0]["error_vs_whitted"];
    assert!(((se / n).sqrt() - e["rmse"].as_f64().unwrap()).abs() < 1e-9);
    assert!((rel / n - e["relmse"].as_f64().unwrap()).abs() < 1e-9);
    assert!(e["flip"].as_f64().unwrap() > 0.0 && e["psnr"].as_f64().unwrap() > 0.0);

    // The split: every effect is planned and changes pixels; the changed share counted here
    // from the EXRs (largest channel above 1/255) matches.
    let g = &json["global_adds"];
    for effect in ["reflection", "refraction", "transmitted_shadow"] {
        assert_eq!(g["planned"][effect], true, "{effect}");
        assert!(g["by_effect"][effect].as_f64().unwrap() > 0.0, "{effect}");
    }
    let changed = local
        .iter()
        .zip(&reference)
        .filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1.0 / 255.0))
        .count() as f64
        / local.len() as f64;
    assert!((g["changed_share_vs_local"].as_f64().unwrap() - changed).abs() < 1e-12);
    // Reflection covers the mirror and the glass, refraction only the glass.
    assert!(g["by_effect"]["reflection"].as_f64() > g["by_effect"]["refraction"].as_f64());
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("| local phong |") && md.contains("reflection alone"));
    assert!(
        md.ends_with(").\n") && !md.ends_with("\n\n"),
        "one final newline"
    );
}

#[test]
fn compare_of_a_scene_without_global_effects_changes_nothing() {
    let dir = scratch("compare_diffuse");
    let scene = write(&dir, "scene.toml", &diffuse());
    let json = compare(&scene, &dir.join("out"), &[]);
    // The local Phong render is the Whitted render bit for bit.
    let phong = &json["renders"][0]["error_vs_whitted"];
    assert_eq!(phong["rmse"], 0.0);
    assert_eq!(phong["psnr"], "inf");
    assert_eq!(phong["flip"], 0.0);
    // Blinn differs (another highlight), Phong is the scene's model.
    assert!(
        json["renders"][1]["error_vs_whitted"]["rmse"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let g = &json["global_adds"];
    assert_eq!(g["changed_share_vs_local"], 0.0);
    assert_eq!(g["changed_share_vs_base"], 0.0);
    for effect in ["reflection", "refraction", "transmitted_shadow"] {
        assert_eq!(g["planned"][effect], false, "{effect}");
        assert_eq!(g["by_effect"][effect], 0.0, "{effect}");
    }
}

#[test]
fn compare_and_study_reject_bad_output_and_scenes() {
    let dir = scratch("compare_bad");
    let scene = write(&dir, "scene.toml", &diffuse());
    let file = write(&dir, "afile", "x");
    let (scene, file) = (scene.to_str().unwrap(), file.to_str().unwrap());
    let missing = dir.join("missing.toml");
    let out = dir.join("o");
    let (missing, out) = (missing.to_str().unwrap(), out.to_str().unwrap());
    for cmd in ["compare", "study"] {
        let e = bad_input(&[cmd, scene, "-o", file, "-q"]);
        assert!(e.contains("not a directory"), "{e}");
        bad_input(&[cmd, missing, "-o", out, "-q"]);
    }
    bad_input(&["study", scene, "-o", out, "--repeat", "0"]);
}

/// Scenes with parametric surfaces get the tessellation sweep: the grid as the surface, then
/// exact Newton refinement, coarse to fine; exact hits beat the coarse grid.
#[test]
fn study_sweeps_tessellation_for_parametric_scenes() {
    let dir = scratch("study_tessellation");
    let scene = write(
        &dir,
        "torus.toml",
        &SceneText::new(40, 30)
            .camera([0.0, 2.0, 4.0], [0.0; 3])
            .key("fov_y", 40.0)
            .directional_light([-0.3, -1.0, -0.4])
            .key("ambient", [0.1; 3])
            .phong("m", [0.2; 3], [0.7, 0.5, 0.2], [0.6; 3], 40.0)
            .table(
                "[[object]]\nkind = \"torus\"\ncenter = [0.0, 0.0, 0.0]\nmajor_radius = 1.0\n\
                 minor_radius = 0.4\nmaterial = \"m\"",
            )
            .text(),
    );
    let csv = study(&scene, &dir.join("out"), &["--max-depth", "1"]);
    let err = |label: &str| csv.num(csv.row_of(label), "rmse");
    for n in [4, 8, 16, 32] {
        csv.row_of(&format!("whitted d1 w0 1spp tess{n} grid"));
        csv.row_of(&format!("whitted d1 w0 1spp tess{n} exact"));
    }
    assert!(
        err("whitted d1 w0 1spp tess4 exact") < err("whitted d1 w0 1spp tess4 grid"),
        "exact refinement beats a 4-cell grid"
    );
    assert!(
        err("whitted d1 w0 1spp tess32 grid") < err("whitted d1 w0 1spp tess4 grid"),
        "a finer grid is closer"
    );
}

/// With light bouncing between diffuse surfaces (the mirror-glass scene's floor and spheres),
/// the study measures against the path tracer unless told otherwise: no ladder row is the
/// reference, and the path tracer's own spp ladder is written beside the study.
#[test]
fn diffuse_interreflection_makes_the_path_tracer_the_default_reference() {
    let dir = scratch("study_default_path_reference");
    let scene = write(&dir, "scene.toml", &mirror_glass(32, 24));
    let out = dir.join("out");
    let csv = study(&scene, &out, &["--quick", "--reference-spp", "16"]);
    let refs = (0..csv.rows.len())
        .filter(|&i| csv.get(i, "reference") == "true")
        .count();
    assert_eq!(refs, 0, "a path-traced reference is no ladder row");
    assert!(
        out.join("path_ladder.csv").is_file(),
        "the path tracer's own ladder"
    );
    let ladder = study(
        &scene,
        &dir.join("ladder"),
        &["--quick", "--reference", "ladder"],
    );
    let refs = (0..ladder.rows.len())
        .filter(|&i| ladder.get(i, "reference") == "true")
        .count();
    assert_eq!(
        refs, 1,
        "--reference ladder keeps the ladder's most accurate row"
    );
}
