//! Image textures end to end: OBJ `vt` and MTL `map_Kd` onto the film, texel for texel;
//! scene-material textures with the planar mapping; errors that name the line asking for a
//! texture; a real textured asset from Debian's `assimp-testmodels` when it is installed.

mod common;

use common::{
    SceneText, read_exr, read_png, read_stats, render, scratch, stderr, try_render, write,
};
use std::path::Path;

/// The 4×4 grid's colour at column `i`, row `j` (row 0 at the top of the image).
fn grid_colour(i: u32, j: u32) -> [u8; 3] {
    [
        (20 + 70 * i) as u8,
        (20 + 70 * j) as u8,
        (230 - 35 * (i + j)) as u8,
    ]
}

fn write_grid(path: &Path) {
    let mut img = image::RgbImage::new(4, 4);
    for (i, j, px) in img.enumerate_pixels_mut() {
        px.0 = grid_colour(i, j);
    }
    img.save(path).unwrap();
}

/// The sRGB decode (IEC 61966-2-1).
fn linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A unit quad in z = 0 with `vt` = its (x, y): v up, as OBJ defines it.
const QUAD_OBJ: &str = "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                        vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl grid\nf 1/1 2/2 3/3 4/4\n";

/// 60×60 pixels over the quad, 15 pixels a texel, so texel centres fall on pixel centres
/// (pixel 15·i + 7); lit head-on by a white directional light: the pixel is kd × texel.
fn quad_scene(dir: &Path) -> std::path::PathBuf {
    let scene = SceneText::new(60, 60)
        .orthographic_camera([0.5, 0.5, 5.0], [0.5, 0.5, 0.0], 1.0)
        .directional_light([0.0, 0.0, -1.0])
        .table("[[object]]\nkind = \"mesh\"\npath = \"quad.obj\"");
    write(dir, "quad.obj", QUAD_OBJ);
    write(dir, "scene.toml", &scene.text())
}

#[test]
fn obj_quad_renders_every_texel_centre_in_its_colour_with_v_up() {
    let dir = scratch("texture-quad");
    write_grid(&dir.join("grid.png"));
    write(
        &dir,
        "quad.mtl",
        "newmtl grid\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nmap_Kd grid.png\n",
    );
    let scene = quad_scene(&dir);
    let png = dir.join("quad.png");
    let exr = dir.join("quad.exr");
    render(&scene, &png, &[]);
    render(&scene, &exr, &[]);
    let img = read_png(&png);
    let (w, _, px) = read_exr(&exr);
    for j in 0..4 {
        for i in 0..4 {
            let (x, y) = (15 * i + 7, 15 * j + 7);
            let want = grid_colour(i, j);
            let got = img.get_pixel(x, y).0;
            for c in 0..3 {
                assert!(
                    got[c].abs_diff(want[c]) <= 1,
                    "texel ({i}, {j}) at pixel ({x}, {y}): {got:?}, want {want:?}"
                );
                let lin = px[y as usize * w + x as usize][c];
                assert!(
                    (lin - linear(want[c])).abs() <= 1.0 / 255.0,
                    "texel ({i}, {j}) channel {c}: linear {lin}, want {}",
                    linear(want[c])
                );
            }
        }
    }
}

