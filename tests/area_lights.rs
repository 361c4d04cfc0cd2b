//! Sphere and quad area lights against closed forms (Lambert's rectangle, the sphere's form
//! factor, the point-light limit), multiple importance sampling against each strategy alone,
//! and located errors for their keys.

mod common;
use common::*;

use illum_render::{Film, Hooks, LightSampling, RenderSettings, render};
use std::f64::consts::PI;
use std::path::Path;

/// A diffuse (or Phong) floor y = 0 seen in one pixel from `eye` looking at `at`, lit by the
/// `[[light]]` table `light`; ambient off, black background.
fn floor_scene(light: &str, eye: [f64; 3], at: [f64; 3], render: &str, ks: f64) -> String {
    format!(
        "[render]\nwidth = 1\nheight = 1\nbackground = [0.0, 0.0, 0.0]\n{render}\n\
         [camera]\neye = {eye:?}\nlook_at = {at:?}\nfov_y = 0.02\n\n\
         [[light]]\n{light}\n\n\
         [materials.floor]\nambient = [0.0, 0.0, 0.0]\ndiffuse = [0.5, 0.5, 0.5]\n\
         specular = [{ks}, {ks}, {ks}]\nshininess = 10.0\n\n\
         [[object]]\nkind = \"plane\"\nnormal = [0.0, 1.0, 0.0]\noffset = 0.0\nmaterial = \"floor\"\n"
    )
}

fn load(text: &str) -> illum_render::Scene {
    illum_scene::load_str(text, Path::new("area.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn render_with(text: &str, edit: impl FnOnce(&mut RenderSettings)) -> Film {
    let scene = load(text);
    let mut settings = scene.settings;
    edit(&mut settings);
    render(&scene.world, &scene.camera, &settings, Hooks::default()).film
}

fn pixel(text: &str) -> f64 {
    f64::from(render_with(text, |_| {}).get(0, 0).x)
}

const INTEGRATORS: [(&str, &str); 3] = [
    ("local", "integrator = \"local\"\nlight_samples = 4096"),
    (
        "path, depth 0",
        "integrator = \"path\"\nmax_depth = 0\nspp = 256\nlight_samples = 16",
    ),
    (
        "path, depth 1 (MIS)",
        "integrator = \"path\"\nmax_depth = 1\nspp = 1024\nlight_samples = 4",
    ),
];

/// A sphere of radius r centred at height d above a Lambertian floor point sends it the
/// irradiance π·L·(r/d)², so the pixel is kd·L·(r/d)² (the lecture's mapping under local).
#[test]
fn sphere_light_over_a_diffuse_plane_gives_kd_l_r2_over_d2() {
    let (r, d, radiance) = (0.5, 2.0, 3.0);
    let light = format!(
        "kind = \"sphere\"\ncenter = [0.0, {d}, 0.0]\nradius = {r}\nradiance = [{radiance}, {radiance}, {radiance}]"
    );
    let want = 0.5 * radiance * (r / d) * (r / d);
    for (name, settings) in INTEGRATORS {
        let text = floor_scene(&light, [0.0, 1.0, 3.0], [0.0; 3], settings, 0.0);
        let got = pixel(&text);
        println!("sphere light, {name}: {got:.6} vs kd·L·(r/d)² = {want:.6}");
        assert!((got / want - 1.0).abs() < 0.01, "{name}: {got} vs {want}");
    }
}

/// Lambert's polygon formula for the form factor of a quad seen from a point with normal +y:
/// `1/(2π)·Σ γ_i·(n·(v_i × v_{i+1}))/|v_i × v_{i+1}|` over its edges.
fn polygon_form_factor(p: [f64; 3], corners: [[f64; 3]; 4]) -> f64 {
    let sub = |a: [f64; 3]| [a[0] - p[0], a[1] - p[1], a[2] - p[2]];
    let norm = |a: [f64; 3]| {
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let mut sum = 0.0;
    for k in 0..4 {
        let a = norm(sub(corners[k]));
        let b = norm(sub(corners[(k + 1) % 4]));
        let c = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let gamma = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .clamp(-1.0, 1.0)
            .acos();
        sum += gamma * c[1] / len;
    }
    (sum / (2.0 * PI)).abs()
}

#[test]
fn quad_light_irradiance_is_the_polygon_formula() {
    let (c, eu, ev) = ([-0.5, 1.5, -0.75], [1.2, 0.0, 0.0], [0.0, 0.0, 0.9]);
    let radiance = 2.0;
    let light = format!(
        "kind = \"quad\"\ncorner = {c:?}\nedge_u = {eu:?}\nedge_v = {ev:?}\nradiance = [{radiance}, {radiance}, {radiance}]"
    );
    let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    let corners = [c, add(c, eu), add(add(c, eu), ev), add(c, ev)];
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.4]] {
        let ff = polygon_form_factor(p, corners);
        let want = 0.5 * radiance * ff;
        for (name, settings) in INTEGRATORS {
            let eye = [p[0], 1.0, p[2] + 3.0];
            let got = pixel(&floor_scene(&light, eye, p, settings, 0.0));
            println!("quad light at {p:?}, {name}: {got:.6} vs kd·L·F = {want:.6} (F = {ff:.6})");
            assert!(
                (got / want - 1.0).abs() < 0.01,
                "{name} at {p:?}: {got} vs {want}"
            );
        }
    }
}

/// At r/d = 0.01 a sphere light of radiance L is the point light Ld = Ls = L·r² with
/// attenuation [0, 0, 1], highlight included, under local and path.
#[test]
fn small_sphere_light_is_the_point_light_of_the_mapping() {
    let (r, d) = (0.02, 2.0);
    let radiance = 1.0 / (r * r);
    let sphere = format!(
        "kind = \"sphere\"\ncenter = [0.0, {d}, 0.0]\nradius = {r}\nradiance = [{radiance}, {radiance}, {radiance}]"
    );
    let point = format!(
        "kind = \"point\"\nposition = [0.0, {d}, 0.0]\ndiffuse = [1.0, 1.0, 1.0]\nspecular = [1.0, 1.0, 1.0]\nattenuation = [0.0, 0.0, 1.0]"
    );
    // Near the mirror direction of the light: the highlight is a third of the pixel.
    let (eye, at) = ([0.0, 2.2, 2.3], [0.0, 0.0, 1.0]);
    for (name, settings) in INTEGRATORS {
        let want = pixel(&floor_scene(&point, eye, at, settings, 0.5));
        let got = pixel(&floor_scene(&sphere, eye, at, settings, 0.5));
        println!("r/d = 0.01, {name}: sphere {got:.6}, point {want:.6}");
        assert!((got / want - 1.0).abs() < 0.01, "{name}: {got} vs {want}");
    }
}

/// relMSE of `img` against `reference`, `mean((v − ref)²/(ref + 0.01)²)` (README "Error
/// metrics").
fn rel_mse(img: &Film, reference: &Film) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for y in 0..img.height() {
        for x in 0..img.width() {
            let (a, b) = (img.get(x, y), reference.get(x, y));
            for c in 0..3 {
                let e = f64::from(a[c] - b[c]);
                sum += e * e / (f64::from(b[c]) + 0.01).powi(2);
                n += 1;
            }
        }
    }
    sum / f64::from(n)
}

