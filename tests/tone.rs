//! `--exposure` and `--tonemap` (and the `[render]` keys): PNG bytes against the closed forms
//! of each curve, the default PNG unchanged, EXR pixels untouched, `illum merge` applying the
//! tiles' recorded transform, and bad values refused with exit 2.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// Every pixel is a camera ray that misses: the background, exactly.
const BACKGROUND: [f64; 3] = [0.25, 1.0, 3.0];

fn scene(dir: &Path, render_keys: &str) -> PathBuf {
    write(
        dir,
        "s.toml",
        &format!(
            "[render]\nwidth = 4\nheight = 2\nbackground = {BACKGROUND:?}\n{render_keys}\n\
             [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n"
        ),
    )
}

/// The 8-bit sRGB encode (IEC 61966-2-1) of a linear value, in f64.
fn srgb8(v: f64) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5).floor() as u8
}

fn reinhard(x: f64) -> f64 {
    x / (1.0 + x)
}

fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// Every pixel of a PNG, which must all be one colour.
fn colour(png: &Path) -> [u8; 3] {
    let img = read_png(png);
    let first = img.get_pixel(0, 0).0;
    assert!(
        img.pixels().all(|p| p.0 == first),
        "{}: one colour",
        png.display()
    );
    first
}

#[test]
fn png_bytes_follow_each_curve_in_closed_form() {
    let dir = scratch("tone_curves");
    let s = scene(&dir, "");
    type Curve = fn(f64) -> f64;
    // (flags, curve, exposure, bytes worked out by hand from the formulas below).
    let cases: [(&[&str], Curve, f64, [u8; 3]); 7] = [
        // sRGB(0.25) = 137.46 → 137; 1 and 3 clamp to 255.
        (&[], |x| x.min(1.0), 0.0, [137, 255, 255]),
        // 2^1 · 0.25 = 0.5 → 187.516 → 188.
        (&["--exposure", "1"], |x| x.min(1.0), 1.0, [188, 255, 255]),
        (&["--exposure", "-1"], |x| x.min(1.0), -1.0, [99, 188, 255]),
        // x/(1+x): 0.2, 0.5, 0.75.
        (&["--tonemap", "reinhard"], reinhard, 0.0, [124, 188, 225]),
        // 2x/(1+2x): 1/3, 2/3, 6/7.
        (
            &["--tonemap", "reinhard", "--exposure", "1"],
            reinhard,
            1.0,
            [156, 213, 238],
        ),
        // Narkowicz: 0.25 → 0.3864, 1 → 2.54/3.16 = 0.8038, 3 → 0.9560.
        (&["--tonemap", "aces"], aces, 0.0, [165, 232, 250]),
        (
            &["--tonemap", "aces", "--exposure", "-1"],
            aces,
            -1.0,
            [115, 206, 241],
        ),
    ];
    for (i, (flags, curve, ev, want)) in cases.iter().enumerate() {
        let closed = BACKGROUND.map(|c| srgb8(curve(c * 2f64.powf(*ev))));
        assert_eq!(&closed, want, "{flags:?}: the hand-worked bytes");
        let out = dir.join(format!("c{i}.png"));
        render(&s, &out, flags);
        assert_eq!(colour(&out), *want, "{flags:?}");
    }
}

#[test]
fn the_render_keys_equal_the_flags_and_the_default_png_is_unchanged() {
    let dir = scratch("tone_keys");
    let s = scene(&dir, "exposure = 1.0\ntonemap = \"reinhard\"");
    render(&s, &dir.join("keys.png"), &[]);
    assert_eq!(colour(&dir.join("keys.png")), [156, 213, 238]);
    // Flags override the keys.
    render(
        &s,
        &dir.join("flags.png"),
        &["--exposure", "0", "--tonemap", "none"],
    );
    let plain = scene(&dir, "");
    render(&plain, &dir.join("plain.png"), &[]);
    assert_eq!(
        std::fs::read(dir.join("flags.png")).unwrap(),
        std::fs::read(dir.join("plain.png")).unwrap(),
        "exposure 0 and no curve: the default PNG, byte for byte"
    );
    assert_eq!(colour(&dir.join("plain.png")), [137, 255, 255]);
}

#[test]
fn exr_pixels_stay_linear_and_the_header_records_the_transform() {
    let dir = scratch("tone_exr");
    let s = scene(&dir, "");
    render(&s, &dir.join("plain.exr"), &[]);
    render(
        &s,
        &dir.join("toned.exr"),
        &["--tonemap", "aces", "--exposure", "2.5"],
    );
    let (_, _, plain) = read_exr(&dir.join("plain.exr"));
    let (_, _, toned) = read_exr(&dir.join("toned.exr"));
    assert_eq!(bits(&plain), bits(&toned), "EXR pixels are not tone mapped");
    assert_eq!(plain[0], BACKGROUND.map(|c| c as f32));
    let meta = exr::meta::MetaData::read_from_file(dir.join("toned.exr"), false).unwrap();
    let text = |k: &str| {
        let h = &meta.headers[0];
        let attributes = h
            .own_attributes
            .other
            .iter()
            .chain(&h.shared_attributes.other);
        match attributes.into_iter().find(|(n, _)| *n == k) {
            Some((_, exr::meta::attribute::AttributeValue::Text(t))) => t.to_string(),
            other => panic!("{k}: {other:?}"),
        }
    };
    assert_eq!(text("illum:tonemap"), "aces");
    assert_eq!(text("illum:exposure"), "2.5");
}

#[test]
fn merge_applies_the_recorded_transform_to_a_png() {
    let dir = scratch("tone_merge");
    let s = scene(&dir, "");
    let flags = ["--tonemap", "reinhard", "--exposure", "1"];
    let mut tiles = Vec::new();
    for i in 0..2 {
        let t = dir.join(format!("t{i}.exr"));
        let tile = format!("{i}/2");
        let mut f = flags.to_vec();
        f.extend(["--tile", &tile]);
        render(&s, &t, &f);
        tiles.push(t.to_str().unwrap().to_string());
    }
    let merge = |out: &Path, extra: &[&str]| {
        let mut args = vec!["merge", &tiles[0], &tiles[1], "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    merge(&dir.join("m.png"), &[]);
    render(&s, &dir.join("full.png"), &flags);
    assert_eq!(
        std::fs::read(dir.join("m.png")).unwrap(),
        std::fs::read(dir.join("full.png")).unwrap(),
        "merged PNG = the full render's PNG"
    );
    assert_eq!(colour(&dir.join("m.png")), [156, 213, 238]);
    // A flag overrides the recorded curve; the recorded exposure stays.
    merge(&dir.join("none.png"), &["--tonemap", "none"]);
    assert_eq!(colour(&dir.join("none.png")), [188, 255, 255]);
}

#[test]
fn bad_exposures_and_curves_exit_2() {
    let dir = scratch("tone_bad");
    let s = scene(&dir, "");
    for flags in [
        ["--exposure", "nan"],
        ["--exposure", "33"],
        ["--exposure", "inf"],
        ["--tonemap", "filmic"],
    ] {
        let o = try_render(&s, &dir.join("x.png"), &flags);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
    }
    for (keys, says) in [
        ("tonemap = \"filmic\"", "`render.tonemap`"),
        ("exposure = 40", "must be within ±32 stops"),
        ("exposure = \"bright\"", "`render.exposure`"),
    ] {
        let bad = scene(&dir, keys);
        let o = try_render(&bad, &dir.join("x.png"), &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{keys}: {err}");
        assert!(
            err.contains("s.toml:5:") && err.contains(says),
            "{keys}: {err}"
        );
    }
}
