//! The `[render]` table: image size, integrator, reflection model, depth, anti-aliasing, the
//! accelerator's build quality and the PNG display transform (exposure, tone curve). A new
//! setting is one key in [`RENDER_KEYS`] and one line in [`render`]; its default lives in
//! `RenderSettings::default()` (the one definition of them); a new integrator is one row of
//! `INTEGRATORS`.

use crate::limits::Limits;
use crate::toml_reader::{Result, Table, Value};
use illum_geometry::BvhQuality;
use illum_math::Rgb;
use illum_render::settings::MAX_AA_LEVEL;
use illum_render::tone::{MAX_EXPOSURE, TONE_CURVES};
use illum_render::{AaMode, IntegratorKind, RenderSettings};
use illum_shading::ReflectionModel;

pub const RENDER_KEYS: &[&str] = &[
    "width",
    "height",
    "integrator",
    "model",
    "max_depth",
    "spp",
    "background",
    "min_weight",
    "seed",
    "bvh",
    "aa",
    "aa_threshold",
    "aa_max_level",
    "aa_max_depth",
    "exposure",
    "tonemap",
    "light_samples",
];

/// The words of the keys that choose among a few values.
const INTEGRATORS: &[(&str, IntegratorKind)] = &[
    ("local", IntegratorKind::Local),
    ("whitted", IntegratorKind::Whitted),
    ("path", IntegratorKind::Path),
];
const MODELS: &[(&str, ReflectionModel)] = &[
    ("phong", ReflectionModel::Phong),
    ("blinn", ReflectionModel::Blinn),
];
const AA_MODES: &[(&str, AaMode)] = &[("fixed", AaMode::Fixed), ("adaptive", AaMode::Adaptive)];
const BVH_QUALITIES: &[(&str, BvhQuality)] = &[
    ("fast", BvhQuality::Fast),
    ("medium", BvhQuality::Medium),
    ("slow", BvhQuality::Slow),
];

/// What the `[render]` table sets.
pub struct RenderTable {
    pub settings: RenderSettings,
    pub background: Rgb,
    pub bvh: BvhQuality,
}

impl Default for RenderTable {
    fn default() -> RenderTable {
        RenderTable {
            settings: RenderSettings::default(),
            background: Rgb::ZERO,
            bvh: BvhQuality::default(),
        }
    }
}

/// Reads `[render]`; settings beyond `limits` are errors at the key that breaks them.
pub fn render(t: &Table<'_, '_>, limits: &Limits) -> Result<RenderTable> {
    t.check_keys(RENDER_KEYS)?;
    let d = RenderSettings::default();
    let at_least_1 = |what: &'static str| {
        move |v: &Value<'_, '_>| match v.u32()? {
            0 => Err(v.error(format!("must be at least 1 {what}"))),
            x => Ok(x),
        }
    };
    let settings = RenderSettings {
        width: t.or("width", d.width, at_least_1("pixel"))?,
        height: t.or("height", d.height, at_least_1("pixel"))?,
        integrator: t.or("integrator", d.integrator, |v| v.one_of(INTEGRATORS))?,
        model: t.or("model", d.model, |v| v.one_of(MODELS))?,
        max_depth: t.or("max_depth", d.max_depth, |v| v.u32())?,
        spp: t.or("spp", d.spp, at_least_1("sample per pixel"))?,
        aa: t.or("aa", d.aa, |v| v.one_of(AA_MODES))?,
        aa_threshold: t.or("aa_threshold", d.aa_threshold, |v| v.non_negative())?,
        aa_max_level: aa_max_level(t, d.aa_max_level)?,
        min_weight: t.or("min_weight", d.min_weight, |v| v.non_negative())?,
        seed: t.or("seed", d.seed, |v| v.u64())?,
        light_samples: t.or("light_samples", d.light_samples, at_least_1("light sample"))?,
        window: None,
        sample_range: None,
        exposure: t.or("exposure", d.exposure, exposure)?,
        tonemap: t.or("tonemap", d.tonemap, |v| v.one_of(TONE_CURVES))?,
        ..d
    };
    check_limits(t, &settings, limits)?;
    Ok(RenderTable {
        settings,
        background: t.or("background", Rgb::ZERO, |v| v.rgb())?,
        bvh: t.or("bvh", BvhQuality::default(), |v| v.one_of(BVH_QUALITIES))?,
    })
}

/// The scene's own settings within the limits, each error at the key that breaks it.
fn check_limits(t: &Table<'_, '_>, s: &RenderSettings, limits: &Limits) -> Result<()> {
    let at = |keys: &[&str], message: String| match keys.iter().find(|k| t.has(k)) {
        Some(k) => t.error_at(k, message),
        None => t.error(message),
    };
    limits
        .check_depth(s.max_depth)
        .map_err(|e| at(&["max_depth"], e.message))?;
    limits
        .check_samples(s.width, s.height, s.spp)
        .map_err(|e| at(&["spp", "width", "height"], e.message))?;
    limits
        .check_frame(u64::from(s.width) * u64::from(s.height))
        .map_err(|e| at(&["width", "height"], e.message))?;
    Ok(())
}

/// `exposure`: stops, finite and within ±[`MAX_EXPOSURE`].
fn exposure(v: &Value<'_, '_>) -> Result<f32> {
    let x = v.f32()?;
    if x.abs() > MAX_EXPOSURE {
        return Err(v.error(format!(
            "must be within ±{MAX_EXPOSURE} stops (a scale of 2^exposure), found {x}"
        )));
    }
    Ok(x)
}

/// `aa_max_level` (alias `aa_max_depth`; giving both is an error), 0 ..= MAX_AA_LEVEL.
fn aa_max_level(t: &Table<'_, '_>, default: u32) -> Result<u32> {
    if let (true, Some(v)) = (t.has("aa_max_level"), t.get("aa_max_depth")) {
        return Err(v.error("`aa_max_depth` is another name for `aa_max_level`; give only one"));
    }
    let key = if t.has("aa_max_depth") {
        "aa_max_depth"
    } else {
        "aa_max_level"
    };
    t.or(key, default, |v| {
        let x = v.u32()?;
        if x > MAX_AA_LEVEL {
            Err(v.error(format!(
                "must be at most {MAX_AA_LEVEL} (a pixel split into 2^{MAX_AA_LEVEL} × 2^{MAX_AA_LEVEL} squares), found {x}"
            )))
        } else {
            Ok(x)
        }
    })
}
