//! The path-traced render as ground truth for `illum compare`: the local and Whitted renders'
//! errors against it, and what the ambient term fakes.
//!
//! With the lecture BRDF the path tracer's first bounce is the local model without its ambient
//! term (README "Path tracing"), so the path image `P` is the direct image `D` (the path tracer
//! at `max_depth = 0`) plus the indirect light `P − D`. The local model replaces that indirect
//! light by `ka·La`; the `La` that imitates it best in least squares, per channel, is
//! `La* = Σ ka·(P − D) / Σ ka²` over the pixels (`ka` at each pixel's first hit, averaged over
//! its samples like the images), and the RMS of `P − D − ka·La*` is what no constant can fake.

use crate::compare::short;
use crate::figure::{self, captioned, side_by_side, srgb_image};
use crate::metrics::{ErrorMetrics, ImageRef, json_value, measure};
use illum_math::{Rgb, Vec3A};
use illum_render::output::{write_atomic, write_exr, write_png};
use illum_render::{
    EffectPlan, Film, Hooks, IntegratorKind, RenderOutput, RenderSettings, Scene, World,
    render_with_plan,
};
use illum_shading::{Light, LightKind};
use serde_json::json;
use std::io;
use std::path::Path;

/// The least-squares ambient fit of the indirect light, per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmbientFit {
    /// `La* = Σ ka·(P − D) / Σ ka²` (0 where `Σ ka² = 0`).
    pub fitted: [f64; 3],
    /// RMS over the pixels of the indirect light `P − D`.
    pub indirect_rms: [f64; 3],
    /// RMS of `P − D − ka·La*`: the indirect light a constant ambient term cannot imitate.
    pub residual_rms: [f64; 3],
}

/// Fits `La*` to the indirect light `path − direct` with the per-pixel `ka` image.
pub fn fit_ambient(path: &[Rgb], direct: &[Rgb], ka: &[Rgb]) -> AmbientFit {
    let n = path.len().max(1) as f64;
    let mut fitted = [0.0; 3];
    let mut indirect_rms = [0.0; 3];
    let mut residual_rms = [0.0; 3];
    for c in 0..3 {
        let (mut kk, mut kr, mut rr) = (0.0f64, 0.0f64, 0.0f64);
        for ((p, d), k) in path.iter().zip(direct).zip(ka) {
            let (r, k) = (f64::from(p[c] - d[c]), f64::from(k[c]));
            kk += k * k;
            kr += k * r;
            rr += r * r;
        }
        let la = if kk > 0.0 { kr / kk } else { 0.0 };
        fitted[c] = la;
        indirect_rms[c] = (rr / n).sqrt();
        // Σ (r − la·k)² = Σ r² − 2·la·Σ kr + la²·Σ k², never below 0 but for rounding.
        residual_rms[c] = ((rr - 2.0 * la * kr + la * la * kk).max(0.0) / n).sqrt();
    }
    AmbientFit {
        fitted,
        indirect_rms,
        residual_rms,
    }
}

/// What the ground-truth renders found.
pub struct GroundTruth {
    pub settings: RenderSettings,
    /// The path-traced render `P`.
    pub path: RenderOutput,
    /// The path tracer at `max_depth = 0`: `D`.
    pub direct: Film,
    /// `ka` at each pixel's first hit (a local render lit by one ambient light of La = 1).
    pub ka: Film,
    pub fit: AmbientFit,
    /// The scene's own ambient light, `Σ La` over its lights.
    pub scene_ambient: [f64; 3],
    /// `(name, error against P)` of each render compared.
    pub errors: Vec<(String, ErrorMetrics)>,
}

fn render(
    scene: &Scene,
    world: &World,
    s: &RenderSettings,
    pool: &rayon::ThreadPool,
) -> RenderOutput {
    let plan = EffectPlan::new(world, &scene.camera, s);
    pool.install(|| render_with_plan(world, &scene.camera, s, plan, Hooks::default()))
}

