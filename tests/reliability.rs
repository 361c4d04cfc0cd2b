//! Output that cannot be lost or corrupted, determinism, and tiles for job schedulers: the real
//! binary, byte for byte.

mod common;
use common::*;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// A small scene with every effect the Whitted tracer has (mirror, glass, checker, two lights),
/// so byte equality covers secondary rays too.
fn scene_text() -> String {
    SceneText::new(37, 23)
        .key("integrator", "whitted")
        .key("spp", 3)
        .key("max_depth", 4)
        .key("background", [0.05, 0.06, 0.09])
        .camera([0.0, 1.5, 5.0], [0.0, 0.5, 0.0])
        .key("fov_y", 45.0)
        .point_light([-3.0, 5.0, 4.0])
        .key("ambient", [0.1; 3])
        .key("attenuation", [1.0, 0.0, 0.01])
        .directional_light([0.5, -1.0, -0.3])
        .key("diffuse", [0.3, 0.3, 0.4])
        .phong("floor", [0.5; 3], [0.7; 3], [0.0; 3], 1.0)
        .line("checker = { color_a = [0.9, 0.9, 0.9], color_b = [0.3, 0.3, 0.3], size = 0.5 }")
        .phong("mirror", [0.05; 3], [0.1; 3], [0.8; 3], 80.0)
        .key("reflect", [0.7; 3])
        .phong("glass", [0.0; 3], [0.05; 3], [0.9; 3], 120.0)
        .key("transmit", [0.9; 3])
        .key("ior", 1.5)
        .key("fresnel", true)
        .plane([0.0, 1.0, 0.0], 0.0, "floor")
        .sphere([-0.8, 0.6, 0.0], 0.6, "mirror")
        .sphere([0.8, 0.6, 0.3], 0.6, "glass")
        .text()
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Text attributes of an EXR header, read with the exr crate.
fn exr_header(p: &Path) -> Vec<(String, String)> {
    let meta = exr::meta::MetaData::read_from_file(p, false).expect("readable EXR header");
    let mut out = Vec::new();
    for h in &meta.headers {
        for (k, v) in h
            .own_attributes
            .other
            .iter()
            .chain(&h.shared_attributes.other)
        {
            if let exr::meta::attribute::AttributeValue::Text(t) = v {
                out.push((k.to_string(), t.to_string()));
            }
        }
    }
    out.sort();
    out
}

/// Temporary files illum leaves beside its outputs (none, ever, after a clean exit).
fn temp_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".tmp"))
        .collect()
}

#[test]
fn same_bytes_whatever_the_thread_count_or_run() {
    let dir = scratch("determinism");
    let scene = write(&dir, "s.toml", &scene_text());
    for ext in ["png", "exr"] {
        let one = dir.join(format!("t1.{ext}"));
        let two = dir.join(format!("t2.{ext}"));
        let again = dir.join(format!("t2b.{ext}"));
        render(&scene, &one, &["--threads", "1"]);
        render(&scene, &two, &["--threads", "2"]);
        render(&scene, &again, &["--threads", "2"]);
        assert_eq!(bytes(&one), bytes(&two), "{ext}: 1 thread against 2");
        assert_eq!(bytes(&two), bytes(&again), "{ext}: two runs");
        // The seed changes the jitter and so the bytes.
        let seeded = dir.join(format!("seed.{ext}"));
        render(&scene, &seeded, &["--threads", "2", "--seed", "12345"]);
        assert_ne!(
            bytes(&one),
            bytes(&seeded),
            "{ext}: --seed changes the sampling"
        );
    }
    // Timings in the header are opt-in, and then the header says so.
    let timed = dir.join("timed.exr");
    render(&scene, &timed, &["--header-timings"]);
    let h = exr_header(&timed);
    assert!(h.iter().any(|(k, _)| k == "illum:seconds"), "{h:?}");
    assert!(h.iter().any(|(k, _)| k == "illum:threads"), "{h:?}");
    assert!(
        !exr_header(&dir.join("t1.exr"))
            .iter()
            .any(|(k, _)| k == "illum:seconds")
    );
}

