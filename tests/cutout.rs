//! Alpha cut-outs end to end: an OBJ quad whose MTL `map_d` is a checkerboard, in front of a
//! red plane and casting a shadow on it. Camera and shadow rays pass exactly where alpha < 0.5.

mod common;

use common::{SceneText, read_png, render, scratch, stderr, try_render, write};
use std::path::{Path, PathBuf};

/// A unit quad in z = 0 with `vt` = its (x, y), in material `cut` of `quad.mtl`.
const QUAD_OBJ: &str = "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                        vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl cut\nf 1/1 2/2 3/3 4/4\n";

/// Texel (i, j) of the 4×4 checkerboard (row 0 at the top of the image) is solid.
fn solid(i: u32, j: u32) -> bool {
    (i + j).is_multiple_of(2)
}

/// The checkerboard as RGBA whose colour is the opposite of its alpha, so that a reader of
/// the colour channel would cut out the complement.
fn write_rgba_checker(path: &Path) {
    let mut img = image::RgbaImage::new(4, 4);
    for (i, j, px) in img.enumerate_pixels_mut() {
        let (c, a) = if solid(i, j) { (0, 255) } else { (255, 0) };
        px.0 = [c, c, c, a];
    }
    img.save(path).unwrap();
}

/// The checkerboard as one grey channel, 128 solid and 127 clear: read linearly (an sRGB
/// decode would take 128 to 0.22 and cut everything out).
fn write_grey_checker(path: &Path) {
    let mut img = image::GrayImage::new(4, 4);
    for (i, j, px) in img.enumerate_pixels_mut() {
        px.0 = [if solid(i, j) { 128 } else { 127 }];
    }
    img.save(path).unwrap();
}

/// A green quad cut by `mask`, a red plane at z = −1 behind it, a white directional light
/// along `light`; 60×60 orthographic pixels over the unit square centred at x = `centre_x`.
fn scene(dir: &Path, mask: &str, light: [f64; 3], centre_x: f64) -> PathBuf {
    write(dir, "quad.obj", QUAD_OBJ);
    write(
        dir,
        "quad.mtl",
        &format!("newmtl cut\nKa 0 0 0\nKd 0 1 0\nKs 0 0 0\nmap_d {mask}\n"),
    );
    let text = SceneText::new(60, 60)
        .orthographic_camera([centre_x, 0.5, 5.0], [centre_x, 0.5, 0.0], 1.0)
        .directional_light(light)
        .phong("red", [0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], 1.0)
        .plane([0.0, 0.0, 1.0], -1.0, "red")
        .table("[[object]]\nkind = \"mesh\"\npath = \"quad.obj\"");
    write(dir, "scene.toml", &text.text())
}

#[test]
fn camera_rays_see_the_plane_exactly_where_alpha_is_below_one_half() {
    let dir = scratch("cutout-camera");
    write_rgba_checker(&dir.join("alpha.png"));
    let s = scene(&dir, "alpha.png", [0.0, 0.0, -1.0], 0.5);
    let png = dir.join("o.png");
    render(&s, &png, &[]);
    let img = read_png(&png);
    for j in 0..4 {
        for i in 0..4 {
            // Texel centres on pixel centres (15 pixels a texel), and a pixel beside each
            // texel's corner: the cut follows the texel edges.
            for (x, y) in [(15 * i + 7, 15 * j + 7), (15 * i + 1, 15 * j + 13)] {
                let want = if solid(i, j) {
                    [0, 255, 0]
                } else {
                    [255, 0, 0]
                };
                // The red behind a clear texel is lit: its shadow ray passed the quad too.
                assert_eq!(
                    img.get_pixel(x, y).0,
                    want,
                    "texel ({i}, {j}), pixel ({x}, {y})"
                );
            }
        }
    }
}

#[test]
fn the_shadow_on_the_plane_is_cut_the_same_way() {
    let dir = scratch("cutout-shadow");
    write_grey_checker(&dir.join("alpha.png"));
    // Light along (1, 0, −1): the quad's texel at x falls on the plane (z = −1) at x + 1. The
    // camera sees only the plane's x ∈ [1, 2], where the quad's shadow lies.
    let s = scene(&dir, "alpha.png", [1.0, 0.0, -1.0], 1.5);
    let png = dir.join("o.png");
    render(&s, &png, &[]);
    let img = read_png(&png);
    // The plane lit at 45°: diffuse cos 45° = 0.7071, sRGB-encoded.
    let lit = (255.0 * (1.055 * 0.5f64.sqrt().powf(1.0 / 2.4) - 0.055)).round() as u8;
    for j in 0..4 {
        for i in 0..4 {
            let (x, y) = (15 * i + 7, 15 * j + 7);
            let want = if solid(i, j) { [0, 0, 0] } else { [lit, 0, 0] };
            let got = img.get_pixel(x, y).0;
            assert!(
                got[0].abs_diff(want[0]) <= 1 && got[1..] == want[1..],
                "shadow of texel ({i}, {j}) at pixel ({x}, {y}): {got:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn a_missing_alpha_image_names_the_mtl_line_and_a_mesh_without_vt_warns() {
    let dir = scratch("cutout-errors");
    let s = scene(&dir, "masks\\none.png", [0.0, 0.0, -1.0], 0.5);
    let o = try_render(&s, &dir.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("quad.mtl:5:") && e.contains("map_d"), "{e}");
    assert!(e.contains("masks/none.png"), "{e}");
    // A corrupt image: an error, not a panic.
    write(&dir, "bad.png", "\u{89}PNG garbage");
    let s = scene(&dir, "bad.png", [0.0, 0.0, -1.0], 0.5);
    let o = try_render(&s, &dir.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot read the texture"),
        "{}",
        stderr(&o)
    );
    // No `vt`: the quad stays solid, with a warning naming the `map_d` line.
    write_rgba_checker(&dir.join("alpha.png"));
    let s = scene(&dir, "alpha.png", [0.0, 0.0, -1.0], 0.5);
    write(
        &dir,
        "quad.obj",
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl cut\nf 1 2 3 4\n",
    );
    let png = dir.join("o.png");
    let o = try_render(&s, &png, &[]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("quad.mtl:5:") && e.contains("cut-out is not applied"),
        "{e}"
    );
    assert_eq!(read_png(&png).get_pixel(22, 7).0, [0, 255, 0]);
}
