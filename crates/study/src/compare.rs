//! `illum compare`: the local model (Phong and Blinn) against the Whitted tracer, same camera
//! and resolution, with timings, ray counts, error metrics and what the global render adds,
//! split by effect.
//!
//! **The effect split.** Whether a pixel "changes" is decided on linear values: the largest
//! channel of `|X − B|` exceeds 1/255 (POV-Ray's `adc_bailout`: the smallest change an 8-bit
//! pixel can show at full intensity). Each effect's share is measured by a render with that
//! effect *alone* switched on, against a base render `B` with none of them:
//! - `B`: the local integrator with every shadow ray stopped by the first surface it meets,
//!   transmissive or not (the textbook local model with hard shadows);
//! - reflection: the Whitted tracer with refraction rays and transmitted shadows switched off;
//! - refraction: the Whitted tracer with mirror-reflection rays and transmitted shadows off
//!   (total internal reflection inside glass stays with refraction: it is the transmitted
//!   share folding back);
//! - transmitted shadow: the local integrator with shadow rays filtered by `transmit` (illum's
//!   local render, which already has them: the shadow rule is the same under both integrators).
//!
//! A pixel can change under several effects (the shares may add up to more than the union), and
//! a pixel can change in the full Whitted render only through two effects together (a
//! transmitted shadow seen in a mirror): `interaction_only` counts those. Effects the scene's
//! effect plan does not call for are not rendered: their share is 0 by construction.

use crate::figure::{captioned, heat_map, side_by_side, srgb_image};
use crate::metrics::{ErrorMetrics, ImageRef, format_value, json_value, measure};
use illum_render::{
    EffectPlan, Film, Hooks, IntegratorKind, RenderOutput, RenderSettings, Scene, render_with_plan,
};
use illum_shading::ReflectionModel;
use serde_json::json;
use std::path::Path;

/// Largest per-channel linear change that does not count as a change.
pub const CHANGE_THRESHOLD: f32 = 1.0 / 255.0;

/// One of the three main renders.
pub struct CompareRender {
    /// File stem: `local_phong`, `local_blinn`, `whitted`.
    pub name: String,
    pub settings: RenderSettings,
    pub output: RenderOutput,
    /// Against the Whitted render.
    pub error: ErrorMetrics,
    pub flip_map: Vec<f32>,
}

/// What the Whitted render adds, as shares of the frame's pixels in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct EffectSplit {
    /// Whitted against the local render of the same model, as rendered.
    pub changed_vs_local: f64,
    /// Whitted against the base `B` (no reflection, refraction or transmitted shadow).
    pub changed_vs_base: f64,
    pub reflection: f64,
    pub refraction: f64,
    pub transmitted_shadow: f64,
    /// Changed in Whitted against `B` but under no single effect alone.
    pub interaction_only: f64,
    /// Per effect: whether the effect plan called for it (otherwise its share is 0 unrendered).
    pub reflection_planned: bool,
    pub refraction_planned: bool,
    pub transmitted_shadow_planned: bool,
    /// Seconds of the extra renders the split needed.
    pub extra_seconds: f64,
}

pub struct Comparison {
    /// One per entry of [`RENDERS`], in its order.
    pub renders: Vec<CompareRender>,
    pub split: EffectSplit,
    /// Index into `renders` of the local render with the Whitted render's model.
    pub local_same_model: usize,
}

/// One render of `compare`: its file stem, integrator and reflection model (`None`: the
/// scene's).
pub struct RenderSpec {
    pub name: &'static str,
    pub integrator: IntegratorKind,
    pub model: Option<ReflectionModel>,
}