#[test]
fn exr_header_carries_settings_and_statistics() {
    let dir = scratch("exr_header");
    let scene = write(&dir, "s.toml", &scene_text());
    let out = dir.join("h.exr");
    render(&scene, &out, &["--model", "blinn", "--seed", "9"]);
    let h = exr_header(&out);
    let get = |k: &str| {
        h.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("{k} missing from {h:?}"))
    };
    assert_eq!(get("illum:integrator"), "whitted");
    assert_eq!(get("illum:model"), "blinn");
    assert_eq!(get("illum:spp"), "3");
    assert_eq!(get("illum:max_depth"), "4");
    assert_eq!(get("illum:seed"), "9");
    assert_eq!(get("illum:scene"), "s.toml");
    assert!(get("illum:scene_hash").starts_with("fnv1a64:"));
    // 37 × 23 pixels × 3 samples: exactly one camera ray each.
    assert_eq!(get("illum:samples"), (37 * 23 * 3).to_string());
    assert!(get("illum:rays").starts_with(&format!("camera={} ", 37 * 23 * 3)));
    assert_eq!(get("illum:nonfinite"), "0");
}

fn render_tiles(dir: &Path, scene: &Path, flags: &[Vec<String>], ext: &str) -> Vec<PathBuf> {
    flags
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let out = dir.join(format!("tile{i}.{ext}"));
            let extra: Vec<&str> = f.iter().map(String::as_str).collect();
            render(scene, &out, &extra);
            out
        })
        .collect()
}

fn merge(tiles: &[PathBuf], out: &Path) -> std::process::Output {
    let mut args = vec!["merge".to_string()];
    args.extend(tiles.iter().map(|t| t.to_str().unwrap().to_string()));
    args.extend(["-o".to_string(), out.to_str().unwrap().to_string()]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&refs)
}

#[test]
fn four_tiles_merge_into_the_full_render_byte_for_byte() {
    let dir = scratch("tiles");
    let scene = write(&dir, "s.toml", &scene_text());
    let full_exr = dir.join("full.exr");
    let full_png = dir.join("full.png");
    render(&scene, &full_exr, &[]);
    render(&scene, &full_png, &[]);

    // --tile I/4: four bands.
    let bands: Vec<Vec<String>> = (0..4)
        .map(|i| {
            vec![
                "--tile".into(),
                format!("{i}/4"),
                "--threads".into(),
                "1".into(),
            ]
        })
        .collect();
    let tiles = render_tiles(&dir, &scene, &bands, "exr");
    // Each tile is a real tile: its data window is its band, the display window the frame.
    let t1 = exr::meta::MetaData::read_from_file(&tiles[1], false).unwrap();
    let layer = &t1.headers[0];
    assert_eq!(layer.shared_attributes.display_window.size.width(), 37);
    assert_eq!(layer.shared_attributes.display_window.size.height(), 23);
    // Band 1 of 4 of 23 rows: rows ⌊23/4⌋ = 5 up to ⌊46/4⌋ = 11.
    assert_eq!(layer.own_attributes.layer_position.y(), 5);
    assert_eq!(layer.layer_size.height(), 6);
    assert_eq!(layer.layer_size.width(), 37);

    let merged_exr = dir.join("merged.exr");
    let merged_png = dir.join("merged.png");
    // Any order of the tiles.
    let shuffled = vec![
        tiles[2].clone(),
        tiles[0].clone(),
        tiles[3].clone(),
        tiles[1].clone(),
    ];
    let o = merge(&shuffled, &merged_exr);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = merge(&tiles, &merged_png);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        bytes(&merged_exr),
        bytes(&full_exr),
        "EXR merge = full render"
    );
    assert_eq!(
        bytes(&merged_png),
        bytes(&full_png),
        "PNG merge = full render"
    );

    // --crop: four quadrants of unequal size.
    let quads = [
        (0, 0, 20, 9),
        (20, 0, 37, 9),
        (0, 9, 11, 23),
        (11, 9, 37, 23),
    ];
    let crops: Vec<Vec<String>> = quads
        .iter()
        .map(|(a, b, c, d)| vec!["--crop".into(), format!("{a},{b},{c},{d}")])
        .collect();
    let qdir = dir.join("quads");
    std::fs::create_dir_all(&qdir).unwrap();
    let qtiles = render_tiles(&qdir, &scene, &crops, "exr");
    let merged = dir.join("merged_quads.exr");
    let o = merge(&qtiles, &merged);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(bytes(&merged), bytes(&full_exr), "crop merge = full render");
}

