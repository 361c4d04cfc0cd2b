//! The three ways to write a plane give the same plane and the same image, bit for bit.

mod common;
use common::*;

/// A floor whose plane form is `plane` (keys) and a sphere on it.
fn scene(plane: &str) -> String {
    SceneText::new(64, 48)
        .key("spp", 2)
        .camera([0.5, 3.0, 6.0], [0.0; 3])
        .key("fov_y", 50.0)
        .point_light([2.0, 5.0, 3.0])
        .key("ambient", [0.1; 3])
        .key("attenuation", [1.0, 0.05, 0.01])
        .phong("floor", [0.5; 3], [0.7; 3], [0.3; 3], 8.0)
        .line("checker = { color_a = [1.0, 0.2, 0.2], color_b = [0.2, 0.2, 1.0], size = 0.5 }")
        .phong("ball", [0.2; 3], [0.2, 0.8, 0.2], [0.5; 3], 30.0)
        .sphere([0.0, 0.8, 0.0], 0.8, "ball")
        .table(format!(
            "[[object]]\nkind = \"plane\"\n{plane}\nmaterial = \"floor\""
        ))
        .text()
}

#[test]
fn three_plane_forms_render_identical_images() {
    // A floor and a tilted plane, each written three ways with exactly representable values.
    let forms_flat = [
        "normal = [0.0, 2.0, 0.0]\noffset = 0.0",
        "equation = [0.0, 1.0, 0.0, 0.0]",
        // (p2 − p0) × (p1 − p0) = (0,0,1) × (1,0,0) = +y
        "points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]",
    ];
    // Tilted: x + 4y + 2z = 1 through (1,0,0), (0,0.25,0), (0,0,0.5).
    let forms_tilted = [
        "normal = [1.0, 4.0, 2.0]\noffset = 1.0",
        "equation = [1.0, 4.0, 2.0, -1.0]",
        // (p2 − p0) × (p1 − p0) with p0 = (1,0,0), p1 = (0,0,0.5), p2 = (0,0.25,0):
        // (−1, 0.25, 0) × (−1, 0, 0.5) = (0.125, 0.5, 0.25) = (1, 4, 2)/8
        "points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.25, 0.0]]",
    ];
    for (name, forms) in [("flat", forms_flat), ("tilted", forms_tilted)] {
        let dir = scratch(&format!("planes_{name}"));
        let mut images = Vec::new();
        for (i, form) in forms.iter().enumerate() {
            let path = write(&dir, &format!("p{i}.toml"), &scene(form));
            let out = dir.join(format!("p{i}.exr"));
            render(&path, &out, &[]);
            images.push(read_exr(&out).2);
        }
        let floor_pixels = images[0]
            .iter()
            .filter(|p| p[0] > 0.0 || p[2] > 0.0)
            .count();
        assert!(
            floor_pixels > 1000,
            "{name}: the plane must fill much of the image"
        );
        assert!(
            images[0] == images[1],
            "{name}: normal+offset and equation forms differ"
        );
        assert!(
            images[0] == images[2],
            "{name}: normal+offset and points forms differ"
        );
    }
}
