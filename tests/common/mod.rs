//! Helpers shared by the integration tests: run the real binary, read its images.
#![allow(dead_code)]

pub mod scene;
#[allow(unused_imports)] // not every test binary writes a scene
pub use scene::{SceneText, grey_object_scene, sphere_scene};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn illum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_illum"))
}

/// A fresh scratch directory under the target dir, unique per test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn run(args: &[&str]) -> Output {
    illum().args(args).output().expect("illum runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `illum render SCENE -o OUT EXTRA…`, successful or not.
pub fn try_render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// Renders `scene` to `out` with extra flags, asserting success.
pub fn render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["--quiet"];
    args.extend_from_slice(extra);
    let o = try_render(scene, out, &args);
    assert!(
        o.status.success(),
        "render of {} failed: {}",
        scene.display(),
        stderr(&o)
    );
    o
}

/// A linear RGB image read from an EXR file: (width, height, pixels row-major).
pub fn read_exr(path: &Path) -> (usize, usize, Vec<[f32; 3]>) {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![[0.0f32; 3]; res.width() * res.height()],
            )
        },
        |(w, _, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b]
        },
    )
    .expect("readable EXR");
    image.layer_data.channel_data.pixels
}

pub fn read_png(path: &Path) -> image::RgbImage {
    image::open(path).expect("readable PNG").to_rgb8()
}

/// The `--stats` JSON document at `path`.
pub fn read_stats(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("stats file written");
    serde_json::from_str(&text).expect("stats are JSON")
}

/// Renders `scene` to `<dir>/<name>.exr` with `--stats`, returning the pixels and the stats.
pub fn render_exr_stats(
    dir: &Path,
    scene: &Path,
    name: &str,
    extra: &[&str],
) -> (usize, usize, Vec<[f32; 3]>, serde_json::Value) {
    let out = dir.join(format!("{name}.exr"));
    let stats = dir.join(format!("{name}.json"));
    let mut args = vec!["--stats", stats.to_str().unwrap()];
    args.extend_from_slice(extra);
    render(scene, &out, &args);
    let (w, h, px) = read_exr(&out);
    (w, h, px, read_stats(&stats))
}

/// The bit patterns of an image's pixels, for bit-identity comparisons.
pub fn bits(px: &[[f32; 3]]) -> Vec<[u32; 3]> {
    px.iter().map(|p| p.map(f32::to_bits)).collect()
}