#[test]
fn merge_refuses_tiles_that_do_not_fit() {
    let dir = scratch("merge_errors");
    let scene = write(&dir, "s.toml", &scene_text());
    let bands: Vec<Vec<String>> = (0..4)
        .map(|i| vec!["--tile".into(), format!("{i}/4")])
        .collect();
    let tiles = render_tiles(&dir, &scene, &bands, "exr");
    let out = dir.join("m.exr");
    let expect = |tiles: &[PathBuf], says: &str| {
        let o = merge(tiles, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{says}: {err}");
        assert!(err.contains(says), "must say {says:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "nothing written");
    };
    // A gap.
    expect(
        &[tiles[0].clone(), tiles[1].clone(), tiles[3].clone()],
        "is in no tile",
    );
    // The four tiles with the first one replaced by `first`.
    let first_replaced =
        |first: PathBuf| [first, tiles[1].clone(), tiles[2].clone(), tiles[3].clone()];
    // An overlap.
    let over = dir.join("over.exr");
    render(&scene, &over, &["--crop", "0,0,37,6"]);
    expect(&first_replaced(over), "overlap");
    // Other settings.
    let other = dir.join("other.exr");
    render(&scene, &other, &["--tile", "0/4", "--spp", "2"]);
    expect(&first_replaced(other), "illum:spp");
    // Another lens (flags, so the scene file and its hash are the same).
    let lens = dir.join("lens.exr");
    let lens_flags = ["--aperture-radius", "0.1", "--focus-distance", "4"];
    render(
        &scene,
        &lens,
        &[&["--tile", "0/4"][..], &lens_flags].concat(),
    );
    expect(&first_replaced(lens), "illum:lens");
    // Another scene (one colour changed): same name, different hash.
    let dir2 = dir.join("b");
    std::fs::create_dir_all(&dir2).unwrap();
    let scene2 = write(
        &dir2,
        "s.toml",
        &scene_text().replace("[0.05, 0.06, 0.09]", "[0.0, 0.0, 0.0]"),
    );
    let foreign = dir2.join("t0.exr");
    render(&scene2, &foreign, &["--tile", "0/4"]);
    expect(&first_replaced(foreign), "illum:scene_hash");
    // Another frame size.
    let small = dir.join("small.exr");
    render(&scene, &small, &["--tile", "0/4", "--width", "36"]);
    expect(&first_replaced(small), "frame");
    // Not an EXR, not an illum EXR, missing, given twice.
    let png = write(&dir, "fake.exr", "not an image");
    expect(&[png, tiles[1].clone()], "not a readable RGB EXR");
    expect(&[dir.join("nope.exr")], "cannot read the tile");
    expect(&[tiles[0].clone(), tiles[0].clone()], "given twice");
    expect(std::slice::from_ref(&dir), "not a regular file");
}

/// `illum render scenes/default.toml -o OUT --spp 4096 -v`: long enough to interrupt.
fn slow_render(out: &Path) -> Command {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let mut cmd = illum();
    cmd.args([
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ])
    .args(["--spp", "4096", "-v"]);
    cmd
}

/// Starts a slow render of the default scene writing `out`, and waits until it is rendering.
fn start_slow_render(out: &Path, extra: &[&str]) -> Child {
    let mut child = slow_render(out)
        .args(["--threads", "2"])
        .args(extra)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("illum starts");
    let mut reader = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            reader.read_line(&mut line).unwrap() > 0,
            "illum ended before rendering"
        );
        if line.starts_with("render: started") {
            break;
        }
    }
    // Keep draining stderr so the child never blocks on a full pipe.
    let mut rest = reader;
    std::thread::spawn(move || {
        let mut sink = String::new();
        while rest.read_line(&mut sink).unwrap_or(0) > 0 {}
    });
    child
}

fn signal(child: &Child, name: &str) {
    let st = std::process::Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(st.success());
}