/// The renders of `compare`, in the order of its files, tables and JSON. A new integrator
/// (another reference, say) is one more entry here; [`REFERENCE`] picks the one every error is
/// measured against, and the effect split always uses the Whitted entry ([`WHITTED`]).
pub const RENDERS: [RenderSpec; 3] = [
    RenderSpec {
        name: "local_phong",
        integrator: IntegratorKind::Local,
        model: Some(ReflectionModel::Phong),
    },
    RenderSpec {
        name: "local_blinn",
        integrator: IntegratorKind::Local,
        model: Some(ReflectionModel::Blinn),
    },
    RenderSpec {
        name: "whitted",
        integrator: IntegratorKind::Whitted,
        model: None,
    },
];

/// Index into [`RENDERS`] of the Whitted render (the effect split and the figure use it).
pub const WHITTED: usize = 2;
/// Index into [`RENDERS`] of the reference of every error.
pub const REFERENCE: usize = WHITTED;
const _: () = assert!(matches!(
    RENDERS[WHITTED].integrator,
    IntegratorKind::Whitted
));

impl Comparison {
    /// The Whitted render.
    pub fn whitted(&self) -> &CompareRender {
        &self.renders[WHITTED]
    }
    /// The render every error is measured against.
    pub fn reference(&self) -> &CompareRender {
        &self.renders[REFERENCE]
    }
}

fn with(
    base: &RenderSettings,
    integrator: IntegratorKind,
    model: ReflectionModel,
) -> RenderSettings {
    RenderSettings {
        integrator,
        model,
        window: None,
        ..*base
    }
}

/// Renders everything `compare` needs on `pool`; `progress(done, total, what)` before each render.
pub fn run(
    scene: &Scene,
    pool: &rayon::ThreadPool,
    progress: &dyn Fn(usize, usize, &str),
) -> Comparison {
    let base = &scene.settings;
    let model = base.model;
    let whitted_settings = with(base, IntegratorKind::Whitted, model);
    let whitted_plan = EffectPlan::new(&scene.world, &scene.camera, &whitted_settings);
    let split_renders = 1
        + usize::from(whitted_plan.reflection)
        + usize::from(whitted_plan.refraction)
        + usize::from(whitted_plan.transmitted_shadows);
    let total = RENDERS.len() + split_renders;
    let mut step = 0;
    let mut render_one = |what: &str, settings: &RenderSettings, plan: Option<EffectPlan>| {
        progress(step, total, what);
        step += 1;
        let plan = plan.unwrap_or_else(|| EffectPlan::new(&scene.world, &scene.camera, settings));
        pool.install(|| {
            render_with_plan(
                &scene.world,
                &scene.camera,
                settings,
                plan,
                Hooks::default(),
            )
        })
    };

    let mut renders = Vec::new();
    for spec in &RENDERS {
        let settings = with(base, spec.integrator, spec.model.unwrap_or(model));
        let output = render_one(spec.name, &settings, None);
        renders.push(CompareRender {
            name: spec.name.to_string(),
            settings,
            output,
            error: ErrorMetrics::ZERO,
            flip_map: Vec::new(),
        });
    }
    let whitted_film = renders[WHITTED].output.film.clone();
    let reference_film = renders[REFERENCE].output.film.clone();
    for r in &mut renders {
        let (error, map) = measure(
            &ImageRef::of_film(&r.output.film),
            &ImageRef::of_film(&reference_film),
        );
        r.error = error;
        r.flip_map = map;
    }
    let local_same_model = RENDERS
        .iter()
        .position(|r| r.integrator == IntegratorKind::Local && r.model == Some(model))
        .unwrap_or(0);

    // The effect split (module docs).
    let local_settings = with(base, IntegratorKind::Local, model);
    let mut extra_seconds = 0.0;
    let mut base_plan = EffectPlan::new(&scene.world, &scene.camera, &local_settings);
    base_plan.transmitted_shadows = false;
    let base_render = render_one("base (no effects)", &local_settings, Some(base_plan));
    extra_seconds += base_render.seconds;
    let base_film = base_render.film;
    let mut share_of =
        |what: &str, planned: bool, edit: &dyn Fn(&mut EffectPlan)| -> Option<Film> {
            if !planned {
                return None;
            }
            let mut plan = whitted_plan.clone();
            edit(&mut plan);
            let out = render_one(what, &whitted_settings, Some(plan));
            extra_seconds += out.seconds;
            Some(out.film)
        };
    let reflection = share_of("reflection alone", whitted_plan.reflection, &|p| {
        p.refraction = false;
        p.transmitted_shadows = false;
    });
    let refraction = share_of("refraction alone", whitted_plan.refraction, &|p| {
        p.reflection = false;
        p.transmitted_shadows = false;
    });
    let shadow = share_of(
        "transmitted shadow alone",
        whitted_plan.transmitted_shadows,
        &|p| {
            p.reflection = false;
            p.refraction = false;
        },
    );
    let changed = |a: &Film, b: &Film| -> Vec<bool> {
        a.pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| (*x - *y).abs().max_element() > CHANGE_THRESHOLD)
            .collect()
    };
    let share = |mask: &[bool]| -> f64 {
        if mask.is_empty() {
            0.0
        } else {
            mask.iter().filter(|&&c| c).count() as f64 / mask.len() as f64
        }
    };
    let n = base_film.pixels.len();
    let none = vec![false; n];
    let mask_of = |f: &Option<Film>| {
        f.as_ref()
            .map_or_else(|| none.clone(), |f| changed(f, &base_film))
    };
    let (m_refl, m_refr, m_shadow) = (mask_of(&reflection), mask_of(&refraction), mask_of(&shadow));
    let m_all = changed(&whitted_film, &base_film);
    let interaction: Vec<bool> = (0..n)
        .map(|i| m_all[i] && !m_refl[i] && !m_refr[i] && !m_shadow[i])
        .collect();
    let split = EffectSplit {
        changed_vs_local: share(&changed(
            &whitted_film,
            &renders[local_same_model].output.film,
        )),
        changed_vs_base: share(&m_all),
        reflection: share(&m_refl),
        refraction: share(&m_refr),
        transmitted_shadow: share(&m_shadow),
        interaction_only: share(&interaction),
        reflection_planned: whitted_plan.reflection,
        refraction_planned: whitted_plan.refraction,
        transmitted_shadow_planned: whitted_plan.transmitted_shadows,
        extra_seconds,
    };
    Comparison {
        renders,
        split,
        local_same_model,
    }
}

