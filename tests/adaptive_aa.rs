//! Adaptive anti-aliasing (Whitted 1980): corners first, subdivision only at edges, the pixel the
//! area-weighted average of its leaf squares; deterministic whatever the thread count.

mod common;
use common::*;

const W: usize = 64;
const H: usize = 48;

/// An orthographic view (8/3 × 2 world units) of a white rectangle `x ≤ edge_x` on black; the rectangle is two triangles, so its only edge in view is the vertical `x = edge_x`.
fn edge_scene(edge_x: f64) -> String {
    SceneText::new(W as u32, H as u32)
        .orthographic_camera([0.0, 0.0, 5.0], [0.0; 3], 2.0)
        .directional_light([0.0, 0.0, -1.0])
        .key("ambient", [1.0; 3])
        .key("diffuse", [0.0; 3])
        .key("specular", [0.0; 3])
        .phong("white", [1.0; 3], [0.0; 3], [0.0; 3], 1.0)
        .triangle(
            [
                [-10.0, -10.0, 0.0],
                [edge_x, -10.0, 0.0],
                [edge_x, 10.0, 0.0],
            ],
            "white",
        )
        .triangle(
            [[-10.0, -10.0, 0.0], [edge_x, 10.0, 0.0], [-10.0, 10.0, 0.0]],
            "white",
        )
        .text()
}

/// World x of film column position `fx` (README "Camera": half height 1, aspect W/H).
fn world_x(fx: f64) -> f64 {
    (2.0 * fx / W as f64 - 1.0) * (W as f64 / H as f64)
}

/// Tiles of 16×16 each trace their own (w+1)×(h+1) corner grid.
fn corner_samples() -> u64 {
    let tiles_x = W.div_ceil(16);
    let tiles_y = H.div_ceil(16);
    (tiles_x * tiles_y * 17 * 17) as u64
}

#[test]
fn a_flat_image_needs_no_subdivision() {
    let dir = scratch("aa_flat");
    // The edge lies far outside the view: the image is one colour.
    let path = write(&dir, "flat.toml", &edge_scene(50.0));
    let (_, _, px, st) = render_exr_stats(&dir, &path, "flat", &["--aa", "adaptive"]);
    assert!(px.iter().all(|p| *p == [1.0; 3]));
    assert_eq!(st["aa"], "adaptive");
    assert_eq!(st["aa_extra_samples"], 0, "no edge: no extra samples");
    assert_eq!(st["aa_subdivided_pixels"], 0);
    assert_eq!(st["aa_corner_samples"], corner_samples());
    assert_eq!(st["samples"], corner_samples());
}

#[test]
fn an_edge_is_subdivided_and_the_pixel_is_the_covered_area() {
    let dir = scratch("aa_edge");
    let col = 20usize;
    let frac = 0.3; // the edge crosses pixel column 20 at 30 % of its width
    let path = write(&dir, "edge.toml", &edge_scene(world_x(col as f64 + frac)));
    for level in [0u32, 1, 2, 3, 5] {
        let l = level.to_string();
        let (_, _, px, st) = render_exr_stats(
            &dir,
            &path,
            &format!("edge{level}"),
            &["--aa", "adaptive", "--aa-max-level", &l],
        );
        // Leaf squares of side 2^-L: those wholly inside count 1, the one column the edge
        // crosses counts ½ (two corners in, two out), so |pixel − coverage| ≤ 2^-(L+1).
        let tolerance = 0.5f64.powi(level as i32 + 1) + 1e-6;
        for row in 0..H {
            for c in 0..W {
                let want = if c < col {
                    1.0
                } else if c == col {
                    frac
                } else {
                    0.0
                };
                let got = f64::from(px[row * W + c][0]);
                assert!(
                    (got - want).abs() <= tolerance,
                    "level {level}: pixel ({c},{row}) = {got}, coverage {want}"
                );
            }
        }
        // Only the edge pixels split: at level k the 2^k squares of the column the edge crosses
        // split again, 5 new samples each, so 5·(2^L − 1) per pixel; nothing else is touched.
        let extra = st["aa_extra_samples"].as_u64().unwrap();
        assert_eq!(extra, H as u64 * 5 * ((1 << level) - 1), "level {level}");
        assert_eq!(
            st["aa_subdivided_pixels"],
            if level == 0 { 0 } else { H as u64 }
        );
        assert_eq!(st["samples"].as_u64().unwrap(), corner_samples() + extra);
    }
    // Level 3 is the default, and the estimate beats one sample per pixel (0 or 1 here).
    let (_, _, px, _) = render_exr_stats(&dir, &path, "default", &["--aa", "adaptive"]);
    assert!((f64::from(px[col][0]) - frac).abs() <= 1.0 / 16.0);
    let (_, _, fixed, st) = render_exr_stats(&dir, &path, "fixed", &[]);
    assert_eq!(fixed[col][0], 0.0, "the pixel centre misses the rectangle");
    assert_eq!(st["aa"], "fixed");
    assert_eq!(st["aa_extra_samples"], 0);
}