#[test]
fn an_interrupted_render_leaves_the_earlier_output_intact() {
    let dir = scratch("interrupt");
    let scene = write(&dir, "s.toml", &scene_text());
    for ext in ["png", "exr"] {
        let out = dir.join(format!("out.{ext}"));
        render(&scene, &out, &[]);
        let before = bytes(&out);

        // SIGKILL: no chance to clean up, but nothing was written yet.
        let mut child = start_slow_render(&out, &[]);
        child.kill().unwrap();
        let st = child.wait().unwrap();
        assert!(!st.success());
        assert_eq!(
            bytes(&out),
            before,
            "{ext}: SIGKILL left the old file intact"
        );
        assert!(temp_files(&dir).is_empty(), "{:?}", temp_files(&dir));

        // SIGINT: a clean stop, exit 130, no temporary file, the old file intact.
        let child = start_slow_render(&out, &[]);
        signal(&child, "INT");
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "{ext}: SIGINT exits with 130");
        assert_eq!(
            bytes(&out),
            before,
            "{ext}: SIGINT left the old file intact"
        );
        assert!(temp_files(&dir).is_empty(), "{:?}", temp_files(&dir));
        assert!(
            !dir.join(format!("out.partial.{ext}")).exists(),
            "no --partial"
        );

        // SIGTERM with --partial: the rendered tiles go to OUT.partial.EXT, OUT is untouched.
        let child = start_slow_render(&out, &["--partial"]);
        signal(&child, "TERM");
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(143), "{ext}: SIGTERM exits with 143");
        assert_eq!(bytes(&out), before, "{ext}: --partial never touches OUT");
        assert!(temp_files(&dir).is_empty(), "{:?}", temp_files(&dir));
        let partial = dir.join(format!("out.partial.{ext}"));
        if ext == "png" {
            let img = read_png(&partial);
            assert_eq!(
                img.dimensions(),
                (800, 450),
                "the whole frame, unrendered tiles black"
            );
        } else {
            let (w, h, _) = read_exr(&partial);
            assert_eq!((w, h), (800, 450));
            let header = exr_header(&partial);
            assert!(
                header.iter().any(|(k, _)| k == "illum:partial"),
                "{header:?}"
            );
            // merge refuses a partial tile.
            let o = run(&[
                "merge",
                partial.to_str().unwrap(),
                "-o",
                dir.join("m.exr").to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(2));
            assert!(stderr(&o).contains("partial"), "{}", stderr(&o));
        }
    }
}

#[test]
fn interrupt_messages_say_what_happened() {
    let dir = scratch("interrupt_message");
    let out = dir.join("out.png");
    let mut child = slow_render(&out).stderr(Stdio::piped()).spawn().unwrap();
    let mut reader = BufReader::new(child.stderr.take().unwrap());
    let mut all = String::new();
    let mut line = String::new();
    while reader.read_line(&mut line).unwrap() > 0 {
        all.push_str(&line);
        if line.starts_with("render: started") {
            signal(&child, "INT");
        }
        line.clear();
    }
    let st = child.wait().unwrap();
    assert_eq!(st.code(), Some(130));
    assert!(all.contains("interrupted by SIGINT"), "{all}");
    assert!(all.contains("no image written"), "{all}");
    assert!(!out.exists());
}

#[test]
fn verbose_logs_phases_and_quiet_pipes_stay_silent() {
    let dir = scratch("verbose");
    let scene = write(&dir, "s.toml", &scene_text());
    let out = dir.join("v.png");
    let o = try_render(&scene, &out, &["-v"]);
    assert!(o.status.success());
    let err = stderr(&o);
    for phase in ["load: ", "BVH build", "render: ", "write: "] {
        assert!(err.contains(phase), "-v must log {phase:?}: {err}");
    }
    // stderr is a pipe here, not a terminal: no progress bar even without --quiet, only the
    // one closing line (output path, time, rays).
    let o = try_render(&scene, &out, &[]);
    assert!(o.status.success());
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one closing line: {err}");
    assert!(
        lines[0].starts_with(&format!("wrote {} (37×23 pixels) in ", out.display()))
            && lines[0].ends_with(" rays"),
        "{err}"
    );
    let o = try_render(&scene, &out, &["--quiet"]);
    assert_eq!(stderr(&o), "");
}

