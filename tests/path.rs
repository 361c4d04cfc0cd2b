//! The path tracer against closed forms through the real binary: its first bounce is the local
//! model, the white furnace, energy conservation of the physical BRDF, the interreflection
//! series inside a closed sphere, determinism across threads and tiles, sample slices that
//! merge to the full render, and located errors for its new inputs.

mod common;
use common::*;

/// A floor and two spheres, diffuse and specular, a point light with attenuation and a
/// directional light, no ambient light (La = 0), nothing transmissive.
fn local_scene(model: &str) -> String {
    SceneText::new(48, 32)
        .key("model", model)
        .key("background", [0.0; 3])
        .camera([0.0, 2.0, 6.0], [0.0, 0.7, 0.0])
        .key("fov_y", 40.0)
        .point_light([-3.0, 5.0, 4.0])
        .key("ambient", [0.0; 3])
        .key("diffuse", [1.0, 0.9, 0.8])
        .key("specular", [1.0; 3])
        .key("attenuation", [1.0, 0.05, 0.01])
        .directional_light([0.5, -1.0, -0.3])
        .key("ambient", [0.0; 3])
        .key("diffuse", [0.3, 0.35, 0.4])
        .key("specular", [0.4; 3])
        .phong("floor", [0.3; 3], [0.7; 3], [0.1; 3], 4.0)
        .line("checker = { color_a = [0.9, 0.9, 0.9], color_b = [0.3, 0.3, 0.35], size = 1.0 }")
        .phong("red", [0.8, 0.1, 0.1], [0.8, 0.1, 0.1], [0.6; 3], 20.0)
        .phong("metal", [0.2; 3], [0.2, 0.2, 0.3], [0.9; 3], 120.0)
        .plane([0.0, 1.0, 0.0], 0.0, "floor")
        .sphere([-0.8, 0.7, 0.0], 0.7, "red")
        .sphere([0.9, 0.6, 0.5], 0.6, "metal")
        .text()
}

#[test]
fn path_at_depth_zero_is_the_local_model() {
    let dir = scratch("path_local");
    for model in ["phong", "blinn"] {
        let scene = write(&dir, &format!("{model}.toml"), &local_scene(model));
        let (_, _, local, _) =
            render_exr_stats(&dir, &scene, &format!("{model}_local"), &["--spp", "4"]);
        let (_, _, path, stats) = render_exr_stats(
            &dir,
            &scene,
            &format!("{model}_path"),
            &["--spp", "4", "--integrator", "path", "--max-depth", "0"],
        );
        let mut lit = 0;
        for (i, (l, p)) in local.iter().zip(&path).enumerate() {
            for c in 0..3 {
                let rel = (l[c] - p[c]).abs() / l[c].abs().max(1e-6);
                assert!(
                    rel <= 1e-5,
                    "{model}: pixel {i} channel {c}: local {} path {}",
                    l[c],
                    p[c]
                );
            }
            lit += usize::from(l[0] > 0.05);
        }
        assert!(lit > 500, "{model}: {lit} lit pixels");
        assert_eq!(stats["rays"]["reflection"], 0, "no bounce at max_depth = 0");
        // Every path ends at the cap with its direct light: no ray was cut to black.
        assert_eq!(stats["samples_cut_by_max_depth"], 0, "{model}");
    }
}

fn furnace_scene(material: &str) -> String {
    SceneText::new(24, 24)
        .key("integrator", "path")
        .key("max_depth", 8)
        .key("background", [1.0; 3])
        .camera([0.0, 0.0, 4.0], [0.0; 3])
        .key("fov_y", 35.0)
        .table(format!("[materials.ball]\n{material}"))
        .sphere([0.0; 3], 1.0, "ball")
        .text()
}