/// Millions (or thousands) of rays, for captions.
pub fn rays_short(n: u64) -> String {
    if n >= 1_000_000 {
        format!("{:.2}M", n as f64 / 1e6)
    } else if n >= 100_000 {
        format!("{:.0}k", n as f64 / 1e3)
    } else if n >= 1_000 {
        format!("{:.1}k", n as f64 / 1e3)
    } else {
        n.to_string()
    }
}

fn model_label(s: &RenderSettings) -> String {
    match s.integrator {
        IntegratorKind::Local => format!("local {}", s.model.name()),
        IntegratorKind::Whitted => format!("whitted {}, max depth {}", s.model.name(), s.max_depth),
        IntegratorKind::Path => format!(
            "path {}, max depth {}, {} spp",
            s.model.name(),
            s.max_depth,
            s.spp
        ),
    }
}

/// The three-panel figure: local (same model) | Whitted | FLIP heat map of local against Whitted.
pub fn side_by_side_figure(c: &Comparison) -> image::RgbImage {
    let local = &c.renders[c.local_same_model];
    let whitted = c.whitted();
    let caption = |r: &CompareRender| {
        let rays = &r.output.stats.rays;
        vec![
            model_label(&r.settings),
            format!(
                "{:.3} s, {} rays",
                r.output.seconds,
                rays_short(rays.total())
            ),
            format!(
                "cam {} shd {} refl {} refr {}",
                rays_short(rays.camera),
                rays_short(rays.shadow),
                rays_short(rays.reflection),
                rays_short(rays.refraction)
            ),
        ]
    };
    let film = &local.output.film;
    let map = heat_map(&local.flip_map, film.width(), film.height());
    let panels = [
        captioned(&srgb_image(&ImageRef::of_film(film)), &caption(local)),
        captioned(
            &srgb_image(&ImageRef::of_film(&whitted.output.film)),
            &caption(whitted),
        ),
        captioned(
            &map,
            &[
                "FLIP error, local vs whitted".to_string(),
                format!("mean {:.4}, RMSE {:.4}", local.error.flip, local.error.rmse),
                format!(
                    "{:.1}% of pixels change > 1/255",
                    100.0 * c.split.changed_vs_local
                ),
            ],
        ),
    ];
    side_by_side(&panels, 6)
}