/// Renders the path-traced ground truth of `scene` with `spp` samples per pixel, its direct
/// part and the `ka` image, and measures each of `others` (name, film) against it.
pub fn ground_truth(
    scene: &Scene,
    pool: &rayon::ThreadPool,
    spp: u32,
    others: &[(&str, &Film)],
) -> GroundTruth {
    let settings = RenderSettings {
        integrator: IntegratorKind::Path,
        spp,
        window: None,
        sample_range: None,
        ..scene.settings
    };
    let path = render(scene, &scene.world, &settings, pool);
    let direct_settings = RenderSettings {
        max_depth: 0,
        ..settings
    };
    let direct = render(scene, &scene.world, &direct_settings, pool).film;
    // ka per pixel: the local model under one unshadowed ambient light of La = 1, with the
    // same samples as the other renders.
    let mut ambient_world = scene.world.clone();
    ambient_world.lights = vec![Light {
        kind: LightKind::Directional {
            direction: -Vec3A::Y,
        },
        ambient: Rgb::ONE,
        diffuse: Rgb::ZERO,
        specular: Rgb::ZERO,
        attenuation: [1.0, 0.0, 0.0],
        cast_shadows: false,
    }];
    ambient_world.background = Rgb::ZERO;
    let ka_settings = RenderSettings {
        integrator: IntegratorKind::Local,
        ..settings
    };
    let ka = render(scene, &ambient_world, &ka_settings, pool).film;
    let fit = fit_ambient(&path.film.pixels, &direct.pixels, &ka.pixels);
    let mut scene_ambient = [0.0; 3];
    for l in &scene.world.lights {
        for (c, a) in scene_ambient.iter_mut().enumerate() {
            *a += f64::from(l.ambient[c]);
        }
    }
    let errors = others
        .iter()
        .map(|(name, film)| {
            let (e, _) = measure(&ImageRef::of_film(film), &ImageRef::of_film(&path.film));
            (name.to_string(), e)
        })
        .collect();
    GroundTruth {
        settings,
        path,
        direct,
        ka,
        fit,
        scene_ambient,
        errors,
    }
}

/// The indirect light `P − D` as an image (negative noise clamped to 0).
pub fn indirect_film(g: &GroundTruth) -> Film {
    Film {
        pixels: g
            .path
            .film
            .pixels
            .iter()
            .zip(&g.direct.pixels)
            .map(|(p, d)| (*p - *d).max(Rgb::ZERO))
            .collect(),
        ..g.path.film.clone()
    }
}