/// kd = 0.5 under a white sky, no lights: 0.5 wherever the sphere is (each cosine-weighted
/// path weighs kd and escapes), the sky elsewhere.
#[test]
fn white_furnace_renders_kd_times_the_background() {
    let dir = scratch("path_furnace");
    let scene = write(
        &dir,
        "furnace.toml",
        &furnace_scene(
            "ambient = [0.0, 0.0, 0.0]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.0, 0.0, 0.0]\nshininess = 1.0",
        ),
    );
    let (_, _, px, _) = render_exr_stats(&dir, &scene, "one", &[]);
    let on_sphere = px.iter().filter(|p| (p[0] - 0.5).abs() < 1e-6).count();
    assert!(on_sphere > 100, "{on_sphere} sphere pixels");
    assert!(
        px.iter().all(|p| (p[0] - 0.5).abs() < 1e-6 || p[0] == 1.0),
        "0.5 or the sky"
    );
    // With anti-aliasing an edge pixel mixes the two, never leaving [0.5, 1].
    let (_, _, aa, _) = render_exr_stats(&dir, &scene, "aa", &["--spp", "9"]);
    assert!(
        aa.iter()
            .all(|p| p.iter().all(|&c| (0.5 - 1e-6..=1.0 + 1e-6).contains(&c)))
    );
}

/// The depth cap keeps each vertex's direct light from the environment, as it keeps the point
/// lights': the white furnace gives kd·background at every `max_depth`, 0 included (there the
/// first hit's one sampled direction is its direct-light sample of the sky; Mitsuba's
/// `max_depth = 2`, direct light only, renders the same).
#[test]
fn the_white_furnace_holds_at_every_depth_cap() {
    let dir = scratch("path_furnace_depths");
    let scene = write(
        &dir,
        "furnace.toml",
        &furnace_scene(
            "ambient = [0.0, 0.0, 0.0]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.0, 0.0, 0.0]\nshininess = 1.0",
        ),
    );
    for depth in ["0", "1", "3"] {
        let (_, _, px, _) =
            render_exr_stats(&dir, &scene, &format!("d{depth}"), &["--max-depth", depth]);
        let on_sphere = px.iter().filter(|p| (p[0] - 0.5).abs() < 1e-6).count();
        assert!(
            on_sphere > 100,
            "max_depth {depth}: {on_sphere} sphere pixels"
        );
        assert!(
            px.iter().all(|p| (p[0] - 0.5).abs() < 1e-6 || p[0] == 1.0),
            "max_depth {depth}: 0.5 or the sky"
        );
    }
}

/// Lambert + modified Phong with kd + ks = 1 reflects at most what arrives: across eight
/// seeds no pixel's mean exceeds the background by three standard errors.
#[test]
fn physical_brdf_with_kd_plus_ks_one_never_exceeds_the_background() {
    let dir = scratch("path_physical");
    let scene = write(
        &dir,
        "physical.toml",
        &furnace_scene(
            "ambient = [0.0, 0.0, 0.0]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.5, 0.5, 0.5]\nshininess = 10.0\nbrdf = \"physical\"",
        ),
    );
    let runs: Vec<Vec<[f32; 3]>> = (0..8)
        .map(|seed| {
            let s = seed.to_string();
            render_exr_stats(
                &dir,
                &scene,
                &format!("s{seed}"),
                &["--spp", "16", "--seed", &s],
            )
            .2
        })
        .collect();
    let mut darker = 0;
    for i in 0..runs[0].len() {
        let v: Vec<f64> = runs.iter().map(|r| f64::from(r[i][1])).collect();
        let mean = v.iter().sum::<f64>() / 8.0;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / 7.0;
        let se = (var / 8.0).sqrt();
        assert!(mean <= 1.0 + 3.0 * se + 1e-6, "pixel {i}: {mean} ± {se}");
        darker += usize::from(mean < 0.95);
    }
    assert!(
        darker > 100,
        "the sphere is visible: {darker} pixels below the sky"
    );
}