fn rays_json(out: &RenderOutput) -> serde_json::Value {
    let r = &out.stats.rays;
    json!({
        "camera": r.camera,
        "shadow": r.shadow,
        "reflection": r.reflection,
        "refraction": r.refraction,
        "total": r.total(),
    })
}

/// `compare.json`.
pub fn compare_json(scene_path: &Path, c: &Comparison) -> serde_json::Value {
    let s = &c.reference().settings;
    let renders: Vec<serde_json::Value> = c
        .renders
        .iter()
        .map(|r| {
            json!({
                "name": r.name,
                "integrator": r.settings.integrator.name(),
                "model": r.settings.model.name(),
                "seconds": r.output.seconds,
                "threads": r.output.threads,
                "rays": rays_json(&r.output),
                "rays_saved_by_adc": r.output.stats.rays_saved_by_adc,
                "rays_cut_by_max_depth": r.output.stats.rays_cut_by_max_depth,
                "deepest_level": r.output.stats.deepest_level,
                "nonfinite_samples": r.output.stats.nonfinite_samples,
                "error_vs_whitted": {
                    "rmse": r.error.rmse,
                    "relmse": r.error.relmse,
                    "psnr": json_value(r.error.psnr),
                    "flip": r.error.flip,
                },
                "files": { "exr": format!("{}.exr", r.name), "png": format!("{}.png", r.name) },
            })
        })
        .collect();
    let sp = &c.split;
    json!({
        "scene": scene_path.display().to_string(),
        "width": s.width,
        "height": s.height,
        "spp": s.spp,
        "max_depth": s.max_depth,
        "min_weight": s.min_weight,
        "seed": s.seed,
        "threads": c.reference().output.threads,
        "reference": c.reference().name,
        "renders": renders,
        "global_adds": {
            "threshold": CHANGE_THRESHOLD,
            "changed_share_vs_local": sp.changed_vs_local,
            "changed_share_vs_base": sp.changed_vs_base,
            "by_effect": {
                "reflection": sp.reflection,
                "refraction": sp.refraction,
                "transmitted_shadow": sp.transmitted_shadow,
            },
            "planned": {
                "reflection": sp.reflection_planned,
                "refraction": sp.refraction_planned,
                "transmitted_shadow": sp.transmitted_shadow_planned,
            },
            "interaction_only": sp.interaction_only,
            "split_seconds": sp.extra_seconds,
            "method": "a pixel changes when the largest channel of |X - B| (linear) exceeds 1/255; each effect's share compares a render with that effect alone against the base B (local integrator, shadow rays stopped by any surface); changed_share_vs_local compares the Whitted render with the local render of the same model",
        },
        "metrics": {
            "rmse": "sqrt(mean((v - ref)^2)) on linear values, mean over all pixels and the R, G, B channels equally",
            "relmse": "mean((v - ref)^2 / (ref + 0.01)^2) on linear values (pbrt-v4), same averaging",
            "psnr": "10 log10(255^2 / MSE) of the 8-bit sRGB images in dB; \"inf\" for identical images",
            "flip": "mean LDR-FLIP (nv-flip, 67 pixels per degree) of the 8-bit sRGB images",
        },
    })
}