fn triple(v: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

/// Writes `path.exr`, `path.png`, `indirect.png` (the indirect light alone), `ground_truth.png`
/// (local | Whitted | path | indirect, captioned), `ground_truth.json` and `ground_truth.md`.
pub fn write_ground_truth(
    dir: &Path,
    scene_path: &Path,
    g: &GroundTruth,
    panels: &[(&str, &Film)],
) -> io::Result<()> {
    write_exr(&dir.join("path.exr"), &g.path.film, &[])?;
    write_png(&dir.join("path.png"), &g.path.film)?;
    let indirect = indirect_film(g);
    write_png(&dir.join("indirect.png"), &indirect)?;
    let error_of = |name: &str| g.errors.iter().find(|(n, _)| n == name).map(|(_, e)| *e);
    let mut images = Vec::new();
    for (name, film) in panels {
        let mut lines = vec![name.to_string()];
        if let Some(e) = error_of(name) {
            lines.push(format!("RMSE {} vs path", short(e.rmse)));
        }
        images.push(captioned(&srgb_image(&ImageRef::of_film(film)), &lines));
    }
    images.push(captioned(
        &srgb_image(&ImageRef::of_film(&g.path.film)),
        &[
            format!("path {} spp", g.settings.spp),
            format!("max depth {}", g.settings.max_depth),
        ],
    ));
    images.push(captioned(
        &srgb_image(&ImageRef::of_film(&indirect)),
        &[
            "indirect: path - direct".into(),
            format!("La* {}", triple(g.fit.fitted)),
        ],
    ));
    figure::write_png_image(&dir.join("ground_truth.png"), &side_by_side(&images, 4))?;
    let f = &g.fit;
    let json = json!({
        "scene": scene_path.display().to_string(),
        "path": {
            "spp": g.settings.spp,
            "max_depth": g.settings.max_depth,
            "seconds": g.path.seconds,
            "rays": g.path.stats.rays.total(),
        },
        "errors_vs_path": g.errors.iter().map(|(n, e)| json!({
            "render": n,
            "rmse": json_value(e.rmse),
            "relmse": json_value(e.relmse),
            "psnr": json_value(e.psnr),
            "flip": json_value(e.flip),
        })).collect::<Vec<_>>(),
        "ambient": {
            "method": "La* = sum(ka*(P - D)) / sum(ka^2) per channel over the pixels; P = path, D = path at max_depth 0, ka = each pixel's ambient coefficient",
            "fitted_la": f.fitted,
            "scene_la": g.scene_ambient,
            "indirect_rms": f.indirect_rms,
            "residual_rms": f.residual_rms,
        },
    });
    let text = serde_json::to_string_pretty(&json).map_err(io::Error::other)? + "\n";
    write_atomic(&dir.join("ground_truth.json"), |w| {
        io::Write::write_all(w, text.as_bytes())
    })?;
    let mut md = format!(
        "# Ground truth: {}\n\nPath tracer, {} spp, max depth {} ({:.3} s). Errors against it:\n\n\
         | render | RMSE | relMSE | PSNR dB | FLIP |\n|---|---|---|---|---|\n",
        scene_path.display(),
        g.settings.spp,
        g.settings.max_depth,
        g.path.seconds
    );
    for (n, e) in &g.errors {
        md += &format!(
            "| {n} | {} | {} | {} | {:.4} |\n",
            short(e.rmse),
            short(e.relmse),
            short(e.psnr),
            e.flip
        );
    }
    md += &format!(
        "\n**What the ambient term fakes.** The indirect light P − D (`indirect.png`) is best \
         imitated by `ka·La*` with La* = {} (the scene's own Σ La = {}). RMS of the indirect \
         light {}; left after the fit {} (per channel).\n",
        triple(f.fitted),
        triple(g.scene_ambient),
        triple(f.indirect_rms),
        triple(f.residual_rms)
    );
    write_atomic(&dir.join("ground_truth.md"), |w| {
        io::Write::write_all(w, md.as_bytes())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_constant_ambient_and_leaves_the_rest() {
        let ka = [
            Rgb::splat(0.2),
            Rgb::splat(0.5),
            Rgb::new(0.8, 0.0, 0.4),
            Rgb::ZERO,
        ];
        let direct = [Rgb::splat(0.1); 4];
        // Indirect exactly ka·(0.3, 0.6, 0.9): fitted without residual.
        let la = Rgb::new(0.3, 0.6, 0.9);
        let path: Vec<Rgb> = ka.iter().zip(&direct).map(|(k, d)| *d + *k * la).collect();
        let f = fit_ambient(&path, &direct, &ka);
        for c in 0..3 {
            assert!(
                (f.fitted[c] - f64::from(la[c])).abs() < 1e-6,
                "{:?}",
                f.fitted
            );
            assert!(f.residual_rms[c] < 1e-6);
        }
        // Indirect light where ka = 0 cannot be fitted: the residual is its RMS there.
        let mut lit = path.clone();
        lit[3] += Rgb::splat(0.4);
        let f = fit_ambient(&lit, &direct, &ka);
        assert!(
            (f.fitted[0] - 0.3).abs() < 1e-6,
            "ka = 0 pixels do not move La*"
        );
        assert!(
            (f.residual_rms[0] - (0.16f64 / 4.0).sqrt()).abs() < 1e-6,
            "{:?}",
            f.residual_rms
        );
        // By hand: ka = (1, 2), indirect (1, 1): La* = 3/5, residual² = ((0.4)² + (0.2)²)/2.
        let f = fit_ambient(
            &[Rgb::ONE, Rgb::ONE],
            &[Rgb::ZERO, Rgb::ZERO],
            &[Rgb::ONE, Rgb::splat(2.0)],
        );
        assert!((f.fitted[1] - 0.6).abs() < 1e-7);
        assert!((f.residual_rms[1] - 0.1f64.sqrt()).abs() < 1e-7);
    }
}