/// The subcommands `illum --help` lists.
fn subcommands() -> Vec<String> {
    let o = run(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

#[test]
fn every_help_lists_defaults() {
    let commands = subcommands();
    for c in [
        "render",
        "check",
        "compare",
        "study",
        "merge",
        "completions",
    ] {
        assert!(
            commands.iter().any(|x| x == c),
            "{c} missing from {commands:?}"
        );
    }
    for c in &commands {
        let cmd = [c.as_str(), "--help"];
        let o = run(&cmd);
        assert!(o.status.success());
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        // Every option that takes a value or is a switch says its default, except --help and
        // the required -o.
        // clap prints an option on one line, or (long help) its name line followed by
        // indented description lines: check each option's whole entry.
        let mut entries: Vec<String> = Vec::new();
        for line in text.lines() {
            let t = line.trim_start();
            if t.starts_with("--")
                || (t.starts_with('-') && t.chars().nth(1).is_some_and(|c| c.is_ascii_alphabetic()))
            {
                entries.push(line.to_string());
            } else if let Some(last) = entries.last_mut()
                && line.starts_with("    ")
            {
                last.push_str(line);
            }
        }
        // (`-o, --output` is required: it has no default.)
        for entry in entries.iter().filter(|e| e.trim_start().starts_with("--")) {
            if entry.contains("--help") || entry.contains("--version") {
                continue;
            }
            assert!(
                entry.contains("default"),
                "{cmd:?}: no default in {entry:?}"
            );
        }
    }
}

/// A render stopped part-way (the library's cancel flag, raised from the progress hook after a
/// third of the pixels) keeps exactly the tiles it finished, each equal to the same tile of a
/// full render, and leaves the others black; the per-thread figures count the finished tiles.
/// Tiles write into the film in place, so a tile stopped half-way must not leave its first
/// pixels behind.
#[test]
fn a_cancelled_render_keeps_whole_tiles_only() {
    use illum_render::frame::tiles;
    use illum_render::{Hooks, render};
    use std::sync::atomic::{AtomicBool, Ordering};
    let loaded = illum_scene::load_file(Path::new("scenes/whitted.toml")).expect("whitted.toml");
    let scene = &loaded.scene;
    let mut settings = scene.settings;
    settings.width = 200;
    settings.height = 150;
    settings.spp = 2;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let full = pool.install(|| render(&scene.world, &scene.camera, &settings, Hooks::default()));
    assert!(full.complete);
    let cancel = AtomicBool::new(false);
    let progress = |done: u64, total: u64| {
        if done * 3 >= total {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let part = pool.install(|| {
        render(
            &scene.world,
            &scene.camera,
            &settings,
            Hooks {
                progress: Some(&progress),
                cancel: Some(&cancel),
            },
        )
    });
    assert!(!part.complete);
    let list = tiles(settings.window());
    let done = part.tiles_done.iter().filter(|&&d| d).count();
    assert!(
        done > 0 && done < list.len(),
        "{done} of {} tiles",
        list.len()
    );
    let w = settings.width;
    for (tile, &finished) in list.iter().zip(&part.tiles_done) {
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let k = (y * w + x) as usize;
                let want = if finished {
                    full.film.pixels[k]
                } else {
                    glam::Vec3A::ZERO
                };
                assert_eq!(part.film.pixels[k], want, "pixel ({x},{y})");
            }
        }
    }
    let counted: u32 = part.thread_times.iter().map(|t| t.tiles).sum();
    assert_eq!(counted as usize, done);
    assert_eq!(part.thread_times.len(), 2);
    let full_tiles: u32 = full.thread_times.iter().map(|t| t.tiles).sum();
    assert_eq!(full_tiles as usize, list.len());
    for t in &full.thread_times {
        assert!(t.busy_seconds >= 0.0 && t.last_tile_end_seconds <= full.seconds);
        assert!(t.tiles == 0 || t.first_tile_start_seconds <= t.last_tile_end_seconds);
    }
}
