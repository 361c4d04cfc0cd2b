//! Flags shared by several commands, flattened into each command's own argument struct.
//! Every setting flag overrides the scene file's value; its help names the scene format's
//! default, taken from [`RenderSettings::default`] (the one definition of the defaults).

use crate::tile::{TileSpec, parse_crop, parse_tile};
use clap::{Args, ValueEnum};
use illum_render::tone::MAX_EXPOSURE;
use illum_render::{PixelWindow, RenderSettings, ToneCurve};
use std::fmt::Display;
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
pub enum IntegratorArg {
    Local,
    Whitted,
    /// Path tracing: the indirect light the ambient term stands in for
    Path,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum AaArg {
    /// `--spp` stratified samples in every pixel
    Fixed,
    /// Whitted (1980): pixel corners first, subdivide only where they differ
    Adaptive,
}

/// The PNG tone curves (`illum_render::tone`).
#[derive(Clone, Copy, ValueEnum)]
pub enum TonemapArg {
    /// Clamp to [0, 1]
    None,
    /// Reinhard et al. 2002: x / (1 + x) per channel
    Reinhard,
    /// Narkowicz 2015 ACES filmic fit: x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14)
    Aces,
}

impl TonemapArg {
    pub fn curve(self) -> ToneCurve {
        match self {
            TonemapArg::None => ToneCurve::None,
            TonemapArg::Reinhard => ToneCurve::Reinhard,
            TonemapArg::Aces => ToneCurve::Aces,
        }
    }
}

/// Parses `--exposure`: stops, finite, within ±`MAX_EXPOSURE`.
pub fn exposure(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if !(v.is_finite() && v.abs() <= MAX_EXPOSURE) {
        return Err(format!(
            "must be a finite number of stops within ±{MAX_EXPOSURE}, found {s}"
        ));
    }
    Ok(v)
}

/// The PNG display transform, shared by `render` and `merge`.
#[derive(Args, Clone, Default)]
pub struct ToneArgs {
    #[arg(long, value_name = "EV", value_parser = exposure, allow_negative_numbers = true,
          help = scene_default("PNG output: scale radiance by 2^EV before the tone curve (EXR \
          stays linear)", d().exposure))]
    pub exposure: Option<f32>,
    #[arg(long, value_enum, help = scene_default(
        "PNG output: the tone curve before the sRGB encode", d().tonemap.name()))]
    pub tonemap: Option<TonemapArg>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ModelArg {
    Phong,
    Blinn,
}

/// The scene format's defaults.
fn d() -> RenderSettings {
    RenderSettings::default()
}

/// A flag's help with the scene format's default for it.
pub fn scene_default(what: &str, value: impl Display) -> String {
    format!("{what} [scene default: {value}]")
}

/// `min_weight`'s default as a fraction (1/255) when it is one.
fn min_weight_default() -> String {
    illum_study::ladder::min_weight_label(d().min_weight)
}

/// Parses an integer flag value of at least `min`, saying so for a smaller one (clap's own
/// parser would read `-5` as a flag and suggest `-- -5`).
fn integer_at_least<T: TryFrom<i128>>(s: &str, min: i128) -> Result<T, String> {
    let v: i128 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a whole number"))?;
    if v < min {
        return Err(format!("must be ≥ {min}, found {v}"));
    }
    T::try_from(v).map_err(|_| format!("{v} is too large"))
}

pub fn positive_u32(s: &str) -> Result<u32, String> {
    integer_at_least(s, 1)
}

pub fn non_negative_u32(s: &str) -> Result<u32, String> {
    integer_at_least(s, 0)
}

fn non_negative_u64(s: &str) -> Result<u64, String> {
    integer_at_least(s, 0)
}

/// The deepest adaptive subdivision the renderer accepts (the scene loader's bound for
/// `aa_max_level`).
const MAX_AA_LEVEL: u32 = 8;

fn aa_level(s: &str) -> Result<u32, String> {
    let l: u32 = integer_at_least(s, 0)?;
    if l > MAX_AA_LEVEL {
        return Err(format!("must be ≤ {MAX_AA_LEVEL}, found {l}"));
    }
    Ok(l)
}