/// A glossy plane under a large quad light: light sampling is poor where the narrow lobe sees
/// the light, BSDF sampling where the diffuse part does; their power-heuristic combination
/// beats both at equal samples.
#[test]
fn mis_beats_light_sampling_and_bsdf_sampling_alone() {
    let text = "[render]\nwidth = 24\nheight = 16\nintegrator = \"path\"\nmax_depth = 1\n\
         light_samples = 1\nbackground = [0.0, 0.0, 0.0]\n\
         [camera]\neye = [0.0, 1.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 50.0\n\
         [[light]]\nkind = \"quad\"\ncorner = [-2.0, 2.5, -3.0]\nedge_u = [4.0, 0.0, 0.0]\n\
         edge_v = [0.0, 0.0, 2.5]\nradiance = [1.0, 1.0, 1.0]\n\
         [materials.glossy]\nambient = [0.0, 0.0, 0.0]\ndiffuse = [0.25, 0.25, 0.25]\n\
         specular = [0.7, 0.7, 0.7]\nshininess = 200.0\n\
         [[object]]\nkind = \"plane\"\nnormal = [0.0, 1.0, 0.0]\noffset = 0.0\nmaterial = \"glossy\"\n";
    let reference = render_with(text, |s| s.spp = 4096);
    let mut errors = Vec::new();
    for strategy in [
        LightSampling::Mis,
        LightSampling::LightOnly,
        LightSampling::BsdfOnly,
    ] {
        let mut e = 0.0;
        for seed in 1..=4 {
            let img = render_with(text, |s| {
                s.spp = 4;
                s.seed = seed;
                s.light_sampling = strategy;
            });
            e += rel_mse(&img, &reference) / 4.0;
        }
        println!("{strategy:?}: relMSE {e:.5} at 4 spp");
        errors.push(e);
    }
    assert!(
        errors[0] < errors[1] && errors[0] < errors[2],
        "MIS {} vs light {} vs BSDF {}",
        errors[0],
        errors[1],
        errors[2]
    );
}

