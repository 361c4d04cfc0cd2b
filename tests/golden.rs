//! Every scene in `scenes/`, under each integrator, against the EXR stored for it in
//! `tests/data/golden/`: the same bits, pixel for pixel.
//!
//! The stored images are small renders (96 pixels wide, the scene's own aspect, samples and
//! seed) made by the binary itself, so a change that moves any pixel of any shipped scene —
//! a new light kind, a camera model, a faster triangle test — shows here. A new scene has no
//! reference yet: `ILLUM_BLESS=1 cargo test --test golden` writes the missing ones (and only
//! those; an existing reference is never overwritten by the test). Images listed in
//! `WITHIN_RELATIVE` may differ in their last bits but no pixel channel may move by more than
//! `RELATIVE` of its stored value.

mod common;

use common::{bits, read_exr, render, scratch};
use std::path::{Path, PathBuf};

const WIDTH: u32 = 96;
const INTEGRATORS: [&str; 3] = ["local", "whitted", "path"];

/// Images allowed to move in their last bits, each with the reason. Empty: every shipped scene
/// renders to exactly its stored bits.
const WITHIN_RELATIVE: &[(&str, &str)] = &[];
const RELATIVE: f32 = 1e-5;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenes() -> Vec<PathBuf> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    scenes
}

/// The scene's own width and height, read by the loader.
fn size(scene: &Path) -> (u32, u32) {
    let loaded = illum_scene::load_file(scene).unwrap_or_else(|e| panic!("{e}"));
    let s = &loaded.scene.settings;
    (s.width, s.height)
}

/// The largest relative change of any channel (with values under 1e-3 compared absolutely).
fn max_relative(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| {
            p.iter()
                .zip(q)
                .map(|(x, y)| (x - y).abs() / y.abs().max(1e-3))
        })
        .fold(0.0, f32::max)
}

#[test]
fn every_scene_renders_its_stored_image() {
    let scenes = scenes();
    assert!(scenes.len() >= 6, "the scenes are there");
    let golden = root().join("tests/data/golden");
    let bless = std::env::var_os("ILLUM_BLESS").is_some();
    let dir = scratch("golden");
    let mut failures = Vec::new();
    let mut checked = 0;
    for scene in &scenes {
        let stem = scene.file_stem().unwrap().to_str().unwrap();
        let (w, h) = size(scene);
        let height = ((WIDTH as f64 * h as f64 / w as f64).round() as u32).max(1);
        for integrator in INTEGRATORS {
            let name = format!("{stem}-{integrator}");
            let out = dir.join(format!("{name}.exr"));
            render(
                scene,
                &out,
                &[
                    "--width",
                    &WIDTH.to_string(),
                    "--height",
                    &height.to_string(),
                    "--integrator",
                    integrator,
                ],
            );
            let reference = golden.join(format!("{name}.exr"));
            if !reference.exists() {
                if bless {
                    std::fs::create_dir_all(&golden).unwrap();
                    std::fs::copy(&out, &reference).unwrap();
                    eprintln!("wrote {}", reference.display());
                } else {
                    failures.push(format!(
                        "{name}: no stored image {} (ILLUM_BLESS=1 cargo test --test golden writes it)",
                        reference.display()
                    ));
                }
                continue;
            }
            let (rw, rh, want) = read_exr(&reference);
            let (gw, gh, got) = read_exr(&out);
            checked += 1;
            if (rw, rh) != (gw, gh) {
                failures.push(format!("{name}: {gw}×{gh}, stored {rw}×{rh}"));
                continue;
            }
            let differing = bits(&got)
                .iter()
                .zip(bits(&want))
                .filter(|(a, b)| **a != *b)
                .count();
            let moved = max_relative(&got, &want);
            eprintln!(
                "{name}: {differing} of {} pixels differ in bits, largest relative change {moved:.3e}",
                got.len()
            );
            let tolerated = WITHIN_RELATIVE.iter().any(|(n, _)| *n == name);
            if differing > 0 && !tolerated {
                failures.push(format!(
                    "{name}: {differing} pixels differ from the stored bits (largest relative change {moved:.3e})"
                ));
            } else if moved > RELATIVE {
                failures.push(format!(
                    "{name}: a channel moved by {moved:.3e} relative (> {RELATIVE:e})"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(bless || checked == scenes.len() * INTEGRATORS.len());
}
