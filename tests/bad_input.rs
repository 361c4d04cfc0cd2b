//! Bad input: every class of mistake exits with code 2, names the file, the line and the key,
//! and never panics.

mod common;
use common::*;

/// The scene every case breaks: a unit sphere under a point light (see `sphere_scene`).
fn base() -> String {
    sphere_scene().text()
}

/// A broken scene: `base()` with `from` replaced by `to`; the error must name `line` and `key`.
struct Case {
    name: &'static str,
    from: &'static str,
    to: &'static str,
    key: &'static str,
    /// Text that must appear in the message.
    says: &'static str,
}

fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("marker {needle:?} not in scene"));
    text[..at].matches('\n').count() + 1
}

const CASES: &[Case] = &[
    Case {
        name: "unknown key with suggestion",
        from: "radius = 1.0",
        to: "raduis = 1.0",
        key: "object[0].raduis",
        says: "did you mean `radius`",
    },
    Case {
        name: "missing required key",
        from: "shininess = 10.0\n",
        to: "\n",
        key: "materials.m.shininess",
        says: "missing required key",
    },
    Case {
        name: "wrong type",
        from: "radius = 1.0",
        to: "radius = \"big\"",
        key: "object[0].radius",
        says: "expected a number",
    },
    Case {
        name: "undefined material",
        from: "material = \"m\"",
        to: "material = \"mm\"",
        key: "object[0].material",
        says: "undefined material",
    },
    Case {
        name: "non-finite number",
        from: "radius = 1.0",
        to: "radius = nan",
        key: "object[0].radius",
        says: "finite",
    },
    Case {
        name: "infinite coordinate",
        from: "center = [0.0, 0.0, 0.0]",
        to: "center = [0.0, inf, 0.0]",
        key: "object[0].center[1]",
        says: "finite",
    },
    Case {
        name: "radius not positive",
        from: "radius = 1.0",
        to: "radius = -0.5",
        key: "object[0].radius",
        says: "must be > 0",
    },
    Case {
        name: "zero-length normal",
        from: "kind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        to: "kind = \"plane\"\nnormal = [0.0, 0.0, 0.0]\noffset = 1.0",
        key: "object[0].normal",
        says: "non-zero",
    },
    Case {
        name: "collinear plane points",
        from: "kind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        to: "kind = \"plane\"\npoints = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]",
        key: "object[0].points",
        says: "collinear",
    },
    Case {
        name: "two plane forms",
        from: "kind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        to: "kind = \"plane\"\nnormal = [0.0, 1.0, 0.0]\noffset = 0.0\nequation = [0.0, 1.0, 0.0, 0.0]",
        key: "object[0].equation",
        says: "one form only",
    },
    Case {
        name: "degenerate triangle",
        from: "kind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        to: "kind = \"triangle\"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]",
        key: "object[0].vertices",
        says: "no area",
    },
    Case {
        name: "unknown object kind",
        from: "kind = \"sphere\"",
        to: "kind = \"spere\"",
        key: "object[0].kind",
        says: "did you mean \"sphere\"",
    },
    Case {
        name: "wrong array length",
        from: "center = [0.0, 0.0, 0.0]",
        to: "center = [0.0, 0.0]",
        key: "object[0].center",
        says: "3 numbers",
    },
    Case {
        name: "negative colour",
        from: "diffuse = [0.5, 0.5, 0.5]",
        to: "diffuse = [0.5, -0.5, 0.5]",
        key: "materials.m.diffuse",
        says: "negative",
    },
    Case {
        name: "TOML syntax error",
        from: "radius = 1.0",
        to: "radius = = 1.0",
        key: "",
        says: "TOML syntax error",
    },
    Case {
        name: "field of view out of range",
        from: "look_at = [0.0, 0.0, 0.0]",
        to: "look_at = [0.0, 0.0, 0.0]\nfov_y = 200.0",
        key: "camera.fov_y",
        says: "between 0 and 180",
    },
    Case {
        name: "up parallel to view",
        from: "look_at = [0.0, 0.0, 0.0]",
        to: "look_at = [0.0, 0.0, 0.0]\nup = [0.0, -1.0, -5.0]",
        key: "camera.up",
        says: "parallel",
    },
    Case {
        name: "zero width",
        from: "width = 16",
        to: "width = 0",
        key: "render.width",
        says: "at least 1",
    },
    Case {
        name: "unknown integrator",
        from: "width = 16",
        to: "integrator = \"whited\"",
        key: "render.integrator",
        says: "did you mean \"whitted\"",
    },
    Case {
        name: "light without position",
        from: "position = [1.0, 4.0, 2.0]",
        to: "ambient = [0.1, 0.1, 0.1]",
        key: "light[0].position",
        says: "missing required key",
    },
    Case {
        name: "zero attenuation",
        from: "position = [1.0, 4.0, 2.0]",
        to: "position = [1.0, 4.0, 2.0]\nattenuation = [0.0, 0.0, 0.0]",
        key: "light[0].attenuation",
        says: "divide by zero",
    },
    Case {
        name: "unknown top-level table",
        from: "[render]",
        to: "[rendr]",
        key: "rendr",
        says: "did you mean `render`",
    },
];