#[test]
fn the_threshold_decides_what_is_an_edge() {
    let dir = scratch("aa_threshold");
    let path = write(&dir, "edge.toml", &edge_scene(world_x(20.3)));
    // The edge is a jump of 1 in sRGB: no subdivision above that threshold.
    let (_, _, _, st) = render_exr_stats(
        &dir,
        &path,
        "high",
        &["--aa", "adaptive", "--aa-threshold", "1.0"],
    );
    assert_eq!(st["aa_extra_samples"], 0);
    let (_, _, _, st) = render_exr_stats(
        &dir,
        &path,
        "low",
        &["--aa", "adaptive", "--aa-threshold", "0.99"],
    );
    assert!(st["aa_extra_samples"].as_u64().unwrap() > 0);
}

#[test]
fn adaptive_aa_is_deterministic_across_thread_counts() {
    let dir = scratch("aa_threads");
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted.toml");
    let base = ["--width", "80", "--height", "60", "--aa", "adaptive"];
    let with = |t: &'static str| -> Vec<&'static str> {
        base.iter().copied().chain(["--threads", t]).collect()
    };
    let (_, _, one, s1) = render_exr_stats(&dir, &scene, "t1", &with("1"));
    let (_, _, two, s2) = render_exr_stats(&dir, &scene, "t2", &with("2"));
    let (_, _, three, _) = render_exr_stats(&dir, &scene, "t3", &with("3"));
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(s1["rays"], s2["rays"]);
    assert_eq!(s1["aa_extra_samples"], s2["aa_extra_samples"]);
    let extra = s1["aa_extra_samples"].as_u64().unwrap();
    assert!(extra > 0, "the peer scene has edges");
    assert!(
        s1["aa_subdivided_pixels"].as_u64().unwrap() < 80 * 60 / 2,
        "only edge pixels subdivide"
    );
}

#[test]
fn aa_settings_come_from_the_scene_file_and_bad_values_are_rejected() {
    let dir = scratch("aa_scene_keys");
    let text = edge_scene(world_x(20.3)).replace(
        "[render]\n",
        "[render]\naa = \"adaptive\"\naa_threshold = 0.5\naa_max_level = 2\n",
    );
    let path = write(&dir, "keys.toml", &text);
    let (_, _, _, st) = render_exr_stats(&dir, &path, "keys", &[]);
    assert_eq!(st["aa"], "adaptive");
    assert_eq!(st["aa_max_level"], 2);
    assert_eq!(
        st["aa_extra_samples"],
        H as u64 * 5 * 3,
        "level 2: 5·(2² − 1) per edge pixel"
    );
    // The flags override the file.
    let (_, _, _, st) = render_exr_stats(&dir, &path, "flags", &["--aa", "fixed"]);
    assert_eq!(st["aa_extra_samples"], 0);
    for (from, to, key) in [
        ("aa = \"adaptive\"", "aa = \"adaptiv\"", "render.aa"),
        (
            "aa_max_level = 2",
            "aa_max_level = 9",
            "render.aa_max_level",
        ),
        (
            "aa_threshold = 0.5",
            "aa_threshold = -0.5",
            "render.aa_threshold",
        ),
    ] {
        let bad = write(&dir, "bad.toml", &text.replace(from, to));
        let o = run(&["check", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{to}");
        let err = stderr(&o);
        assert!(err.contains(key), "{to}: {err}");
        assert!(err.contains("bad.toml:"), "{to}: names the file: {err}");
    }
    let o = run(&["check", path.to_str().unwrap(), "--aa-threshold", "NaN"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["check", path.to_str().unwrap(), "--aa-max-level", "9"]);
    assert_eq!(o.status.code(), Some(2));
}