#[test]
fn missing_and_corrupt_textures_name_the_line_that_asked_for_them() {
    let dir = scratch("texture-errors");
    write(
        &dir,
        "quad.mtl",
        "newmtl grid\nKd 1 1 1\n\nmap_Kd .\\textures\\none.png\n",
    );
    let scene = quad_scene(&dir);
    let o = try_render(&scene, &dir.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("quad.mtl:4:"), "the MTL line: {e}");
    assert!(
        e.contains("textures/none.png"),
        "the path, separators normalised: {e}"
    );
    // A file that is not an image: an error, not a panic.
    std::fs::create_dir_all(dir.join("textures")).unwrap();
    write(&dir, "textures/none.png", "\u{89}PNG garbage");
    let o = try_render(&scene, &dir.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot read the texture"),
        "{}",
        stderr(&o)
    );
    // A scene material's texture: located at its key in the scene file.
    let text = SceneText::new(8, 8)
        .camera([0.0, 1.0, 5.0], [0.0; 3])
        .point_light([1.0, 4.0, 2.0])
        .phong("m", [0.1; 3], [0.5; 3], [0.5; 3], 10.0)
        .key("diffuse_texture", "nothing.png")
        .sphere([0.0; 3], 1.0, "m");
    let s = write(&dir, "s.toml", &text.text());
    let o = try_render(&s, &dir.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("diffuse_texture") && e.contains("nothing.png"),
        "{e}"
    );
    // Larger than the memory limit: refused by its header.
    let big = image::RgbImage::new(2048, 2048);
    big.save(dir.join("big.png")).unwrap();
    let text = text.text().replace("nothing.png", "big.png");
    let s = write(&dir, "s.toml", &text);
    let o = try_render(&s, &dir.join("o.png"), &["--max-memory", "16M"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("2048×2048 texture needs about"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_texture_named_twice_is_loaded_once_and_counted_in_stats() {
    let dir = scratch("texture-shared");
    write_grid(&dir.join("grid.png"));
    let text = SceneText::new(8, 8)
        .camera([0.0, 1.0, 5.0], [0.0; 3])
        .point_light([1.0, 4.0, 2.0])
        .phong("a", [0.1; 3], [0.5; 3], [0.5; 3], 10.0)
        .key("diffuse_texture", "grid.png")
        .phong("b", [0.1; 3], [0.5; 3], [0.5; 3], 10.0)
        .key("ambient_texture", "./grid.png")
        .sphere([0.0; 3], 1.0, "a")
        .sphere([2.0, 0.0, 0.0], 1.0, "b");
    let s = write(&dir, "s.toml", &text.text());
    let stats = dir.join("s.json");
    render(
        &s,
        &dir.join("o.png"),
        &["--stats", stats.to_str().unwrap()],
    );
    let st = read_stats(&stats);
    // One 4×4 pyramid (16 + 4 + 1 texels, 12 bytes each).
    assert_eq!(st["memory"]["texture_bytes"], 21 * 12);
}

/// The spider of assimp's test models (MilkShape 3D export, `map_Kd .\file.jpg`): five JPEG
/// textures. Rendered with and without them, the textured image must differ where the body is.
#[test]
fn assimp_spider_renders_with_its_jpeg_textures() {
    let obj = Path::new("/usr/share/assimp/models/OBJ/spider.obj");
    if !obj.exists() {
        eprintln!("skipped: install the Debian package assimp-testmodels");
        return;
    }
    let dir = scratch("texture-spider");
    let text = SceneText::new(48, 36)
        .camera([60.0, 90.0, 110.0], [20.0, 10.0, -10.0])
        .point_light([100.0, 200.0, 150.0])
        .table(format!(
            "[[object]]\nkind = \"mesh\"\npath = \"{}\"",
            obj.display()
        ));
    let s = write(&dir, "spider.toml", &text.text());
    let stats = dir.join("spider.json");
    let o = render(
        &s,
        &dir.join("spider.png"),
        &["--stats", stats.to_str().unwrap()],
    );
    assert!(!stderr(&o).contains("cannot read"), "{}", stderr(&o));
    let st = read_stats(&stats);
    let bytes = st["memory"]["texture_bytes"].as_u64().unwrap();
    // Five JPEGs (249×250, 768×768, 128×128, 250×250, 250×250), about 4/3 of 12 bytes a texel.
    assert!(
        bytes > 12 * (249 * 250 + 768 * 768 + 128 * 128 + 2 * 250 * 250),
        "{bytes}"
    );
    let textured = read_png(&dir.join("spider.png"));
    // The same mesh in one flat material.
    let flat = SceneText::new(48, 36)
        .camera([60.0, 90.0, 110.0], [20.0, 10.0, -10.0])
        .point_light([100.0, 200.0, 150.0])
        .phong("m", [0.2; 3], [0.8; 3], [0.0; 3], 1.0)
        .table(format!(
            "[[object]]\nkind = \"mesh\"\npath = \"{}\"\nmaterial = \"m\"",
            obj.display()
        ));
    let f = write(&dir, "flat.toml", &flat.text());
    render(&f, &dir.join("flat.png"), &[]);
    let flat = read_png(&dir.join("flat.png"));
    let differ = textured
        .pixels()
        .zip(flat.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 8))
        .count();
    assert!(differ > 100, "only {differ} pixels show the textures");
}

/// Aliasing energy of `img` against `reference`: the squared high-pass (each pixel minus its
/// 3×3 mean) of the error, summed over interior pixels. A blur's error is smooth and scores
/// low; aliasing (moiré, sparkle) is pixel-scale and scores high.
fn aliasing_energy(w: usize, h: usize, img: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    let err = |x: usize, y: usize| f64::from(img[y * w + x][0] - reference[y * w + x][0]);
    let mut sum = 0.0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let mut mean = 0.0;
            for dy in 0..3 {
                for dx in 0..3 {
                    mean += err(x + dx - 1, y + dy - 1);
                }
            }
            let hp = err(x, y) - mean / 9.0;
            sum += hp * hp;
        }
    }
    sum
}

/// A plane receding to the horizon under a fine checker image (2×2-texel cells, 64 texels a
/// world unit): at 1 spp, mip-mapping by the camera ray's differential leaves at most a
/// quarter of the aliasing energy that unfiltered (bilinear, full-resolution) lookups leave,
/// both measured against 256 samples per pixel of unfiltered lookups.
fn fine_checker(dir: &Path) {
    let mut img = image::GrayImage::new(64, 64);
    for (x, y, px) in img.enumerate_pixels_mut() {
        px.0 = [if (x / 2 + y / 2) % 2 == 0 { 255 } else { 0 }];
    }
    img.save(dir.join("fine.png")).unwrap();
}

/// Aliasing energy of 1-spp unfiltered and mip-mapped renders of `scene(filter, spp)` against
/// 256 spp of unfiltered lookups.
fn energies(dir: &Path, scene: impl Fn(&str, u32) -> SceneText) -> (f64, f64) {
    let exr = |filter: &str, spp: u32| {
        let s = write(
            dir,
            &format!("{filter}-{spp}.toml"),
            &scene(filter, spp).text(),
        );
        let out = dir.join(format!("{filter}-{spp}.exr"));
        render(&s, &out, &[]);
        read_exr(&out)
    };
    let (w, h, reference) = exr("bilinear", 256);
    let (_, _, unfiltered) = exr("bilinear", 1);
    let (_, _, mipmapped) = exr("mipmap", 1);
    (
        aliasing_energy(w, h, &unfiltered, &reference),
        aliasing_energy(w, h, &mipmapped, &reference),
    )
}

/// A plane receding to the horizon under a fine checker image (2×2-texel cells, 64 texels a
/// world unit): at 1 spp, mip-mapping by the camera ray's differential leaves at most a
/// quarter of the aliasing energy that unfiltered (bilinear, full-resolution) lookups leave,
/// both measured against 256 samples per pixel of unfiltered lookups.
#[test]
fn mip_mapping_quarters_the_aliasing_energy_of_unfiltered_lookups() {
    let dir = scratch("texture-mip");
    fine_checker(&dir);
    let (e_unfiltered, e_mip) = energies(&dir, |filter, spp| {
        SceneText::new(64, 48)
            .key("spp", spp)
            .camera([0.0, 1.0, 0.0], [0.0, 0.75, -4.0])
            .directional_light([0.0, -1.0, 0.0])
            .phong("floor", [0.0; 3], [1.0; 3], [0.0; 3], 1.0)
            .key("diffuse_texture", "fine.png")
            .key("texture_filter", filter)
            .plane([0.0, 1.0, 0.0], 0.0, "floor")
    });
    eprintln!("aliasing energy: unfiltered {e_unfiltered:.3}, mip-mapped {e_mip:.3}");
    assert!(e_unfiltered > 1.0, "the test scene aliases: {e_unfiltered}");
    assert!(
        e_mip <= 0.25 * e_unfiltered,
        "mip-mapped {e_mip} vs unfiltered {e_unfiltered}"
    );
}

/// The same floor seen only in a mirror ceiling (Whitted): the differentials are carried
/// through the reflection, so the mip-mapped render again leaves at most a quarter of the
/// unfiltered aliasing (were they dropped at the mirror, both would read level 0 alike).
#[test]
fn ray_differentials_are_carried_through_a_mirror() {
    let dir = scratch("texture-mirror");
    fine_checker(&dir);
    let (e_unfiltered, e_mip) = energies(&dir, |filter, spp| {
        SceneText::new(64, 48)
            .key("spp", spp)
            .key("integrator", "whitted")
            .camera([0.0, 1.0, 0.0], [0.0, 3.6, -4.0])
            .directional_light([0.0, -1.0, 0.0])
            .key("cast_shadows", false)
            .phong("floor", [0.0; 3], [1.0; 3], [0.0; 3], 1.0)
            .key("diffuse_texture", "fine.png")
            .key("texture_filter", filter)
            .phong("mirror", [0.0; 3], [0.0; 3], [0.0; 3], 1.0)
            .key("reflect", [1.0; 3])
            .plane([0.0, 1.0, 0.0], 0.0, "floor")
            .plane([0.0, -1.0, 0.0], -2.0, "mirror")
    });
    eprintln!("through a mirror: unfiltered {e_unfiltered:.3}, mip-mapped {e_mip:.3}");
    assert!(e_unfiltered > 1.0, "the test scene aliases: {e_unfiltered}");
    assert!(
        e_mip <= 0.25 * e_unfiltered,
        "mip-mapped {e_mip} vs unfiltered {e_unfiltered}"
    );
}

/// A sphere wears an image with its north pole at the top row: a 1×2 image, red above blue,
/// lights the upper half of the sphere red and the lower half blue.
#[test]
fn sphere_texture_has_the_north_pole_at_the_top_row() {
    let dir = scratch("texture-sphere");
    let mut img = image::RgbImage::new(1, 2);
    img.put_pixel(0, 0, image::Rgb([255, 0, 0]));
    img.put_pixel(0, 1, image::Rgb([0, 0, 255]));
    img.save(dir.join("poles.png")).unwrap();
    let text = SceneText::new(32, 32)
        .orthographic_camera([0.0, 0.0, 5.0], [0.0; 3], 2.2)
        .directional_light([0.0, 0.0, -1.0])
        .phong("m", [0.0; 3], [1.0; 3], [0.0; 3], 1.0)
        .key("diffuse_texture", "poles.png")
        .key("texture_wrap", "clamp")
        .sphere([0.0; 3], 1.0, "m");
    let s = write(&dir, "s.toml", &text.text());
    let out = dir.join("s.png");
    render(&s, &out, &[]);
    let img = read_png(&out);
    let top = img.get_pixel(16, 3).0;
    let bottom = img.get_pixel(16, 28).0;
    assert!(top[0] > 100 && top[2] < 30, "upper half red: {top:?}");
    assert!(
        bottom[2] > 100 && bottom[0] < 30,
        "lower half blue: {bottom:?}"
    );
}