/// A camera ray and a mirror ray see the light's radiance; a sphere light's back (none) and a
/// quad's back are black.
#[test]
fn area_lights_are_seen_directly_and_in_mirrors() {
    let text = "[render]\nwidth = 1\nheight = 1\nintegrator = \"whitted\"\n\
         [camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 1.0\n\
         [[light]]\nkind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nradiance = [2.0, 3.0, 4.0]\n";
    let got = render_with(text, |_| {}).get(0, 0);
    assert_eq!(got.to_array(), [2.0, 3.0, 4.0], "seen directly");
    let mirror = "[render]\nwidth = 1\nheight = 1\nintegrator = \"whitted\"\n\
         [camera]\neye = [0.0, 1.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 1.0\n\
         [[light]]\nkind = \"quad\"\ncorner = [-5.0, 5.0, -10.0]\nedge_u = [0.0, 10.0, 0.0]\n\
         edge_v = [10.0, 0.0, 0.0]\nradiance = [1.5, 1.5, 1.5]\n\
         [materials.m]\nambient = [0.0, 0.0, 0.0]\ndiffuse = [0.0, 0.0, 0.0]\n\
         specular = [0.0, 0.0, 0.0]\nshininess = 1.0\nreflect = [0.5, 0.5, 0.5]\n\
         [[object]]\nkind = \"plane\"\nnormal = [0.0, 1.0, 0.0]\noffset = 0.0\nmaterial = \"m\"\n";
    // The quad in the plane z = −10... faces +z: (0,10,0) × (10,0,0) = (0,0,−100)? It faces −z,
    // away from the mirror: the reflection sees its back, black.
    let got = render_with(mirror, |_| {}).get(0, 0);
    assert_eq!(
        got.to_array(),
        [0.0, 0.0, 0.0],
        "the back of a quad is black"
    );
    let front = mirror.replace(
        "edge_u = [0.0, 10.0, 0.0]\nedge_v = [10.0, 0.0, 0.0]",
        "edge_u = [10.0, 0.0, 0.0]\nedge_v = [0.0, 10.0, 0.0]",
    );
    let got = render_with(&front, |_| {}).get(0, 0);
    assert_eq!(got.to_array(), [0.75, 0.75, 0.75], "kr·L in the mirror");
}

