//! The effect plan: what it turns off is really not traced, and turning it off changes nothing.
//!
//! - Every scene in `scenes/` without a reflective or transmissive material renders under
//!   `--integrator whitted` bit-identically to `--integrator local`, with zero secondary rays
//!   (the scenes are found by listing the directory, so new scenes are covered automatically).
//! - Shadow rays: none for `cast_shadows = false`, none for a light that provably reaches no
//!   visible surface (a directional light parallel to every surface, a point light enclosed by
//!   an opaque sphere), and those lights then contribute exactly their ambient term.
//! - Specular, attenuation and supersampling decisions, with their reasons, in `illum check`
//!   and in `--stats`.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// True when some material of the scene file has a non-zero `reflect` or `transmit`
/// (read with a TOML parser, independently of the renderer's own plan).
fn has_secondary_effects(path: &Path) -> bool {
    let text = std::fs::read_to_string(path).unwrap();
    let doc: toml::Table = text
        .parse()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let Some(mats) = doc.get("materials").and_then(|m| m.as_table()) else {
        return false;
    };
    mats.values().any(|m| {
        ["reflect", "transmit"].iter().any(|k| {
            m.get(*k).and_then(|v| v.as_array()).is_some_and(|a| {
                a.iter()
                    .any(|x| x.as_float().or(x.as_integer().map(|i| i as f64)) != Some(0.0))
            })
        })
    })
}

fn decision<'a>(stats: &'a serde_json::Value, effect: &str) -> &'a serde_json::Value {
    stats["effects"]
        .as_array()
        .expect("effects is a list")
        .iter()
        .find(|d| d["effect"] == effect)
        .unwrap_or_else(|| panic!("no decision {effect:?} in {}", stats["effects"]))
}

#[test]
fn scenes_without_reflection_or_refraction_render_identically_under_both_integrators() {
    let dir = scratch("plan_bit_identity");
    let mut covered = Vec::new();
    let mut skipped = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    entries.sort();
    for scene in entries {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        if has_secondary_effects(&scene) {
            skipped.push(name);
            continue;
        }
        let small = ["--width", "64", "--height", "48"];
        let args = |integrator: &'static str| -> Vec<&'static str> {
            small
                .iter()
                .copied()
                .chain(["--integrator", integrator])
                .collect()
        };
        let (_, _, local, sl) =
            render_exr_stats(&dir, &scene, &format!("{name}-local"), &args("local"));
        let (_, _, whitted, sw) =
            render_exr_stats(&dir, &scene, &format!("{name}-whitted"), &args("whitted"));
        assert_eq!(
            bits(&local),
            bits(&whitted),
            "{name}: whitted must equal local bit for bit"
        );
        // The PNGs too, byte for byte.
        let (pl, pw) = (
            dir.join(format!("{name}-l.png")),
            dir.join(format!("{name}-w.png")),
        );
        render(&scene, &pl, &args("local"));
        render(&scene, &pw, &args("whitted"));
        assert_eq!(
            std::fs::read(&pl).unwrap(),
            std::fs::read(&pw).unwrap(),
            "{name}: PNG bytes"
        );
        for st in [&sl, &sw] {
            assert_eq!(st["rays"]["reflection"], 0, "{name}");
            assert_eq!(st["rays"]["refraction"], 0, "{name}");
            assert_eq!(st["deepest_level"], 0, "{name}");
        }
        assert_eq!(
            sw["rays"], sl["rays"],
            "{name}: the same rays, kind by kind"
        );
        assert_eq!(decision(&sw, "reflection rays")["enabled"], false);
        assert_eq!(decision(&sw, "refraction rays")["enabled"], false);
        covered.push(name);
    }
    assert!(
        covered.iter().any(|n| n == "local") && covered.iter().any(|n| n == "default"),
        "covered {covered:?}"
    );
    assert!(
        skipped.iter().any(|n| n == "whitted"),
        "the Whitted peer scene has glass and a mirror: {skipped:?}"
    );
}

/// A small scene: a floor and a sphere, with the raw tables `lights` and `extra` (objects,
/// materials) appended.
fn scene(lights: &str, extra: &str) -> String {
    let mut text = SceneText::new(48, 36)
        .key("integrator", "whitted")
        .camera([0.0, 2.0, 6.0], [0.0, 0.5, 0.0])
        .key("fov_y", 50.0)
        .table(lights.trim_start())
        .phong("floor", [0.2; 3], [0.6; 3], [0.0; 3], 1.0)
        .phong("ball", [0.1; 3], [0.3, 0.5, 0.7], [0.5; 3], 30.0)
        .plane([0.0, 1.0, 0.0], 0.0, "floor")
        .sphere([0.0, 0.8, 0.0], 0.8, "ball");
    if !extra.is_empty() {
        text = text.table(extra.trim_start());
    }
    text.text()
}