/// Camera inside a closed Lambertian sphere (radius 2, reflectance ρ), a point light of
/// Ld = 1 with 1/d² falloff at its centre: direct ρ·Ld/R² = ρ/4 at every wall point, total
/// (ρ/4)/(1 − ρ) with all the interreflections.
#[test]
fn closed_sphere_sums_the_interreflection_series() {
    let dir = scratch("path_sphere");
    for rho in [0.5f64, 0.8] {
        let scene = write(
            &dir,
            &format!("sphere{rho}.toml"),
            &format!(
                r#"
[render]
width = 24
height = 24
integrator = "path"
max_depth = 200
background = [0.0, 0.0, 0.0]

[camera]
eye = [0.3, 0.2, 0.0]
look_at = [2.0, 0.1, 0.5]
fov_y = 60.0

[[light]]
kind = "point"
position = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
diffuse = [1.0, 1.0, 1.0]
specular = [1.0, 1.0, 1.0]
attenuation = [0.0, 0.0, 1.0]

[materials.wall]
ambient = [0.0, 0.0, 0.0]
diffuse = [{rho}, {rho}, {rho}]
specular = [0.0, 0.0, 0.0]
shininess = 1.0

[[object]]
kind = "sphere"
center = [0.0, 0.0, 0.0]
radius = 2.0
material = "wall"
"#
            ),
        );
        let direct = rho / 4.0;
        let (_, _, d0, _) =
            render_exr_stats(&dir, &scene, &format!("direct{rho}"), &["--max-depth", "0"]);
        for p in &d0 {
            assert!(
                (f64::from(p[0]) - direct).abs() < 1e-5 * direct,
                "direct {}",
                p[0]
            );
        }
        let (_, _, px, _) = render_exr_stats(&dir, &scene, &format!("all{rho}"), &["--spp", "64"]);
        let mean = px.iter().map(|p| f64::from(p[0])).sum::<f64>() / px.len() as f64;
        let want = direct / (1.0 - rho);
        assert!(
            (mean - want).abs() < 0.01 * want,
            "ρ = {rho}: image mean {mean}, closed form {want}"
        );
    }
}

#[test]
fn path_renders_are_bit_identical_across_threads_and_tiles() {
    let dir = scratch("path_determinism");
    let mut text = local_scene("phong");
    text = text.replace(
        "background = [0.0, 0.0, 0.0]",
        "background = [0.2, 0.3, 0.5]\nintegrator = \"path\"\nspp = 4",
    );
    let scene = write(&dir, "scene.toml", &text);
    let (_, _, one, _) = render_exr_stats(&dir, &scene, "t1", &["--threads", "1"]);
    let (_, _, two, _) = render_exr_stats(&dir, &scene, "t2", &["--threads", "2"]);
    assert_eq!(bits(&one), bits(&two), "1 and 2 threads");
    let tiles: Vec<String> = (0..3)
        .map(|i| {
            let out = dir.join(format!("tile{i}.exr"));
            render(&scene, &out, &["--tile", &format!("{i}/3")]);
            out.to_str().unwrap().to_string()
        })
        .collect();
    let merged = dir.join("merged.exr");
    let mut args = vec!["merge"];
    args.extend(tiles.iter().map(String::as_str));
    args.extend(["-o", merged.to_str().unwrap()]);
    assert!(run(&args).status.success());
    assert_eq!(bits(&read_exr(&merged).2), bits(&one), "tiles merged");
}

