//! Every command goes through one render job: the same limit check, thread stacks, output
//! check, warnings and closing lines for `render`, `check`, `compare` and `study`.

mod common;
use common::*;
use std::path::Path;

/// Two facing mirrors with adaptive depth control off: every camera ray bounces until the
/// depth cap stops it.
fn mirrors() -> String {
    SceneText::new(16, 12)
        .key("integrator", "whitted")
        .key("min_weight", 0.0)
        .camera([0.0; 3], [0.0, 0.0, -1.0])
        .point_light([0.0; 3])
        .key("ambient", [0.1; 3])
        .phong("m", [0.1; 3], [0.1; 3], [0.0; 3], 1.0)
        .key("reflect", [0.9; 3])
        .plane([0.0, 0.0, 1.0], -1.0, "m")
        .plane([0.0, 0.0, 1.0], 1.0, "m")
        .text()
}

/// A glass sphere (refraction only) in front of a grey background.
fn glass() -> String {
    SceneText::new(16, 12)
        .key("integrator", "whitted")
        .key("max_depth", 1)
        .key("background", [0.5; 3])
        .camera([0.0, 0.0, 5.0], [0.0; 3])
        .key("fov_y", 40.0)
        .point_light([2.0, 4.0, 5.0])
        .key("ambient", [0.1; 3])
        .phong("glass", [0.0; 3], [0.05; 3], [0.5; 3], 50.0)
        .key("transmit", [0.9; 3])
        .key("ior", 1.5)
        .sphere([0.0; 3], 1.2, "glass")
        .text()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn compare_and_study_check_the_depth_limit_and_never_overflow_the_stack() {
    let dir = scratch("job_depth_limit");
    let scene = write(&dir, "mirrors.toml", &mirrors());
    for cmd in ["compare", "study"] {
        let out = dir.join(cmd);
        let o = run(&[cmd, s(&scene), "-o", s(&out), "--max-depth", "100000"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        assert!(
            err.contains("max_depth 100000 is beyond the ray-depth limit of 256")
                && err.contains("--max-depth-limit 100000"),
            "{cmd}: {err}"
        );
    }
    // At the limit itself the render threads' stacks hold the whole tree (256 levels of
    // mirror bounces).
    let out = dir.join("deep");
    let o = run(&[
        "compare",
        s(&scene),
        "-o",
        s(&out),
        "--max-depth",
        "256",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_scene_without_lights_is_warned_about() {
    let dir = scratch("job_no_lights");
    let text = glass().replace(
        "[[light]]\nkind = \"point\"\nposition = [2.0, 4.0, 5.0]\nambient = [0.1, 0.1, 0.1]\n",
        "",
    );
    assert!(!text.contains("[[light]]"));
    let scene = write(&dir, "dark.toml", &text);
    let o = run(&["render", s(&scene), "-o", s(&dir.join("d.png")), "--quiet"]);
    assert!(o.status.success());
    let err = stderr(&o);
    assert!(
        err.starts_with(&format!(
            "warning: {}: the scene has no [[light]]",
            scene.display()
        )),
        "{err}"
    );
    let o = run(&["check", s(&scene)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success());
    assert!(
        out.contains("  warnings: 1\n") && out.contains("the scene has no [[light]]"),
        "{out}"
    );
    let lit = write(&dir, "lit.toml", &glass());
    let o = run(&["check", s(&lit)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("  warnings: none\n"), "{out}");
}

#[test]
fn the_depth_cap_is_reported_when_it_blackens_samples() {
    let dir = scratch("job_depth_cap");
    let scene = write(&dir, "glass.toml", &glass());
    let (_, _, _, stats) = render_exr_stats(&dir, &scene, "d1", &[]);
    // At max_depth 1 a refracted ray reaches the inside of the sphere and its way out is cut:
    // exactly the samples whose tree reached level 1, one cut ray each.
    let reached = stats["depth_histogram"][1].as_u64().unwrap();
    assert!(reached > 0);
    assert_eq!(stats["samples_cut_by_max_depth"].as_u64(), Some(reached));
    assert_eq!(stats["rays_cut_by_max_depth"].as_u64(), Some(reached));
    let o = run(&["render", s(&scene), "-o", s(&dir.join("q.png")), "--quiet"]);
    let err = stderr(&o);
    let warned: Vec<&str> = err.lines().filter(|l| l.contains("depth cap")).collect();
    assert_eq!(warned.len(), 1, "{err}");
    let share = 100.0 * reached as f64 / (16.0 * 12.0);
    assert!(
        warned[0].starts_with(&format!(
            "warning: {share:.1} % of the camera samples lost a ray to the depth cap (max_depth 1"
        )) && warned[0].contains("--max-depth"),
        "{err}"
    );
    let o = run(&["check", s(&scene)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("  depth cap: ") && out.contains("raise it with --max-depth"),
        "{out}"
    );
    // Two levels let every refracted ray out: nothing is cut, nothing is said.
    let (_, _, _, stats) = render_exr_stats(&dir, &scene, "d2", &["--max-depth", "2"]);
    assert_eq!(stats["samples_cut_by_max_depth"].as_u64(), Some(0));
    let o = run(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.join("q2.png")),
        "--quiet",
        "--max-depth",
        "2",
    ]);
    assert_eq!(stderr(&o), "");
    let o = run(&["check", s(&scene), "--max-depth", "2"]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("  depth cap: max_depth 2 cuts rays in 0 of "),
        "{out}"
    );
}

#[test]
fn check_counts_in_words() {
    let dir = scratch("job_plural");
    let scene = write(&dir, "glass.toml", &glass());
    let o = run(&["check", s(&scene)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("  objects: 1 sphere (1 primitive)\n"), "{out}");
    let two = write(
        &dir,
        "two.toml",
        &format!(
            "{}\n[[object]]\nkind = \"sphere\"\ncenter = [3.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"glass\"\n",
            glass()
        ),
    );
    let o = run(&["check", s(&two)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("  objects: 2 spheres (2 primitives)\n"),
        "{out}"
    );
}

/// Significant digits of a decimal number as printed (`0.01234` has 4, `1.5e-7` has 2).
fn significant_digits(v: &str) -> usize {
    let mantissa = v.split(['e', 'E']).next().unwrap_or("");
    mantissa
        .chars()
        .filter(char::is_ascii_digit)
        .skip_while(|c| *c == '0')
        .count()
}

#[test]
fn compare_summarises_errors_with_four_significant_digits() {
    let dir = scratch("job_compare_summary");
    let scene = write(&dir, "mirrors.toml", &mirrors());
    let o = run(&["compare", s(&scene), "-o", s(&dir.join("out"))]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let rows: Vec<&str> = err.lines().filter(|l| l.contains(" RMSE ")).collect();
    // Three renders against Whitted, local and Whitted against the path-traced ground truth.
    assert_eq!(rows.len(), 5, "{err}");
    for row in &rows {
        for metric in ["RMSE", "FLIP"] {
            let value = row
                .split_whitespace()
                .skip_while(|w| *w != metric)
                .nth(1)
                .unwrap_or_else(|| panic!("{metric} in {row:?}"));
            assert!(value.parse::<f64>().is_ok(), "{row}");
            assert!(
                significant_digits(value) <= 4,
                "{metric} {value} in {row:?}"
            );
        }
    }
    // Local renders differ from the mirrors' Whitted render: a real value, not 0.
    assert!(
        rows[0]
            .split_whitespace()
            .skip_while(|w| *w != "RMSE")
            .nth(1)
            != Some("0"),
        "{err}"
    );
}

#[test]
fn the_scene_loader_defaults_are_render_settings_default() {
    // `--help` prints `[scene default: …]` from RenderSettings::default(); a scene without a
    // [render] table must get exactly those.
    let text = glass()
        .split("[camera]")
        .nth(1)
        .map(|rest| format!("[camera]{rest}"))
        .unwrap();
    let loaded = illum_scene::load_str(&text, Path::new("defaults.toml")).expect("loads");
    assert_eq!(
        loaded.scene.settings,
        illum_render::RenderSettings::default()
    );
    let o = run(&["render", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    let d = illum_render::RenderSettings::default();
    for (flag, value) in [
        ("--width", d.width.to_string()),
        ("--height", d.height.to_string()),
        ("--spp", d.spp.to_string()),
        ("--max-depth", d.max_depth.to_string()),
        ("--aa-max-level", d.aa_max_level.to_string()),
    ] {
        let entry: String = help
            .split("\n\n")
            .find(|e| e.trim_start().starts_with(&format!("{flag} ")))
            .unwrap_or_else(|| panic!("{flag} in {help}"))
            .into();
        assert!(
            entry.contains(&format!("[scene default: {value}]")),
            "{flag}: {entry}"
        );
    }
}

/// Runs `illum` as the unprivileged user `nobody`, or `None` where `runuser` is missing.
fn run_as_nobody(args: &[&str]) -> Option<std::process::Output> {
    if !Path::new("/usr/sbin/runuser").exists() && !Path::new("/sbin/runuser").exists() {
        return None;
    }
    let o = std::process::Command::new("runuser")
        .args(["-u", "nobody", "--", env!("CARGO_BIN_EXE_illum")])
        .args(args)
        .output()
        .ok()?;
    Some(o)
}

#[test]
fn unwritable_outputs_are_refused_before_rendering() {
    let dir = scratch("job_unwritable");
    let scene = write(&dir, "glass.toml", &glass());
    // /proc takes no new files, even from root.
    let o = run(&["render", s(&scene), "-o", "/proc/x.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("/proc/x.png: cannot write in /proc"),
        "{}",
        stderr(&o)
    );
    let o = run(&["render", s(&scene), "-o", s(&dir)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    // A directory root owns (mode 755): `nobody` cannot write in it.
    let ro = dir.join("readonly");
    std::fs::create_dir_all(&ro).unwrap();
    let Some(o) = run_as_nobody(&["check", s(&scene)]) else {
        println!("runuser is not installed: skipping the unprivileged half of this test");
        return;
    };
    if stderr(&o).starts_with("runuser:") {
        println!(
            "runuser cannot switch users here ({}): skipping the unprivileged half",
            stderr(&o).trim()
        );
        return;
    }
    assert!(
        o.status.success(),
        "nobody can read the scene: {}",
        stderr(&o)
    );
    let png = ro.join("x.png");
    for args in [
        vec!["render", s(&scene), "-o", s(&png)],
        vec![
            "render",
            s(&scene),
            "-o",
            "/tmp/illum-nobody-ok.png",
            "--stats",
            s(&ro.join("s.json")),
        ],
        vec!["compare", s(&scene), "-o", s(&ro)],
        vec!["study", s(&scene), "-o", s(&ro), "--quick", "--repeat", "1"],
    ] {
        let o = run_as_nobody(&args).expect("runuser ran before");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("cannot write in"), "{args:?}: {err}");
        assert!(
            !err.contains("wrote"),
            "{args:?}: refused before rendering: {err}"
        );
    }
    assert!(
        std::fs::read_dir(&ro).unwrap().next().is_none(),
        "nothing left behind"
    );
}