/// Each bad area-light value is an error naming the file, the line and the key, exit 2.
#[test]
fn bad_area_light_keys_are_located_errors() {
    let dir = scratch("area_bad_input");
    let base = "[camera]\neye = [0.0, 1.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[light]]\n\
         kind = \"sphere\"\ncenter = [0.0, 3.0, 0.0]\nradius = 0.5\nradiance = [1.0, 1.0, 1.0]\n";
    let quad = "[camera]\neye = [0.0, 1.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[light]]\n\
         kind = \"quad\"\ncorner = [0.0, 3.0, 0.0]\nedge_u = [1.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, 1.0]\nradiance = [1.0, 1.0, 1.0]\n";
    let cases: &[(&str, &str, &str, &str, &str)] = &[
        (
            base,
            "radius = 0.5",
            "radius = 0.0",
            "light[0].radius",
            "must be > 0",
        ),
        (
            base,
            "radius = 0.5",
            "radius = -1.0",
            "light[0].radius",
            "must be > 0",
        ),
        (
            base,
            "radiance = [1.0, 1.0, 1.0]",
            "radiance = [1.0, -1.0, 1.0]",
            "light[0].radiance",
            "must not be negative",
        ),
        (
            base,
            "radiance = [1.0, 1.0, 1.0]",
            "radiance = [1.0, 1.0, 1.0]\nsamples = 0",
            "light[0].samples",
            "at least 1 sample",
        ),
        (
            base,
            "radiance = [1.0, 1.0, 1.0]",
            "radiance = [1.0, 1.0, 1.0]\nposition = [0.0, 1.0, 0.0]",
            "light[0].position",
            "a sphere light has no `position`",
        ),
        (
            quad,
            "edge_v = [0.0, 0.0, 1.0]",
            "edge_v = [2.0, 0.0, 0.0]",
            "light[0].edge_v",
            "degenerate quad",
        ),
        (
            quad,
            "edge_v = [0.0, 0.0, 1.0]",
            "edge_v = [0.0, 0.0, 0.0]",
            "light[0].edge_v",
            "degenerate quad",
        ),
    ];
    for (i, (text, from, to, key, says)) in cases.iter().enumerate() {
        let text = text.replacen(from, to, 1);
        let path = write(&dir, &format!("case{i}.toml"), &text);
        let o = run(&["check", path.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(!err.contains("panicked"), "{to}: {err}");
        let marker = key.rsplit('.').next().unwrap();
        let at = text.find(&format!("{marker} =")).unwrap();
        let line = text[..at].matches('\n').count() + 1;
        let loc = format!("{}:{line}:", path.display());
        assert!(err.contains(&loc), "{to}: must name {loc}: {err}");
        assert!(
            err.contains(&format!("`{key}`")),
            "{to}: must name `{key}`: {err}"
        );
        assert!(err.contains(says), "{to}: must say {says:?}: {err}");
    }
}

/// Area-light samples come from each camera sample's own stream: the same bits with 1 or 2
/// threads and in a cropped window, under every integrator (adaptive AA included).
#[test]
fn area_light_renders_are_the_same_bits_for_any_threads_and_window() {
    use illum_render::{AaMode, PixelWindow};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = illum_scene::load_file(&root.join("scenes/soft-shadow.toml")).expect("loads");
    let scene = loaded.scene;
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    for (integrator, aa) in [
        (illum_render::IntegratorKind::Local, AaMode::Fixed),
        (illum_render::IntegratorKind::Whitted, AaMode::Adaptive),
        (illum_render::IntegratorKind::Path, AaMode::Fixed),
    ] {
        let mut s = scene.settings;
        (s.width, s.height, s.spp, s.light_samples) = (40, 30, 2, 4);
        (s.integrator, s.aa) = (integrator, aa);
        let go = |s: &RenderSettings, p: &rayon::ThreadPool| {
            p.install(|| render(&scene.world, &scene.camera, s, Hooks::default()).film)
        };
        let full = go(&s, &one);
        assert_eq!(
            full.pixels,
            go(&s, &two).pixels,
            "{integrator:?}: 1 vs 2 threads"
        );
        let window = PixelWindow {
            x0: 7,
            y0: 5,
            x1: 29,
            y1: 23,
        };
        let crop = go(
            &RenderSettings {
                window: Some(window),
                ..s
            },
            &two,
        );
        for y in window.y0..window.y1 {
            for x in window.x0..window.x1 {
                let c = crop.get(x - window.x0, y - window.y0);
                assert_eq!(
                    c,
                    full.get(x, y),
                    "{integrator:?}: pixel ({x}, {y}) cropped"
                );
            }
        }
    }
}

/// One shadow ray per light sample, none for a light with `cast_shadows = false` (the plan
/// turns them off). A sphere of radius 0.2 at height 1 hides the middle of the cone of a light
/// of radius 0.5 at height 2: the floor point sees the ring between half-angles θ1 and θ2,
/// `sin θ1 = 0.2`, `sin θ2 = 0.25`, and the pixel is `kd·L·(sin²θ2 − sin²θ1)`.
#[test]
fn shadow_rays_follow_cast_shadows() {
    let light =
        "kind = \"sphere\"\ncenter = [0.0, 2.0, 0.0]\nradius = 0.5\nradiance = [3.0, 3.0, 3.0]";
    let blocker = "\n[[object]]\nkind = \"sphere\"\ncenter = [0.0, 1.0, 0.0]\nradius = 0.2\nmaterial = \"floor\"\n";
    let settings = "integrator = \"local\"\nlight_samples = 4096";
    for cast in [true, false] {
        let light = format!("{light}\ncast_shadows = {cast}");
        let open_text = floor_scene(&light, [0.0, 1.0, 3.0], [0.0; 3], settings, 0.0);
        let scene = load(&(open_text.clone() + blocker));
        let out = render(
            &scene.world,
            &scene.camera,
            &scene.settings,
            Hooks::default(),
        );
        let open = pixel(&open_text);
        let got = f64::from(out.film.get(0, 0).x);
        let shadow_rays = out.stats.rays.shadow;
        println!(
            "cast_shadows = {cast}: {shadow_rays} shadow rays, {got:.5} (unblocked {open:.5})"
        );
        if cast {
            assert_eq!(shadow_rays, 4096);
            let want = 0.5 * 3.0 * (0.25f64.powi(2) - 0.2f64.powi(2));
            println!("  ring closed form {want:.5}");
            assert!((got / want - 1.0).abs() < 0.01, "{got} vs {want}");
        } else {
            assert_eq!(shadow_rays, 0);
            assert_eq!(got, open, "no shadow: the blocker changes nothing");
        }
    }
}