#[test]
fn every_error_class_names_file_line_and_key() {
    let dir = scratch("bad_input");
    let out = dir.join("never.png");
    for (i, case) in CASES.iter().enumerate() {
        assert!(
            base().contains(case.from),
            "{}: marker missing from the base scene",
            case.name
        );
        let text = base().replacen(case.from, case.to, 1);
        let file = format!("case{i}.toml");
        let path = write(&dir, &file, &text);
        let o = try_render(&path, &out, &["--quiet"]);
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: exit code 2 expected; stderr: {err}",
            case.name
        );
        assert!(!err.contains("panicked"), "{}: panicked: {err}", case.name);
        // The line of the offending text: the first line of the replacement that holds the key
        // (or, for a missing key, the table header that lacks it).
        let marker = case
            .key
            .rsplit('.')
            .next()
            .unwrap()
            .split('[')
            .next()
            .unwrap();
        let line = if case.says == "missing required key" {
            let header = if case.key.starts_with("light") {
                "[[light]]"
            } else {
                "[materials.m]"
            };
            line_of(&text, header)
        } else if case.key.is_empty() {
            line_of(&text, case.to)
        } else {
            let start = text.find(case.to).unwrap();
            start_line(&text, start, marker)
        };
        assert_names(&err, case.name, &path, line, case.key, case.says);
    }
}

/// The message `err` names `path:line:`, the key `` `key` `` (unless `key` is empty) and says
/// `says`.
fn assert_names(err: &str, name: &str, path: &std::path::Path, line: usize, key: &str, says: &str) {
    let at = format!("{}:{line}:", path.display());
    assert!(
        err.contains(&at),
        "{name}: message must name {at}; got: {err}"
    );
    if !key.is_empty() {
        assert!(
            err.contains(&format!("`{key}`")),
            "{name}: message must name key `{key}`; got: {err}"
        );
    }
    assert!(
        err.contains(says),
        "{name}: message must say {says:?}; got: {err}"
    );
}

/// Line of the first occurrence of `marker` at or after byte `from`, falling back to `from`.
fn start_line(text: &str, from: usize, marker: &str) -> usize {
    let at = text[from..].find(marker).map_or(from, |i| from + i);
    text[..at].matches('\n').count() + 1
}

