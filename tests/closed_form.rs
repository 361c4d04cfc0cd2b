//! The rendered local model against its closed form, evaluated in f64.
//!
//! An orthographic camera looks down −z at a unit sphere under a directional light. For every
//! pixel whose centre ray hits the sphere well inside the silhouette, the EXR value must equal
//! `I = ka·La + kd·Ld·max(l·n,0) + ks·Ls·S` (one light, att = 1, no shadow: a convex sphere
//! cannot shadow its own lit side) to 1e-4, for Phong and for Blinn-Phong.

mod common;
use common::*;

const W: usize = 96;
const H: usize = 72;
const VIEW_HEIGHT: f64 = 2.4;

fn scene_text() -> String {
    SceneText::new(W as u32, H as u32)
        .key("background", [0.0; 3])
        .orthographic_camera([0.0, 0.0, 5.0], [0.0; 3], VIEW_HEIGHT)
        .key("up", [0.0, 1.0, 0.0])
        .directional_light([-0.4, -0.5, -0.7])
        .key("ambient", [0.1, 0.2, 0.3])
        .key("diffuse", [0.9, 0.8, 0.7])
        .key("specular", [1.0, 0.9, 0.8])
        .phong("m", [0.3, 0.2, 0.1], [0.5, 0.6, 0.7], [0.4, 0.5, 0.6], 12.0)
        .key("blinn_exponent", 30.0)
        .sphere([0.0; 3], 1.0, "m")
        .text()
}

fn norm(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The closed form at pixel (col, row), or None outside the sphere's interior.
fn expected(col: usize, row: usize, blinn: bool) -> Option<[f64; 3]> {
    let half_h = VIEW_HEIGHT / 2.0;
    let aspect = W as f64 / H as f64;
    let x = (2.0 * (col as f64 + 0.5) / W as f64 - 1.0) * half_h * aspect;
    let y = (1.0 - 2.0 * (row as f64 + 0.5) / H as f64) * half_h;
    let rr = x * x + y * y;
    if rr > 0.95 {
        return None; // keep away from the silhouette
    }
    let n = [x, y, (1.0 - rr).sqrt()];
    let v = [0.0, 0.0, 1.0];
    let l = norm([0.4, 0.5, 0.7]);
    let (ka, kd, ks) = ([0.3, 0.2, 0.1], [0.5, 0.6, 0.7], [0.4, 0.5, 0.6]);
    let (la, ld, ls) = ([0.1, 0.2, 0.3], [0.9, 0.8, 0.7], [1.0, 0.9, 0.8]);
    let ln = dot(l, n);
    let spec = if ln <= 0.0 {
        0.0
    } else if blinn {
        let h = norm([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
        dot(n, h).max(0.0).powf(30.0)
    } else {
        let r = [
            2.0 * ln * n[0] - l[0],
            2.0 * ln * n[1] - l[1],
            2.0 * ln * n[2] - l[2],
        ];
        dot(v, r).max(0.0).powf(12.0)
    };
    Some([0, 1, 2].map(|c| ka[c] * la[c] + kd[c] * ld[c] * ln.max(0.0) + ks[c] * ls[c] * spec))
}

fn check(model: &str) {
    let dir = scratch(&format!("closed_form_{model}"));
    let scene = write(&dir, "sphere.toml", &scene_text());
    let out = dir.join("sphere.exr");
    render(&scene, &out, &["--model", model]);
    let (w, h, px) = read_exr(&out);
    assert_eq!((w, h), (W, H));
    let mut checked = 0;
    let mut worst = 0.0f64;
    let mut lit = 0;
    for row in 0..H {
        for col in 0..W {
            let Some(want) = expected(col, row, model == "blinn") else {
                continue;
            };
            let got = px[row * W + col];
            for c in 0..3 {
                let err = (f64::from(got[c]) - want[c]).abs();
                worst = worst.max(err);
                assert!(
                    err <= 1e-4,
                    "{model}: pixel ({col},{row}) channel {c}: rendered {} vs closed form {} (|Δ| = {err:e} > 1e-4)",
                    got[c],
                    want[c]
                );
            }
            if want[0] > 0.1 {
                lit += 1;
            }
            checked += 1;
        }
    }
    assert!(
        checked > 2000,
        "{model}: only {checked} interior pixels checked"
    );
    assert!(
        lit > 500,
        "{model}: the test must cover lit pixels too ({lit})"
    );
    eprintln!("{model}: {checked} pixels, worst |Δ| = {worst:e}");
}

#[test]
fn orthographic_sphere_matches_closed_form_phong() {
    check("phong");
}

#[test]
fn orthographic_sphere_matches_closed_form_blinn() {
    check("blinn");
}
