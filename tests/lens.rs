//! The thin-lens camera against its closed form (Cook, Porter & Carpenter 1984; pbrt-v4
//! §5.2.3): a point on the plane of focus stays sharp, and a point at depth `z` spreads into
//! the circle of confusion, whose diameter on the film in pixels is
//! `2·A·|1/F − 1/z| · (H/2) / tan(fov_y/2)` for aperture radius `A`, focus distance `F` and
//! an image `H` pixels high. Bad lens input is a located error, exit 2.
//!
//! The spots are small spheres lit only by an ambient term (a flat 1 on black). A spot's size is
//! measured by its second moment about its centroid: blurring convolves the sharp image with
//! the uniform disk of confusion, and under convolution second moments add, a disk of radius
//! `R` contributing `R²/2`. So the circle's radius is `√(2·(M_lens − M_pinhole))`, whatever the
//! sphere's own image and the pixel filter add to both.

mod common;
use common::*;

const W: usize = 64;
const H: usize = 64;
const FOV_Y: f64 = 30.0;
const APERTURE: f64 = 0.25;
const FOCUS: f64 = 4.0;
/// The spot off focus: a sphere on the axis at depth `NEAR`.
const NEAR: f64 = 2.0;
/// The spot in focus: a sphere at depth `FOCUS`, `FOCUS_X` right of the axis.
const FOCUS_X: f64 = 0.8;

/// Pixels per unit of the image plane at unit distance.
fn pixels_per_unit() -> f64 {
    (H as f64 / 2.0) / (FOV_Y.to_radians() / 2.0).tan()
}

/// Two flat white spheres on black, seen by a camera at the origin looking down −z, with the
/// given `[camera]` lens lines.
fn scene(lens: &str) -> String {
    SceneText::new(W as u32, H as u32)
        .key("spp", 256)
        .key("background", [0.0; 3])
        .camera([0.0; 3], [0.0, 0.0, -1.0])
        .key("fov_y", FOV_Y)
        .line(lens)
        .point_light([0.0, 5.0, 0.0])
        .key("ambient", [1.0; 3])
        .key("diffuse", [0.0; 3])
        .key("specular", [0.0; 3])
        .phong("flat", [1.0; 3], [0.0; 3], [0.0; 3], 1.0)
        .sphere([0.0, 0.0, -NEAR], 0.035, "flat")
        .sphere([FOCUS_X, 0.0, -FOCUS], 0.07, "flat")
        .text()
}