#[test]
fn file_level_errors() {
    let dir = scratch("bad_files");
    let out = dir.join("x.png");
    let missing = dir.join("missing.toml");
    let o = try_render(&missing, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "missing scene file");
    assert!(
        stderr(&o).contains("missing.toml") && stderr(&o).contains("cannot read"),
        "{}",
        stderr(&o)
    );

    let o = try_render(&dir, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "a directory is not a scene");
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));

    let scene = write(&dir, "ok.toml", &base());
    let o = try_render(&scene, &dir.join("x.jpg"), &[]);
    assert_eq!(o.status.code(), Some(2), "unknown output extension");
    assert!(stderr(&o).contains(".png or .exr"), "{}", stderr(&o));

    let o = try_render(&scene, &dir.join("no/such/dir/x.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "output directory missing");

    let o = try_render(&scene, &out, &["--spp", "0"]);
    assert_eq!(o.status.code(), Some(2), "bad flag value");
    let o = try_render(&scene, &out, &["--min-weight", "nan"]);
    assert_eq!(o.status.code(), Some(2), "non-finite flag value");
    assert!(!out.exists(), "no image is written on bad input");

    std::fs::write(dir.join("bin.toml"), [0xffu8, 0xfe, 0x00]).unwrap();
    let o = try_render(&dir.join("bin.toml"), &out, &[]);
    assert_eq!(o.status.code(), Some(2), "binary file");
    assert!(stderr(&o).contains("bin.toml:1:1"), "{}", stderr(&o));
}

/// A broken scene whose error line is the line holding `at` (unique in the broken text).
struct Located {
    name: &'static str,
    from: &'static str,
    to: &'static str,
    key: &'static str,
    says: &'static str,
    at: &'static str,
}

const LOCATED: &[Located] = &[
    Located {
        name: "duplicate key",
        from: "radius = 1.0",
        to: "radius = 1.0\nradius = 2.0",
        key: "radius",
        says: "duplicate key `radius`",
        at: "radius = 2.0",
    },
    Located {
        name: "duplicate table",
        from: "[camera]",
        to: "[camera]\nfov_y = 50.0\n[camera]",
        key: "camera",
        says: "duplicate key `camera`",
        at: "[camera]\neye",
    },
    Located {
        name: "table given as a value",
        from: "radius = 1.0",
        to: "radius = { r = 1.0 }",
        key: "object[0].radius",
        says: "expected a number, found a table",
        at: "radius = {",
    },
    Located {
        name: "array of the wrong shape",
        from: "center = [0.0, 0.0, 0.0]",
        to: "center = [[0.0, 0.0, 0.0]]",
        key: "object[0].center",
        says: "expected an array of 3 numbers, found 1 item",
        at: "center = [[",
    },
    Located {
        name: "array item of the wrong type",
        from: "center = [0.0, 0.0, 0.0]",
        to: "center = [0.0, \"up\", 0.0]",
        key: "object[0].center[1]",
        says: "expected a number, found a string",
        at: "\"up\"",
    },
    Located {
        name: "integer overflow (64 bits)",
        from: "width = 16",
        to: "width = 99999999999999999999",
        key: "render.width",
        says: "out of range",
        at: "9999",
    },
    Located {
        name: "integer beyond 32 bits",
        from: "width = 16",
        to: "width = 4294967296",
        key: "render.width",
        says: "below 2^32",
        at: "4294967296",
    },
    Located {
        name: "float overflow",
        from: "radius = 1.0",
        to: "radius = 1e400",
        key: "object[0].radius",
        says: "too large",
        at: "1e400",
    },
    Located {
        name: "negative seed",
        from: "width = 16",
        to: "seed = -1",
        key: "render.seed",
        says: "non-negative",
        at: "seed = -1",
    },
    Located {
        name: "table written as an array of tables",
        from: "[camera]",
        to: "[[camera]]",
        key: "camera",
        says: "expected a table, found an array",
        at: "[[camera]]",
    },
    Located {
        name: "array of tables written as a table",
        from: "[[light]]",
        to: "[light]",
        key: "light",
        says: "write each entry as [[light]]",
        at: "[light]",
    },
    Located {
        name: "samples beyond the limit",
        from: "width = 16",
        to: "width = 16\nspp = 1000000000",
        key: "",
        says: "--max-samples",
        at: "spp = ",
    },
    Located {
        name: "depth beyond the limit",
        from: "width = 16",
        to: "width = 16\nmax_depth = 100000",
        key: "render.max_depth",
        says: "--max-depth-limit",
        at: "max_depth = ",
    },
    Located {
        name: "frame beyond the memory limit",
        from: "width = 16\nheight = 12",
        to: "width = 4000000\nheight = 2500",
        key: "render.width",
        says: "--max-memory",
        at: "width = 4000000",
    },
];

#[test]
fn more_error_classes_name_file_line_and_key() {
    let dir = scratch("bad_input_located");
    for (i, case) in LOCATED.iter().enumerate() {
        assert!(base().contains(case.from), "{}: marker missing", case.name);
        let text = base().replacen(case.from, case.to, 1);
        let path = write(&dir, &format!("case{i}.toml"), &text);
        // `check` loads and validates exactly as `render` does, without rendering.
        let o = run(&["check", path.to_str().unwrap(), "--max-memory", "1G"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", case.name);
        assert!(!err.contains("panicked"), "{}: {err}", case.name);
        let line = line_of(&text, case.at);
        assert_names(&err, case.name, &path, line, case.key, case.says);
    }
}

#[test]
fn limits_are_raised_by_their_flags() {
    let dir = scratch("limits_raised");
    let deep = write(
        &dir,
        "deep.toml",
        &base().replacen("width = 16", "width = 16\nmax_depth = 1000", 1),
    );
    let o = run(&["check", deep.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["check", deep.to_str().unwrap(), "--max-depth-limit", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A flag value beyond a limit names the flag; a flag that replaces the scene's value lifts
    // the scene's own error.
    let scene = write(&dir, "ok.toml", &base());
    let o = run(&["check", scene.to_str().unwrap(), "--spp", "1000000000"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("--spp") && err.contains("--max-samples"),
        "{err}"
    );
    let spp_under_limit = |limit: &str| {
        let s = scene.to_str().unwrap();
        run(&["check", s, "--spp", "1000000000", "--max-samples", limit])
    };
    let o = spp_under_limit("1e15");
    assert_eq!(
        o.status.code(),
        Some(2),
        "a malformed limit is a usage error"
    );
    let o = spp_under_limit("200000000000");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["check", deep.to_str().unwrap(), "--max-depth", "3"]);
    assert!(
        o.status.success(),
        "the flag replaces the scene's max_depth: {}",
        stderr(&o)
    );
    let o = run(&["check", scene.to_str().unwrap(), "--max-memory", "1K"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-memory"), "{}", stderr(&o));
    let o = run(&["check", scene.to_str().unwrap(), "--max-memory", "lots"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bad_job_flags_and_outputs() {
    let dir = scratch("bad_job_flags");
    let scene = write(&dir, "ok.toml", &base());
    let out = dir.join("x.exr");
    for (flags, says) in [
        (&["--tile", "4/4"][..], "0 to 3"),
        (&["--tile", "1/0"][..], "at least 1"),
        (&["--tile", "0/13"][..], "only 12 rows"),
        (&["--crop", "0,0,17,12"][..], "outside the 16×12 frame"),
        (&["--crop", "4,0,4,12"][..], "empty crop"),
        (&["--crop", "0,0,4"][..], "x0,y0,x1,y1"),
        (
            &["--crop", "0,0,4,4", "--tile", "0/2"][..],
            "cannot be used with",
        ),
    ] {
        let r = try_render(&scene, &out, flags);
        assert_eq!(r.status.code(), Some(2), "{flags:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(says), "{flags:?}: {}", stderr(&r));
        assert!(!out.exists());
    }
    // Renaming over a FIFO or a device would replace it: refused.
    let fifo = dir.join("fifo.png");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success())
    {
        let r = try_render(&scene, &fifo, &[]);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains("not a regular file"), "{}", stderr(&r));
        let r = run(&["check", fifo.to_str().unwrap()]);
        assert_eq!(r.status.code(), Some(2), "a FIFO is not a scene");
    }
}

#[test]
fn flag_values_below_their_minimum_say_so() {
    let dir = scratch("bad_flag_values");
    let scene = write(&dir, "ok.toml", &base());
    let s = scene.to_str().unwrap();
    let out = dir.join("x.png");
    for (flags, says) in [
        (&["--width", "-5"][..], "must be ≥ 1, found -5"),
        (&["--height", "0"][..], "must be ≥ 1, found 0"),
        (&["--spp", "-1"][..], "must be ≥ 1, found -1"),
        (&["--threads", "0"][..], "must be ≥ 1, found 0"),
        (&["--max-depth", "-2"][..], "must be ≥ 0, found -2"),
        (&["--aa-max-level", "9"][..], "must be ≤ 8, found 9"),
        (&["--seed", "-1"][..], "must be ≥ 0, found -1"),
        (
            &["--min-weight", "-0.5"][..],
            "--min-weight must be a finite number ≥ 0",
        ),
        (&["--width", "abc"][..], "is not a whole number"),
    ] {
        let r = try_render(&scene, &out, flags);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(says), "{flags:?}: {err}");
        assert!(!err.contains("-- -"), "{flags:?}: no `-- -5` tip: {err}");
        assert!(!out.exists());
    }
    for cmd in ["compare", "study"] {
        let r = run(&[
            cmd,
            s,
            "-o",
            dir.join(cmd).to_str().unwrap(),
            "--width",
            "-5",
        ]);
        assert_eq!(r.status.code(), Some(2));
        assert!(
            stderr(&r).contains("must be ≥ 1, found -5"),
            "{cmd}: {}",
            stderr(&r)
        );
    }
}
