//! The Whitted tracer against closed forms: a perfect mirror, two facing mirrors (the geometric
//! series at the depth cap), dielectric Fresnel and total internal reflection through the
//! renderer, the depth cap and adaptive depth control.

mod common;
use common::*;

// ---------------------------------------------------------------------------------------------
// A perfect mirror plane (kr = 1, ka = kd = ks = 0) reflecting a sphere is the same picture as
// the mirrored sphere seen directly (mirrored geometry and light, no plane): on every pixel whose
// camera ray meets the mirror, the two EXRs agree to 1e-4.

const MW: usize = 96;
const MH: usize = 72;
const EYE: [f64; 3] = [0.0, 1.5, 5.0];
const LOOK: [f64; 3] = [0.0, 0.0, 0.0];
const FOV_Y: f64 = 45.0;
const CENTER_Y: f64 = 1.0;
const RADIUS: f64 = 0.7;

fn mirror_scene(with_mirror: bool) -> String {
    // Scene B mirrors the sphere and the light through y = 0 and drops the plane.
    let s = if with_mirror { 1.0 } else { -1.0 };
    let text = SceneText::new(MW as u32, MH as u32)
        .key("integrator", "whitted")
        .key("background", [0.1, 0.2, 0.3])
        .camera(EYE, LOOK)
        .key("fov_y", FOV_Y)
        .point_light([2.0, 4.0 * s, 3.0])
        .key("ambient", [0.1; 3])
        .key("attenuation", [1.0, 0.1, 0.02])
        .phong("ball", [0.2; 3], [0.7, 0.3, 0.2], [0.5; 3], 20.0);
    let text = ambient_only(text, "mirror", [0.0; 3], "reflect = [1.0, 1.0, 1.0]").sphere(
        [0.0, CENTER_Y * s, 0.0],
        RADIUS,
        "ball",
    );
    if with_mirror {
        text.plane([0.0, 1.0, 0.0], 0.0, "mirror").text()
    } else {
        text.text()
    }
}

/// `scene` and a `[materials.NAME]` table with only an ambient term (kd = ks = 0, so no shadow ray and no
/// highlight), then the `extra` keys (`reflect`, `transmit`, ...).
fn ambient_only(scene: SceneText, name: &str, ambient: [f64; 3], extra: &str) -> SceneText {
    let scene = scene.phong(name, ambient, [0.0; 3], [0.0; 3], 1.0);
    if extra.is_empty() {
        scene
    } else {
        scene.line(extra)
    }
}

