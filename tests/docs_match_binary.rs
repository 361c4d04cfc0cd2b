//! README says what the binary does: its `--stats` keys and EXR header attributes are the ones
//! the binary writes (a key added without documentation fails here), and its GNU parallel
//! example runs as written and merges into the full render byte for byte.

mod common;
use common::*;
use std::collections::BTreeSet;
use std::path::Path;

fn scene_text() -> String {
    SceneText::new(24, 20)
        .key("integrator", "whitted")
        .key("spp", 2)
        .camera([0.0, 1.0, 4.0], [0.0, 0.5, 0.0])
        .point_light([2.0, 4.0, 3.0])
        .key("ambient", [0.1; 3])
        .phong("red", [0.8, 0.1, 0.1], [0.8, 0.1, 0.1], [0.6; 3], 40.0)
        .phong("floor", [0.5; 3], [0.6; 3], [0.0; 3], 1.0)
        .key("reflect", [0.3; 3])
        .sphere([0.0, 0.6, 0.0], 0.6, "red")
        .plane([0.0, 1.0, 0.0], 0.0, "floor")
        .text()
}

fn readme() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md")
}

/// The paragraph of README that starts with `start`.
fn paragraph(readme: &str, start: &str) -> String {
    let from = readme
        .find(start)
        .unwrap_or_else(|| panic!("README has no paragraph starting {start:?}"));
    let rest = &readme[from..];
    rest[..rest.find("\n\n").unwrap_or(rest.len())].to_string()
}

/// The `backticked` words of `text` made only of the characters `allowed` accepts.
fn backticked(text: &str, allowed: impl Fn(char) -> bool) -> BTreeSet<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| !w.is_empty() && w.chars().all(&allowed))
        .map(String::from)
        .collect()
}

/// Every key of a JSON document: objects' keys, and those of each array's objects.
fn json_keys(v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                out.insert(k.clone());
                json_keys(v, out);
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|i| json_keys(i, out)),
        _ => {}
    }
}

#[test]
fn readme_lists_every_stats_key_the_binary_writes() {
    let dir = scratch("docs_stats_keys");
    let scene = write(&dir, "s.toml", &scene_text());
    let (_, _, _, stats) = render_exr_stats(&dir, &scene, "s", &[]);
    let mut written = BTreeSet::new();
    json_keys(&stats, &mut written);
    let documented = backticked(&paragraph(&readme(), "`--stats` writes JSON:"), |c| {
        c.is_ascii_lowercase() || c == '_'
    });
    let missing: Vec<&String> = written.difference(&documented).collect();
    assert!(
        missing.is_empty(),
        "README's --stats list lacks {missing:?}"
    );
    // The values of `bvh.layout` are documented beside the keys; nothing else may be listed
    // that the binary does not write.
    let layouts = ["wide", "binary", "linear", "empty"];
    let stale: Vec<&String> = documented
        .difference(&written)
        .filter(|k| !layouts.contains(&k.as_str()))
        .collect();
    assert!(
        stale.is_empty(),
        "README lists keys the binary does not write: {stale:?}"
    );
}

/// The `illum:*` text attributes of an EXR file.
fn exr_keys(p: &Path) -> BTreeSet<String> {
    let meta = exr::meta::MetaData::read_from_file(p, false).expect("readable EXR header");
    meta.headers
        .iter()
        .flat_map(|h| {
            h.own_attributes
                .other
                .keys()
                .chain(h.shared_attributes.other.keys())
        })
        .map(|k| k.to_string())
        .filter(|k| k.starts_with("illum:"))
        .collect()
}

#[test]
fn readme_lists_every_exr_header_attribute_the_binary_writes() {
    let dir = scratch("docs_exr_keys");
    let scene = write(&dir, "s.toml", &scene_text());
    let out = dir.join("h.exr");
    // A sample slice (all of the one sample) so that `illum:spp_range` is written too.
    render(&scene, &out, &["--header-timings", "--spp-range", "0..1"]);
    let mut written = exr_keys(&out);
    assert!(written.contains("illum:seconds") && written.contains("illum:aa_threshold"));
    // `illum:partial` is written only by an interrupted `--partial` render.
    written.extend(
        illum_render::exr_header::PER_FILE
            .iter()
            .map(|k| k.to_string()),
    );
    let text = readme();
    let start = "**EXR header.**";
    let from = text.find(start).expect("README's EXR header paragraph");
    let rest = &text[from..];
    let documented = backticked(&rest[..rest.find("\n\n").unwrap_or(rest.len())], |c| {
        c.is_ascii_lowercase() || c == '_' || c == ':'
    });
    let documented: BTreeSet<String> = documented
        .into_iter()
        .filter(|k| k.starts_with("illum:"))
        .collect();
    assert_eq!(
        written, documented,
        "README's EXR header list against the binary's"
    );
}

/// Whether a program is on the PATH.
fn on_path(program: &str) -> bool {
    std::process::Command::new(program)
        .arg("--version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok()
}

#[test]
fn the_readme_gnu_parallel_example_merges_into_the_full_render() {
    let text = readme();
    let intro = text
        .find("GNU parallel, 16 tiles")
        .expect("README's GNU parallel example");
    let commands: Vec<String> = text[intro..]
        .lines()
        .skip_while(|l| !l.starts_with("    "))
        .take_while(|l| l.starts_with("    "))
        .map(|l| l.trim().to_string())
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    assert!(commands[0].starts_with("parallel illum render scene.toml"));
    assert!(commands[1].starts_with("illum merge "));
    if !on_path("parallel") {
        println!("GNU parallel is not installed (.ci/run installs it): skipping the run");
        return;
    }
    let dir = scratch("docs_gnu_parallel");
    write(&dir, "scene.toml", &scene_text());
    let bin = Path::new(env!("CARGO_BIN_EXE_illum")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for c in &commands {
        let o = std::process::Command::new("sh")
            .args(["-c", c])
            .current_dir(&dir)
            .env("PATH", &path)
            // GNU parallel keeps its state (the citation notice's marker) in $PARALLEL_HOME: a
            // scratch one leaves the user's alone.
            .env("PARALLEL_HOME", dir.join(".parallel"))
            .stdin(std::process::Stdio::null())
            .output()
            .expect("sh runs");
        assert!(o.status.success(), "{c}: {}", stderr(&o));
    }
    let full = dir.join("full.exr");
    render(&dir.join("scene.toml"), &full, &[]);
    let frame = std::fs::read(dir.join("frame.exr")).expect("the merged frame");
    assert_eq!(
        frame,
        std::fs::read(&full).unwrap(),
        "merged frame = full render"
    );
}