#[test]
fn sample_slices_merge_to_the_full_render() {
    let dir = scratch("path_slices");
    let mut text = local_scene("blinn");
    text = text.replace(
        "background = [0.0, 0.0, 0.0]",
        "background = [0.2, 0.3, 0.5]\nintegrator = \"path\"\nspp = 8",
    );
    let scene = write(&dir, "scene.toml", &text);
    let full = dir.join("full.exr");
    render(&scene, &full, &[]);
    let slice = |name: &str, range: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["--spp-range", range];
        args.extend_from_slice(extra);
        render(&scene, &out, &args);
        out.to_str().unwrap().to_string()
    };
    // 0..3 as one frame, 3..8 as two tiles: merge assembles each slice, then adds them.
    let a = slice("a.exr", "0..3", &[]);
    let b0 = slice("b0.exr", "3..8", &["--tile", "0/2"]);
    let b1 = slice("b1.exr", "3..8", &["--tile", "1/2"]);
    let merged = dir.join("merged.exr");
    let o = run(&["merge", &a, &b0, &b1, "-o", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (want, got) = (read_exr(&full).2, read_exr(&merged).2);
    for (i, (w, g)) in want.iter().zip(&got).enumerate() {
        for c in 0..3 {
            assert!(
                (w[c] - g[c]).abs() <= 2e-6 * w[c].abs().max(1e-3),
                "pixel {i}: {} vs {}",
                w[c],
                g[c]
            );
        }
    }
    let header = std::fs::read(&merged).unwrap();
    let has = |needle: &[u8]| header.windows(needle.len()).any(|w| w == needle);
    assert!(
        !has(b"illum:spp_range"),
        "the merged image holds all samples"
    );
    assert!(has(b"illum:samples"));
    assert!(
        std::fs::read(&a).unwrap().windows(4).any(|w| w == b"0..3"),
        "a slice records its range"
    );
    // Overlapping or missing samples are refused.
    let c = slice("c.exr", "2..8", &[]);
    for (tiles, what) in [(vec![&a, &c], "overlap"), (vec![&a], "")] {
        let out = dir.join("bad.exr");
        let mut args = vec!["merge"];
        args.extend(tiles.iter().map(|s| s.as_str()));
        args.extend(["-o", out.to_str().unwrap()]);
        let o = run(&args);
        if what.is_empty() {
            // A single slice merges to itself and keeps its range.
            assert!(o.status.success(), "{}", stderr(&o));
            assert!(
                std::fs::read(&out)
                    .unwrap()
                    .windows(4)
                    .any(|w| w == b"0..3")
            );
        } else {
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            assert!(stderr(&o).contains(what), "{}", stderr(&o));
        }
    }
    let gap = slice("gap.exr", "4..8", &[]);
    let out = dir.join("bad.exr");
    let o = run(&["merge", &a, &gap, "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("gap"), "{}", stderr(&o));
}

#[test]
fn bad_path_inputs_are_located_errors() {
    let dir = scratch("path_bad");
    let good = local_scene("phong");
    let cases = [
        (
            good.replace("shininess = 20.0", "shininess = 20.0\nbrdf = \"physicl\""),
            "brdf",
            "physical",
        ),
        (
            good.replace("shininess = 20.0", "shininess = 20.0\nbrdf = 3"),
            "brdf",
            "",
        ),
        (
            good.replace(
                "model = \"phong\"",
                "model = \"phong\"\nintegrator = \"paht\"",
            ),
            "integrator",
            "path",
        ),
    ];
    for (i, (text, key, hint)) in cases.iter().enumerate() {
        let scene = write(&dir, &format!("bad{i}.toml"), text);
        let o = run(&["check", scene.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.contains(&format!("bad{i}.toml")) && err.contains(key),
            "case {i}: {err}"
        );
        assert!(err.contains(hint), "case {i}: {err}");
        assert!(!err.contains("panicked"), "case {i}: {err}");
    }
    let scene = write(&dir, "good.toml", &good);
    let out = dir.join("x.exr");
    for (flags, needle) in [
        (vec!["--spp-range", "5..3"], "empty range"),
        (vec!["--spp-range", "0..9", "--spp", "8"], "spp = 8"),
        (vec!["--spp-range", "x..3"], "not a sample index"),
        (
            vec!["--spp-range", "2..4", "--spp", "8", "--aa", "adaptive"],
            "adaptive",
        ),
        (vec!["--integrator", "pth"], "path"),
    ] {
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(flags.iter().copied());
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(needle), "{flags:?}: {err}");
        assert!(!err.contains("panicked"), "{flags:?}: {err}");
    }
    assert!(!out.exists(), "nothing written");
}

/// `illum study --reference path`: the path tracer's own ladder falls as 1/N in relMSE, the
/// slope printed and in path_ladder.csv.
#[test]
fn study_against_a_path_reference_prints_the_one_over_n_slope() {
    let dir = scratch("path_study");
    let text = local_scene("phong")
        .replace(
            "background = [0.0, 0.0, 0.0]",
            "background = [0.3, 0.3, 0.4]",
        )
        .replace("width = 48\nheight = 32", "width = 32\nheight = 24");
    let scene = write(&dir, "scene.toml", &text);
    let out = dir.join("out");
    let o = run(&[
        "study",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quick",
        "--repeat",
        "1",
        "--reference",
        "path",
        "--reference-spp",
        "1024",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let csv = std::fs::read_to_string(out.join("path_ladder.csv")).unwrap();
    let rows: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    assert_eq!(
        rows.iter().map(|r| r.0).collect::<Vec<_>>(),
        [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    );
    assert!(
        rows.windows(2).all(|w| w[1].1 < w[0].1),
        "relMSE falls with spp: {rows:?}"
    );
    let line = err
        .lines()
        .find(|l| l.contains("has slope"))
        .expect("the slope line");
    let slope: f64 = line
        .split("slope ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!((-1.15..=-0.85).contains(&slope), "slope {slope}: {rows:?}");
}

/// The effect plan under the path tracer: what it skips, each with its reason in `illum check`.
#[test]
fn the_effect_plan_says_what_the_path_tracer_skips() {
    let dir = scratch("path_plan");
    let decision = |text: &str, effect: &str| -> String {
        let scene = write(&dir, "s.toml", text);
        let o = run(&["check", scene.to_str().unwrap(), "--integrator", "path"]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{}", stderr(&o));
        out.lines()
            .find(|l| l.contains(&format!("] {effect}:")))
            .unwrap_or_else(|| panic!("no {effect:?} in {out}"))
            .to_string()
    };
    let lit = local_scene("phong");
    assert!(decision(&lit, "diffuse and specular bounces").starts_with("  [on ]"));
    let env = decision(&lit, "environment light");
    assert!(env.starts_with("  [off]") && env.contains("black"), "{env}");
    let shadows = decision(&lit, "shadows through transmissive surfaces");
    assert!(shadows.contains("stop at every surface"), "{shadows}");
    // No light that reaches anything and a black sky: no bounce can gather light.
    let dark = lit
        .replace("diffuse = [1.0, 0.9, 0.8]", "diffuse = [0.0, 0.0, 0.0]")
        .replace("specular = [1.0, 1.0, 1.0]", "specular = [0.0, 0.0, 0.0]")
        .replace("diffuse = [0.3, 0.35, 0.4]", "diffuse = [0.0, 0.0, 0.0]")
        .replace("specular = [0.4, 0.4, 0.4]", "specular = [0.0, 0.0, 0.0]");
    let b = decision(&dark, "diffuse and specular bounces");
    assert!(
        b.starts_with("  [off]") && b.contains("nothing emits"),
        "{b}"
    );
    let nee = decision(&dark, "direct light, light 0");
    assert!(
        nee.starts_with("  [off]") && nee.contains("no next-event estimation"),
        "{nee}"
    );
    // A sky but only black materials: nothing scatters.
    let black = furnace_scene(
        "ambient = [0.0, 0.0, 0.0]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.0, 0.0, 0.0]\nshininess = 1.0",
    );
    let b = decision(&black, "diffuse and specular bounces");
    assert!(b.starts_with("  [off]") && b.contains("kd = ks = 0"), "{b}");
    assert!(decision(&black, "environment light").starts_with("  [on ]"));
}