/// Centroid `(col, row)` and second moment about it of the image's values in the square of
/// half-size `half` around `(cx, cy)`, in pixels (pixel centres at `c + 0.5`).
fn spot(px: &[[f32; 3]], (cx, cy): (f64, f64), half: f64) -> ((f64, f64), f64) {
    let cells = || {
        (0..H)
            .flat_map(move |r| (0..W).map(move |c| (c, r)))
            .filter(move |&(c, r)| {
                (c as f64 + 0.5 - cx).abs() <= half && (r as f64 + 0.5 - cy).abs() <= half
            })
    };
    let value = |(c, r): (usize, usize)| f64::from(px[r * W + c][0]);
    let (mut sum, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for cell in cells() {
        let v = value(cell);
        sum += v;
        sx += v * (cell.0 as f64 + 0.5);
        sy += v * (cell.1 as f64 + 0.5);
    }
    assert!(sum > 1.0, "the spot near ({cx}, {cy}) is missing");
    let (mx, my) = (sx / sum, sy / sum);
    let m2 = cells()
        .map(|cell| {
            let (dx, dy) = (cell.0 as f64 + 0.5 - mx, cell.1 as f64 + 0.5 - my);
            value(cell) * (dx * dx + dy * dy)
        })
        .sum::<f64>()
        / sum;
    ((mx, my), m2)
}

/// Renders `scene(lens)` in `dir` as `name`.
fn render_lens(dir: &std::path::Path, name: &str, lens: &str) -> Vec<[f32; 3]> {
    let path = write(dir, &format!("{name}.toml"), &scene(lens));
    let out = dir.join(format!("{name}.exr"));
    render(&path, &out, &[]);
    let (w, h, px) = read_exr(&out);
    assert_eq!((w, h), (W, H));
    assert!(px.iter().flatten().all(|v| v.is_finite()));
    px
}

#[test]
fn focus_stays_sharp_and_the_blur_is_the_circle_of_confusion() {
    let dir = scratch("lens_focus");
    let pinhole = render_lens(&dir, "pinhole", "");
    let lens = render_lens(
        &dir,
        "lens",
        &format!("aperture_radius = {APERTURE:?}\nfocus_distance = {FOCUS:?}"),
    );
    let scale = pixels_per_unit();
    let centre = (W as f64 / 2.0, H as f64 / 2.0);
    let focused = (centre.0 + FOCUS_X / FOCUS * scale, centre.1);

    // In focus: the same spot as the pinhole's, where the pinhole puts it.
    let (pin_at, pin_m2) = spot(&pinhole, focused, 6.0);
    let (lens_at, lens_m2) = spot(&lens, focused, 6.0);
    let moved = ((lens_at.0 - pin_at.0).powi(2) + (lens_at.1 - pin_at.1).powi(2)).sqrt();
    let (pin_r, lens_r) = ((2.0 * pin_m2).sqrt(), (2.0 * lens_m2).sqrt());
    println!(
        "in focus: pinhole spot at ({:.3}, {:.3}) radius {pin_r:.3} px, lens spot at ({:.3}, \
         {:.3}) radius {lens_r:.3} px (expected at ({:.3}, {:.3}))",
        pin_at.0, pin_at.1, lens_at.0, lens_at.1, focused.0, focused.1
    );
    assert!((pin_at.0 - focused.0).abs() < 0.5 && (pin_at.1 - focused.1).abs() < 0.5);
    assert!(moved < 1.0, "the focused spot moved {moved} px");
    assert!(
        (lens_r - pin_r).abs() < 1.0,
        "the focused spot grew from {pin_r} to {lens_r} px"
    );

    // Off focus: the blur is the thin-lens circle of confusion.
    let coc_diameter = 2.0 * APERTURE * (1.0 / FOCUS - 1.0 / NEAR).abs() * scale;
    let (_, near_pin) = spot(&pinhole, centre, 14.0);
    let (near_at, near_lens) = spot(&lens, centre, 14.0);
    let measured = 2.0 * (2.0 * (near_lens - near_pin)).sqrt();
    let err = measured / coc_diameter - 1.0;
    println!(
        "off focus (depth {NEAR}, focus {FOCUS}, aperture {APERTURE}): circle of confusion \
         {coc_diameter:.3} px, measured {measured:.3} px ({:+.2} %), centroid ({:.3}, {:.3})",
        100.0 * err,
        near_at.0,
        near_at.1
    );
    assert!(
        err.abs() < 0.10,
        "blur diameter off by {:.1} %",
        100.0 * err
    );
    assert!((near_at.0 - centre.0).abs() < 0.5 && (near_at.1 - centre.1).abs() < 0.5);
}

#[test]
fn a_zero_aperture_is_the_pinhole_bit_for_bit() {
    let dir = scratch("lens_zero");
    let pinhole = render_lens(&dir, "plain", "");
    let zero = render_lens(&dir, "zero", "aperture_radius = 0.0\nfocus_distance = 3.0");
    assert_eq!(bits(&pinhole), bits(&zero));
    // The flags give the lens of the scene keys, on one thread the bits of all.
    let path = write(&dir, "flags.toml", &scene(""));
    let out = dir.join("flags.exr");
    render(
        &path,
        &out,
        &[
            "--threads",
            "1",
            "--aperture-radius",
            &APERTURE.to_string(),
            "--focus-distance",
            &FOCUS.to_string(),
        ],
    );
    let keyed = render_lens(
        &dir,
        "keyed",
        &format!("aperture_radius = {APERTURE:?}\nfocus_distance = {FOCUS:?}"),
    );
    assert_eq!(bits(&read_exr(&out).2), bits(&keyed));
    assert_ne!(bits(&keyed), bits(&pinhole));
}

#[test]
fn bad_lens_input_is_a_located_error() {
    let dir = scratch("lens_bad");
    let out = dir.join("never.exr");
    for (name, lines, key, says) in [
        (
            "negative",
            "aperture_radius = -0.1\nfocus_distance = 2.0",
            "aperture_radius",
            "must be ≥ 0",
        ),
        (
            "no focus",
            "aperture_radius = 0.1",
            "aperture_radius",
            "needs `focus_distance`",
        ),
        (
            "zero focus",
            "aperture_radius = 0.1\nfocus_distance = 0.0",
            "focus_distance",
            "must be > 0",
        ),
    ] {
        let text = scene(lines);
        let path = write(&dir, &format!("{}.toml", name.replace(' ', "_")), &text);
        let o = try_render(&path, &out, &["--quiet"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        let line = text[..text.find(&format!("{key} =")).unwrap()]
            .matches('\n')
            .count()
            + 1;
        let at = format!("{}:{line}:", path.display());
        assert!(err.contains(&at), "{name}: must name {at}: {err}");
        assert!(err.contains(&format!("`camera.{key}`")), "{name}: {err}");
        assert!(err.contains(says), "{name}: must say {says:?}: {err}");
    }
    let path = write(&dir, "ok.toml", &scene(""));
    for (flags, says) in [
        (
            &["--aperture-radius", "-1"][..],
            "--aperture-radius must be",
        ),
        (&["--aperture-radius", "0.1"][..], "needs a focus distance"),
        (
            &["--aperture-radius", "0.1", "--focus-distance", "0"][..],
            "--focus-distance must be",
        ),
        (&["--focus-distance", "-2"][..], "--focus-distance must be"),
    ] {
        let o = try_render(&path, &out, flags);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(says), "{flags:?}: {err}");
    }
    assert!(!out.exists());
}

#[test]
fn adaptive_aa_with_a_lens_takes_the_fixed_samples() {
    let dir = scratch("lens_adaptive");
    let lens = format!("aperture_radius = {APERTURE:?}\nfocus_distance = {FOCUS:?}");
    let path = write(&dir, "lens.toml", &scene(&lens));
    let (fixed, adaptive) = (dir.join("fixed.exr"), dir.join("adaptive.exr"));
    render(&path, &fixed, &["--spp", "4", "--aa", "fixed"]);
    render(&path, &adaptive, &["--spp", "4", "--aa", "adaptive"]);
    assert_eq!(bits(&read_exr(&fixed).2), bits(&read_exr(&adaptive).2));
    let o = run(&[
        "check",
        path.to_str().unwrap(),
        "--aa",
        "adaptive",
        "--spp",
        "4",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("the thin lens takes spp = 4 samples in every pixel"),
        "{out}"
    );
    assert!(
        out.contains("camera: perspective, thin lens: aperture_radius 0.25, focus_distance 4"),
        "{out}"
    );
}