/// Settings shared by every command that renders.
#[derive(Args, Clone, Default)]
pub struct SettingsArgs {
    #[arg(long, value_enum, help = scene_default("Integrator", d().integrator.name()))]
    pub integrator: Option<IntegratorArg>,
    #[command(flatten)]
    pub frame: FrameArgs,
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true,
          help = scene_default("Samples per pixel, stratified and jittered", d().spp))]
    pub spp: Option<u32>,
    #[arg(long, value_enum, help = scene_default(
        "Anti-aliasing: fixed (--spp samples per pixel) or adaptive", d().aa.name()))]
    pub aa: Option<AaArg>,
    #[arg(long, allow_negative_numbers = true, help = scene_default(
        "Adaptive AA: subdivide where corner samples differ by more than this (largest \
         channel, sRGB-encoded, 0..1)", d().aa_threshold))]
    pub aa_threshold: Option<f32>,
    #[arg(long, value_parser = aa_level, allow_negative_numbers = true, help = scene_default(
        "Adaptive AA: deepest subdivision level, 0..=8 (level L splits a pixel into up to \
         2^L × 2^L squares)", d().aa_max_level))]
    pub aa_max_level: Option<u32>,
    #[arg(long, value_parser = non_negative_u32, allow_negative_numbers = true,
          help = scene_default("Ray-tree depth cap: 0 = camera rays only", d().max_depth))]
    pub max_depth: Option<u32>,
    #[arg(long, allow_negative_numbers = true, help = scene_default(
        "Adaptive depth control threshold; 0 disables it", min_weight_default()))]
    pub min_weight: Option<f32>,
    #[command(flatten)]
    pub tone: ToneArgs,
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true, help = scene_default(
        "Area lights: stratified samples per shading point (a light's own `samples` wins)",
        d().light_samples))]
    pub light_samples: Option<u32>,
}

/// The settings every rendering command lets a flag override: model, size, seed, threads, lens.
#[derive(Args, Clone, Default)]
pub struct FrameArgs {
    #[arg(long, value_enum, help = scene_default("Reflection model of the local terms (also at every Whitted hit)", d().model.name()))]
    pub model: Option<ModelArg>,
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true,
          help = scene_default("Image width in pixels", d().width))]
    pub width: Option<u32>,
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true,
          help = scene_default("Image height in pixels", d().height))]
    pub height: Option<u32>,
    #[arg(long, value_parser = non_negative_u64, allow_negative_numbers = true,
          help = scene_default("Sampling seed: the same seed gives the same image bits", d().seed))]
    pub seed: Option<u64>,
    /// Render threads [default: all cores]
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    pub threads: Option<u32>,
    /// Thin-lens aperture radius in scene units; 0 = pinhole [default: the scene's, else 0]
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub aperture_radius: Option<f32>,
    /// Thin lens: distance along the view direction that stays sharp (needed when the aperture
    /// is > 0) [default: the scene's]
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub focus_distance: Option<f32>,
}

/// Resource limits, checked before any work starts (see docs/reliability.md).
#[derive(Args, Clone, Default)]
pub struct LimitArgs {
    /// Largest width × height × spp (camera samples) [default: 10000000000]
    #[arg(long, value_name = "N", value_parser = non_negative_u64, allow_negative_numbers = true)]
    pub max_samples: Option<u64>,
    /// Largest max_depth accepted [default: 256]
    #[arg(long, value_name = "N", value_parser = non_negative_u32, allow_negative_numbers = true)]
    pub max_depth_limit: Option<u32>,
    /// Memory the frame and meshes may take, e.g. 512M, 16G [default: MemAvailable of /proc/meminfo]
    #[arg(long, value_name = "SIZE", value_parser = parse_memory)]
    pub max_memory: Option<u64>,
}

fn parse_memory(s: &str) -> Result<u64, String> {
    illum_scene::limits::parse_memory(s)
}

/// Which part of the frame to render.
#[derive(Args, Clone, Default)]
pub struct WindowArgs {
    /// Render only pixels x0 ≤ x < x1, y0 ≤ y < y1 of the frame (a tile EXR: data window = the
    /// crop, display window = the frame) [default: the whole frame]
    #[arg(long, value_name = "x0,y0,x1,y1", value_parser = parse_crop, conflicts_with = "tile")]
    pub crop: Option<PixelWindow>,
    /// Render tile I of N (0 ≤ I < N): the frame cut into N horizontal bands of whole rows
    /// [default: the whole frame]
    #[arg(long, value_name = "I/N", value_parser = parse_tile)]
    pub tile: Option<TileSpec>,
    /// Render only samples A..B of each pixel's spp (B exclusive); `illum merge` adds slices
    /// weighted by their sample counts [default: all samples]
    #[arg(long, value_name = "A..B", value_parser = crate::samples::parse_range)]
    pub spp_range: Option<crate::samples::SampleRange>,
}

/// What `compare` and `study` share: the scene, the output directory and the settings both
/// let a flag override.
#[derive(Args, Clone)]
pub struct MeasureArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Output directory (created if missing)
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub frame: FrameArgs,
    /// No progress bar and no summary [default: off]
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub limits: LimitArgs,
}

impl MeasureArgs {
    /// The settings these flags override; the command adds its own.
    pub fn overrides(&self) -> SettingsArgs {
        SettingsArgs {
            frame: self.frame.clone(),
            ..SettingsArgs::default()
        }
    }
}