type V = [f64; 3];
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V) -> V {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// The camera ray through the centre of pixel (col, row), as README "Camera" defines it.
fn camera_dir(col: usize, row: usize) -> V {
    let f = norm(sub(LOOK, EYE));
    let r = norm(cross(f, [0.0, 1.0, 0.0]));
    let u = cross(r, f);
    let hh = (FOV_Y.to_radians() / 2.0).tan();
    let aspect = MW as f64 / MH as f64;
    let sx = (2.0 * (col as f64 + 0.5) / MW as f64 - 1.0) * hh * aspect;
    let sy = (1.0 - 2.0 * (row as f64 + 0.5) / MH as f64) * hh;
    norm([
        f[0] + sx * r[0] + sy * u[0],
        f[1] + sx * r[1] + sy * u[1],
        f[2] + sx * r[2] + sy * u[2],
    ])
}

/// (distance of the sphere's centre from the line, nearest hit t) for a ray from `o` along `d`.
fn sphere_hit(o: V, d: V, center: V) -> (f64, Option<f64>) {
    let oc = sub(center, o);
    let b = dot(oc, d);
    let perp2 = dot(oc, oc) - b * b;
    let dist = perp2.max(0.0).sqrt();
    if dist >= RADIUS {
        return (dist, None);
    }
    (dist, Some(b - (RADIUS * RADIUS - perp2).sqrt()))
}

#[test]
fn perfect_mirror_equals_the_mirrored_sphere_seen_directly() {
    let dir = scratch("whitted_mirror");
    let a = write(&dir, "mirror.toml", &mirror_scene(true));
    let b = write(&dir, "mirrored.toml", &mirror_scene(false));
    let (_, _, pa, sa) = render_exr_stats(&dir, &a, "a", &[]);
    let (_, _, pb, _) = render_exr_stats(&dir, &b, "b", &[]);
    assert!(sa["rays"]["reflection"].as_u64().unwrap() > 1000);
    let (mut compared, mut on_sphere, mut worst) = (0, 0, 0.0f64);
    for row in 0..MH {
        for col in 0..MW {
            let d = camera_dir(col, row);
            if d[1] >= -1e-3 {
                continue; // does not meet the mirror
            }
            let t_plane = -EYE[1] / d[1];
            let (dist_a, t_a) = sphere_hit(EYE, d, [0.0, CENTER_Y, 0.0]);
            if t_a.is_some_and(|t| t < t_plane) || (dist_a - RADIUS).abs() < 0.03 {
                continue; // sees the real sphere first, or grazes its silhouette
            }
            let (dist_b, t_b) = sphere_hit(EYE, d, [0.0, -CENTER_Y, 0.0]);
            if (dist_b - RADIUS).abs() < 0.03 {
                continue; // the mirrored silhouette
            }
            if t_b.is_some() {
                on_sphere += 1;
            }
            let (ga, gb) = (pa[row * MW + col], pb[row * MW + col]);
            for c in 0..3 {
                let err = f64::from((ga[c] - gb[c]).abs());
                worst = worst.max(err);
                assert!(
                    err <= 1e-4,
                    "pixel ({col},{row}) channel {c}: mirror {} vs mirrored sphere {}",
                    ga[c],
                    gb[c]
                );
            }
            compared += 1;
        }
    }
    assert!(compared > 1500, "only {compared} mirror pixels compared");
    assert!(
        on_sphere > 300,
        "only {on_sphere} pixels show the reflected sphere"
    );
    eprintln!("{compared} mirror pixels ({on_sphere} on the sphere), worst |Δ| = {worst:e}");
}

// ---------------------------------------------------------------------------------------------
// Two facing mirrors: every hit adds ka·La and reflects with kr = ρ, so with the depth cap D the
// pixel is exactly Σ_{k=0..D} ρ^k·ka·La. With ρ = 1/2 and dyadic ka the sum is exact in f32.

fn facing_mirrors(rho: f32) -> String {
    let text = SceneText::new(8, 6)
        .key("integrator", "whitted")
        .line(
            "background = [0.9, 0.9, 0.9]   # never seen: a forbidden ray is black, not background",
        )
        .orthographic_camera([0.3, -0.2, 2.0], [0.3, -0.2, 0.0], 2.0)
        .point_light([0.0, 0.0, 1.0])
        .key("ambient", [1.0; 3]);
    ambient_only(
        text,
        "mirror",
        [0.25, 0.5, 0.125],
        &format!("reflect = [{rho}, {rho}, {rho}]"),
    )
    .plane([0.0, 0.0, 1.0], 0.0, "mirror")
    .table("[[object]]\nkind = \"plane\"\nequation = [0.0, 0.0, -1.0, 4.0]\nmaterial = \"mirror\"")
    .text()
}

fn series(ka: f64, rho: f64, levels: u32) -> f64 {
    (0..=levels).map(|k| ka * rho.powi(k as i32)).sum()
}

#[test]
fn facing_mirrors_sum_the_geometric_series_at_the_depth_cap() {
    let dir = scratch("whitted_facing");
    let scene = write(&dir, "mirrors.toml", &facing_mirrors(0.5));
    let ka = [0.25, 0.5, 0.125];
    for d in [0u32, 1, 2, 3, 5, 8, 12] {
        let ds = d.to_string();
        let (w, h, px, st) = render_exr_stats(
            &dir,
            &scene,
            &format!("d{d}"),
            &["--max-depth", &ds, "--min-weight", "0"],
        );
        let want = ka.map(|k| series(k, 0.5, d) as f32);
        for (i, p) in px.iter().enumerate() {
            assert_eq!(*p, want, "D = {d}, pixel {i}: Σ ρ^k·ka·La exactly");
        }
        let n = (w * h) as u64;
        assert_eq!(st["rays"]["reflection"], n * u64::from(d), "D = {d}");
        assert_eq!(st["rays"]["refraction"], 0);
        assert_eq!(st["rays"]["shadow"], 0, "kd = ks = 0: no shadow rays");
        assert_eq!(
            st["rays_cut_by_max_depth"],
            if d == 0 { 0 } else { n },
            "D = {d}"
        );
        assert_eq!(st["deepest_level"], d);
        let hist: Vec<u64> = st["depth_histogram"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(hist.len(), d as usize + 1);
        assert_eq!(hist[d as usize], n, "every sample reaches depth D");
    }
    // max_depth = 0 is the local image.
    let (_, _, local, _) = render_exr_stats(&dir, &scene, "local", &["--integrator", "local"]);
    let (_, _, d0, _) = render_exr_stats(&dir, &scene, "d0again", &["--max-depth", "0"]);
    assert_eq!(bits(&local), bits(&d0));
    assert_eq!(local[0], [0.25, 0.5, 0.125]);
}

#[test]
fn adaptive_depth_control_stops_at_the_weight_threshold() {
    let dir = scratch("whitted_adc");
    let scene = write(&dir, "mirrors.toml", &facing_mirrors(0.5));
    // Path weights 0.5, 0.25, 0.125 pass min_weight = 0.1; 0.0625 does not: levels 0..=3.
    let (w, h, px, st) = render_exr_stats(
        &dir,
        &scene,
        "adc",
        &["--max-depth", "8", "--min-weight", "0.1"],
    );
    let want = [0.25, 0.5, 0.125].map(|k| series(k, 0.5, 3) as f32);
    assert!(px.iter().all(|p| *p == want), "{:?} vs {want:?}", px[0]);
    let n = (w * h) as u64;
    assert_eq!(st["rays_saved_by_adc"], n);
    assert_eq!(st["rays_cut_by_max_depth"], 0);
    assert_eq!(st["rays"]["reflection"], 3 * n);
    assert_eq!(st["deepest_level"], 3);
    // The default (1/255): 0.5^8 = 1/256 < 1/255, so level 8 is saved and the sum stops at 7.
    let (_, _, px, st) = render_exr_stats(&dir, &scene, "adc_default", &["--max-depth", "20"]);
    let want = [0.25, 0.5, 0.125].map(|k| series(k, 0.5, 7) as f32);
    assert!(px.iter().all(|p| *p == want));
    assert_eq!(st["deepest_level"], 7);
    assert_eq!(st["rays_saved_by_adc"], n);
}

#[test]
fn a_ray_the_cap_forbids_is_black_a_ray_that_misses_is_background() {
    let dir = scratch("whitted_cap_black");
    let text = SceneText::new(4, 4)
        .key("integrator", "whitted")
        .key("background", [0.6, 0.4, 0.2])
        .camera([0.0, 3.0, 0.0], [0.0; 3])
        .key("kind", "orthographic")
        .key("up", [0.0, 0.0, -1.0]);
    let text = ambient_only(text, "half_mirror", [0.0; 3], "reflect = [0.5, 0.5, 0.5]")
        .plane([0.0, 1.0, 0.0], 0.0, "half_mirror")
        .text();
    let scene = write(&dir, "sky_mirror.toml", &text);
    let (_, _, capped, st) = render_exr_stats(&dir, &scene, "d0", &["--max-depth", "0"]);
    assert!(capped.iter().all(|p| *p == [0.0; 3]), "forbidden: black");
    assert_eq!(st["rays"]["reflection"], 0);
    let (_, _, one, _) = render_exr_stats(&dir, &scene, "d1", &["--max-depth", "1"]);
    assert!(
        one.iter().all(|p| *p == [0.3, 0.2, 0.1]),
        "kr·background: {:?}",
        one[0]
    );
}

// ---------------------------------------------------------------------------------------------
// Fresnel and total internal reflection through the renderer. A glass half-space below y = 0
// (the plane's normal +y points outside); a red "sky" plane at y = 10 and a green "ground" plane
// at y = −10 have only ambient terms (La = 1), so a pixel is exactly kr_eff·sky + kt_eff·ground
// for a camera ray from above, or kt_eff·sky + kr_eff·ground from below.

fn glass_scene(material: &str, eye_y: f64, theta_deg: f64) -> String {
    let th = theta_deg.to_radians();
    let down = if eye_y > 0.0 { -1.0 } else { 1.0 };
    let look = [th.sin(), eye_y + down * th.cos(), 0.0];
    let text = SceneText::new(4, 4)
        .key("integrator", "whitted")
        .key("max_depth", 2)
        .key("min_weight", 0.0)
        .orthographic_camera([0.0, eye_y, 0.0], look, 0.1)
        .key("up", [0.0, 0.0, 1.0])
        .directional_light([0.0, -1.0, 0.0])
        .key("ambient", [1.0; 3]);
    let text = ambient_only(text, "glass", [0.0; 3], material);
    let text = ambient_only(text, "sky", [1.0, 0.0, 0.0], "");
    ambient_only(text, "ground", [0.0, 1.0, 0.0], "")
        .plane([0.0, 1.0, 0.0], 0.0, "glass")
        .plane([0.0, 1.0, 0.0], 10.0, "sky")
        .plane([0.0, 1.0, 0.0], -10.0, "ground")
        .text()
}

/// The glass materials' keys after [`ambient_only`]'s.
const FRESNEL_GLASS: &str =
    "reflect = [1.0, 1.0, 1.0]\ntransmit = [1.0, 1.0, 1.0]\nior = 1.5\nfresnel = true";
const PLAIN_GLASS: &str = "transmit = [1.0, 1.0, 1.0]\nior = 1.5";

/// Unpolarised dielectric reflectance in f64 (Born & Wolf §1.5), `eta = η_t/η_i`.
fn fresnel_f64(theta_i: f64, eta: f64) -> f64 {
    let (ci, si) = (theta_i.cos(), theta_i.sin());
    let st = si / eta;
    if st >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st * st).sqrt();
    let rs = (ci - eta * ct) / (ci + eta * ct);
    let rp = (eta * ci - ct) / (eta * ci + ct);
    0.5 * (rs * rs + rp * rp)
}

fn render_glass(
    name: &str,
    material: &str,
    eye_y: f64,
    theta: f64,
) -> ([f32; 3], serde_json::Value) {
    let dir = scratch(&format!("whitted_glass_{name}"));
    let scene = write(&dir, "glass.toml", &glass_scene(material, eye_y, theta));
    let (_, _, px, st) = render_exr_stats(&dir, &scene, "g", &[]);
    assert!(px.iter().all(|p| *p == px[0]), "{name}: uniform image");
    (px[0], st)
}

#[test]
fn fresnel_reference_values_through_the_renderer() {
    // From outside (air → glass): reflected share F to the sky, transmitted 1 − F to the ground.
    for (theta, reference) in [
        (0.0, Some(0.04)),
        (45.0, Some(0.0502399)),
        (30.0, None),
        (70.0, None),
    ] {
        let (p, st) = render_glass(&format!("out{theta}"), FRESNEL_GLASS, 5.0, theta);
        let f = fresnel_f64(f64::to_radians(theta), 1.5);
        if let Some(r) = reference {
            assert!((f - r).abs() < 1e-7, "the f64 reference itself at {theta}°");
        }
        assert!(
            (f64::from(p[0]) - f).abs() < 1e-5,
            "F({theta}°) = {} vs {f}",
            p[0]
        );
        assert!(
            (f64::from(p[1]) - (1.0 - f)).abs() < 1e-5,
            "1 − F at {theta}°: {}",
            p[1]
        );
        assert_eq!(st["total_internal_reflections"], 0);
        assert_eq!(st["rays"]["reflection"], 16);
        assert_eq!(st["rays"]["refraction"], 16);
    }
    // From inside (glass → air), just below and just beyond the critical angle 41.8103°.
    let (p, st) = render_glass("in41", FRESNEL_GLASS, -5.0, 41.0);
    let f = fresnel_f64(41.0f64.to_radians(), 1.0 / 1.5);
    assert!(f < 1.0 && f > 0.2, "near-critical reflectance {f}");
    assert!(
        (f64::from(p[0]) - (1.0 - f)).abs() < 1e-4,
        "transmitted to the sky"
    );
    assert!(
        (f64::from(p[1]) - f).abs() < 1e-4,
        "reflected to the ground"
    );
    assert_eq!(st["total_internal_reflections"], 0);
    let (p, st) = render_glass("in41.9", FRESNEL_GLASS, -5.0, 41.9);
    assert_eq!(p, [0.0, 1.0, 0.0], "TIR: everything reflects");
    assert_eq!(st["total_internal_reflections"], 16);
    assert_eq!(st["rays"]["refraction"], 0, "no refracted ray under TIR");
}

#[test]
fn total_internal_reflection_sends_the_transmitted_share_into_reflection() {
    // Without Fresnel and without `reflect`: below the critical angle everything is transmitted,
    // beyond it everything goes along the mirror direction (counted as refraction rays: the
    // material does not reflect, so the plan traces no reflection rays).
    let (p, st) = render_glass("plain41", PLAIN_GLASS, -5.0, 41.0);
    assert_eq!(p, [1.0, 0.0, 0.0]);
    assert_eq!(st["total_internal_reflections"], 0);
    let (p, st) = render_glass("plain41.9", PLAIN_GLASS, -5.0, 41.9);
    assert_eq!(p, [0.0, 1.0, 0.0], "the transmitted share, reflected");
    assert_eq!(st["total_internal_reflections"], 16);
    assert_eq!(st["rays"]["reflection"], 0);
    assert_eq!(st["rays"]["refraction"], 16);
    assert_eq!(st["nonfinite_samples"], 0, "no sample needed replacing");
}

#[test]
fn max_depth_zero_is_the_local_image_of_the_peer_scene() {
    let dir = scratch("whitted_depth0");
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted.toml");
    let small = |extra: &[&'static str]| -> Vec<&'static str> {
        ["--width", "64", "--height", "48"]
            .into_iter()
            .chain(extra.iter().copied())
            .collect()
    };
    let (_, _, local, sl) =
        render_exr_stats(&dir, &scene, "local", &small(&["--integrator", "local"]));
    let (_, _, d0, s0) = render_exr_stats(&dir, &scene, "d0", &small(&["--max-depth", "0"]));
    let (_, _, full, sf) = render_exr_stats(&dir, &scene, "full", &small(&[]));
    assert_eq!(bits(&local), bits(&d0), "max_depth = 0 is the local image");
    assert_ne!(bits(&local), bits(&full), "and the full tracer is not");
    assert_eq!(s0["rays"]["reflection"], 0);
    assert_eq!(s0["rays"]["refraction"], 0);
    assert_eq!(s0["rays"]["shadow"], sl["rays"]["shadow"]);
    assert!(sf["rays"]["refraction"].as_u64().unwrap() > 0);
    assert!(
        sf["deepest_level"].as_u64().unwrap() <= 4,
        "max_depth = 4 as POV-Ray's level 5"
    );
}