/// Four significant digits for tables (the JSON has every digit).
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        format_value(v)
    } else if (1e-3..1e4).contains(&v.abs()) {
        format!("{:.4}", v)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v:.3e}")
    }
}

fn pct(v: f64) -> String {
    format!("{:.2} %", 100.0 * v)
}

/// `compare.md`.
pub fn compare_markdown(scene_path: &Path, c: &Comparison) -> String {
    let s = &c.reference().settings;
    let mut md = String::new();
    md.push_str(&format!(
        "# illum compare: {}\n\n{}×{} pixels, {} spp, max depth {}, min weight {}, {} threads. \
         Errors are against the Whitted render.\n\n",
        scene_path.display(),
        s.width,
        s.height,
        s.spp,
        s.max_depth,
        crate::ladder::min_weight_label(s.min_weight),
        c.reference().output.threads
    ));
    md.push_str("| render | seconds | camera | shadow | reflection | refraction | total rays | RMSE | relMSE | PSNR (dB) | FLIP |\n");
    md.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in &c.renders {
        let rays = &r.output.stats.rays;
        md.push_str(&format!(
            "| {} | {:.4} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            model_label(&r.settings),
            r.output.seconds,
            rays.camera,
            rays.shadow,
            rays.reflection,
            rays.refraction,
            rays.total(),
            short(r.error.rmse),
            short(r.error.relmse),
            if r.error.psnr.is_finite() {
                format!("{:.2}", r.error.psnr)
            } else {
                "inf".to_string()
            },
            short(r.error.flip),
        ));
    }
    let sp = &c.split;
    let planned = |p: bool| if p { "" } else { " (not in the effect plan)" };
    md.push_str(&format!(
        "\n## What the global render adds\n\nShare of pixels whose value changes by more than 1/255 \
         (largest channel, linear values):\n\n\
         | change | pixels |\n|---|---:|\n\
         | Whitted vs local ({}) as rendered | {} |\n\
         | Whitted vs base (no reflection, refraction or transmitted shadow) | {} |\n\
         | reflection alone{} | {} |\n\
         | refraction alone{} | {} |\n\
         | transmitted shadow alone{} | {} |\n\
         | only through effects together | {} |\n\n",
        s.model.name(),
        pct(sp.changed_vs_local),
        pct(sp.changed_vs_base),
        planned(sp.reflection_planned),
        pct(sp.reflection),
        planned(sp.refraction_planned),
        pct(sp.refraction),
        planned(sp.transmitted_shadow_planned),
        pct(sp.transmitted_shadow),
        pct(sp.interaction_only),
    ));
    md.push_str(
        "Method: each effect's share compares a render with that effect alone against a base \
         render B (local integrator, shadow rays stopped by any surface, transmissive or not). \
         \"Reflection alone\" is the Whitted tracer without refraction rays or transmitted \
         shadows, \"refraction alone\" without mirror-reflection rays or transmitted shadows, \
         \"transmitted shadow alone\" the local integrator with shadow rays filtered by \
         `transmit` (illum's local render already has it: the shadow rule is the same under \
         both integrators, so the first row does not count it). Shares can overlap; the last row \
         counts pixels that change in the Whitted render only through two effects together \
         (e.g. a transmitted shadow seen in a mirror).\n\n",
    );
    md.push_str(&format!(
        "Metrics: RMSE = sqrt(mean((v − ref)²)) and relMSE = mean((v − ref)²/(ref + 0.01)²) \
         (pbrt-v4) on linear values, averaged over all pixels and the R, G, B channels equally; \
         PSNR = 10·log10(255²/MSE) on the 8-bit sRGB images (`inf` when identical); FLIP = mean \
         LDR-FLIP of the sRGB images (nv-flip, {} pixels per degree).\n",
        crate::metrics::FLIP_PIXELS_PER_DEGREE
    ));
    md
}