const POINT: &str = r#"
[[light]]
kind = "point"
position = [2.0, 5.0, 3.0]
ambient = [0.1, 0.1, 0.1]
"#;

#[test]
fn no_shadow_rays_for_lights_that_do_not_cast_them() {
    let dir = scratch("plan_cast_shadows");
    let on = write(&dir, "on.toml", &scene(POINT, ""));
    let off = write(
        &dir,
        "off.toml",
        &scene(&format!("{POINT}cast_shadows = false\n"), ""),
    );
    let (_, _, _, s_on) = render_exr_stats(&dir, &on, "on", &[]);
    let (_, _, _, s_off) = render_exr_stats(&dir, &off, "off", &[]);
    assert!(s_on["rays"]["shadow"].as_u64().unwrap() > 500);
    assert_eq!(s_off["rays"]["shadow"], 0);
    let d = decision(&s_off, "shadow rays, light 0");
    assert_eq!(d["enabled"], false);
    assert_eq!(d["reason"], "cast_shadows = false");
}

#[test]
fn a_directional_light_parallel_to_every_surface_traces_no_shadow_rays() {
    // Only planes and triangles, all vertical; the light travels along −x: l·n = 0 everywhere.
    let dir = scratch("plan_parallel");
    let text = |light_dir: [f64; 3]| {
        SceneText::new(32, 24)
            .camera([0.3, 0.2, 5.0], [0.0; 3])
            .directional_light(light_dir)
            .key("ambient", [0.25; 3])
            .phong("wall", [0.5; 3], [0.8; 3], [0.5; 3], 10.0)
            .plane([0.0, 0.0, 1.0], -1.0, "wall")
            .triangle(
                [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
                "wall",
            )
            .text()
    };
    let parallel = write(&dir, "parallel.toml", &text([-1.0, 0.0, 0.0]));
    let (_, _, px, st) = render_exr_stats(&dir, &parallel, "parallel", &[]);
    assert_eq!(st["rays"]["shadow"], 0);
    assert_eq!(decision(&st, "direct light, light 0")["enabled"], false);
    assert!(
        px.iter().all(|p| *p == [0.125; 3]),
        "only ka·La = 0.5·0.25 everywhere"
    );
    // Tilt the light a little and the walls are lit: shadow rays come back.
    let tilted = write(&dir, "tilted.toml", &text([-1.0, 0.0, -0.1]));
    let (_, _, _, st) = render_exr_stats(&dir, &tilted, "tilted", &[]);
    assert!(st["rays"]["shadow"].as_u64().unwrap() > 0);
    assert_eq!(decision(&st, "direct light, light 0")["enabled"], true);
}

#[test]
fn a_point_light_enclosed_by_an_opaque_sphere_traces_no_shadow_rays() {
    let dir = scratch("plan_enclosed");
    let shell = |center: &str| {
        format!(
            "\n[materials.shell]\nambient = [0.3, 0.1, 0.1]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.5, 0.5, 0.5]\nshininess = 10.0\n\n[[object]]\nkind = \"sphere\"\ncenter = {center}\nradius = 0.5\nmaterial = \"shell\"\n"
        )
    };
    let enclosed_light =
        "[[light]]\nkind = \"point\"\nposition = [2.0, 3.0, 0.0]\nambient = [0.1, 0.1, 0.1]\n";
    // The scene with both lights (the enclosed one's `light_keys` added) and the shell at `center`.
    let shelled = |file: &str, light_keys: &str, center: &str| {
        let lights = format!("{POINT}{enclosed_light}{light_keys}");
        write(&dir, file, &scene(&lights, &shell(center)))
    };
    let enclosed = shelled("enclosed.toml", "", "[2.0, 3.1, 0.0]");
    let (_, _, px, st) = render_exr_stats(&dir, &enclosed, "enclosed", &[]);
    assert_eq!(decision(&st, "shadow rays, light 1")["enabled"], false);
    assert_eq!(decision(&st, "direct light, light 1")["enabled"], false);
    assert_eq!(decision(&st, "shadow rays, light 0")["enabled"], true);
    // The same scene with the enclosed light's diffuse and specular off: the same bits, so the
    // enclosed light really lit nothing visible, and the shadow rays are those of light 0 only.
    let dark = shelled(
        "dark.toml",
        "diffuse = [0.0, 0.0, 0.0]\nspecular = [0.0, 0.0, 0.0]\n",
        "[2.0, 3.1, 0.0]",
    );
    let (_, _, px_dark, st_dark) = render_exr_stats(&dir, &dark, "dark", &[]);
    assert_eq!(bits(&px), bits(&px_dark));
    assert_eq!(st["rays"]["shadow"], st_dark["rays"]["shadow"]);
    // Move the shell off the light: it is no longer enclosed and casts shadow rays again.
    let open = shelled("open.toml", "", "[2.0, 2.0, 0.0]");
    let (_, _, _, st_open) = render_exr_stats(&dir, &open, "open", &[]);
    assert_eq!(decision(&st_open, "shadow rays, light 1")["enabled"], true);
    assert!(st_open["rays"]["shadow"].as_u64().unwrap() > st["rays"]["shadow"].as_u64().unwrap());
}

#[test]
fn a_light_no_material_responds_to_traces_no_shadow_rays() {
    // A pure-red light on materials without red diffuse and without specular.
    let dir = scratch("plan_spectral");
    let text = scene(
        "[[light]]\nkind = \"point\"\nposition = [2.0, 5.0, 3.0]\nambient = [0.1, 0.1, 0.1]\ndiffuse = [1.0, 0.0, 0.0]\nspecular = [0.0, 0.0, 0.0]\n",
        "",
    )
    .replace("diffuse = [0.6, 0.6, 0.6]", "diffuse = [0.0, 0.6, 0.6]")
    .replace("diffuse = [0.3, 0.5, 0.7]", "diffuse = [0.0, 0.5, 0.7]");
    let path = write(&dir, "spectral.toml", &text);
    let (_, _, px, st) = render_exr_stats(&dir, &path, "spectral", &[]);
    assert_eq!(st["rays"]["shadow"], 0);
    assert!(px.iter().all(|p| p[1] <= 0.2 + 1e-6 && p[2] <= 0.2 + 1e-6));
}

#[test]
fn specular_attenuation_and_supersampling_decisions_are_reported_with_reasons() {
    let dir = scratch("plan_report");
    let lights = format!(
        "{POINT}attenuation = [1.0, 0.0, 0.0]\n\n[[light]]\nkind = \"point\"\nposition = [-2.0, 4.0, 2.0]\nattenuation = [1.0, 0.1, 0.0]\n"
    );
    let path = write(&dir, "report.toml", &scene(&lights, ""));
    let (_, _, _, st) = render_exr_stats(&dir, &path, "r", &["--spp", "4"]);
    let floor = decision(&st, "specular highlight, material \"floor\"");
    assert_eq!(floor["enabled"], false);
    assert!(floor["reason"].as_str().unwrap().contains("ks = 0"));
    assert_eq!(
        decision(&st, "specular highlight, material \"ball\"")["enabled"],
        true
    );
    let a0 = decision(&st, "distance attenuation, light 0");
    assert_eq!(a0["enabled"], false);
    assert!(a0["reason"].as_str().unwrap().contains("[1, 0, 0]"));
    assert_eq!(
        decision(&st, "distance attenuation, light 1")["enabled"],
        true
    );
    assert_eq!(decision(&st, "supersampling")["enabled"], true);
    assert_eq!(st["samples"], 4 * 48 * 36);
    assert_eq!(decision(&st, "reflection rays")["enabled"], false);
    for d in st["effects"].as_array().unwrap() {
        assert!(
            !d["reason"].as_str().unwrap().is_empty(),
            "every decision has a reason: {d}"
        );
    }
    // `illum check` prints the same plan.
    let o = run(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("effect plan:"), "{text}");
    assert!(
        text.contains("[off] specular highlight, material \"floor\": ks = 0"),
        "{text}"
    );
    assert!(text.contains("[off] reflection rays"), "{text}");
    assert!(text.contains("[on ] shadow rays, light 0"), "{text}");
}

#[test]
fn an_empty_scene_is_not_supersampled() {
    let dir = scratch("plan_empty");
    let path = write(
        &dir,
        "empty.toml",
        &SceneText::new(8, 6)
            .key("background", [0.2, 0.4, 0.6])
            .camera([0.0, 0.0, 5.0], [0.0; 3])
            .text(),
    );
    for aa in ["fixed", "adaptive"] {
        let (_, _, px, st) = render_exr_stats(&dir, &path, aa, &["--spp", "16", "--aa", aa]);
        assert_eq!(st["samples"], 48, "{aa}: one sample per pixel");
        assert_eq!(decision(&st, "supersampling")["enabled"], false);
        assert!(px.iter().all(|p| *p == [0.2, 0.4, 0.6]), "{aa}");
    }
}
