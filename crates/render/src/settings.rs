//! How to render: [`RenderSettings`], the integrator and anti-aliasing choices, and the
//! defaults. [`RenderSettings::default`] is THE set of defaults: the scene format's `[render]`
//! table and the CLI's flags fall back to it, and the `DEFAULT_*` constants name its fields for
//! the places (error messages, `--help`) that need one value alone.

use crate::film::PixelWindow;
use crate::tone::ToneCurve;
use illum_shading::ReflectionModel;

/// Which light transport computes a camera ray's radiance. Each variant is one integrator; the
/// renderer dispatches on it with a `match` (`pixel::sample`), one arm per integrator file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntegratorKind {
    /// Ray casting with the local model and hard shadows (no secondary rays but shadow rays).
    Local,
    /// Whitted (1980): the local model at every hit plus mirror reflection and refraction.
    Whitted,
    /// Unidirectional path tracing (Kajiya 1986): every interaction of surfaces and lights,
    /// the indirect light the ambient term stands in for included (`crate::path`).
    Path,
}

impl IntegratorKind {
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Local => "local",
            IntegratorKind::Whitted => "whitted",
            IntegratorKind::Path => "path",
        }
    }
}

/// How pixels are sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AaMode {
    /// `spp` stratified jittered samples per pixel (1 = the pixel centre), box filter.
    Fixed,
    /// Whitted (1980) adaptive anti-aliasing: trace the pixel corners, subdivide a square only
    /// where its corner samples differ by more than `aa_threshold`, down to `aa_max_level`.
    Adaptive,
}

impl AaMode {
    pub fn name(self) -> &'static str {
        match self {
            AaMode::Fixed => "fixed",
            AaMode::Adaptive => "adaptive",
        }
    }
}

/// How the path tracer finds area lights. Not a scene key or flag: tests and studies set it
/// to measure each strategy alone against their combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightSampling {
    /// Light samples and BSDF samples weighed by the power heuristic (Veach 1995).
    Mis,
    /// Light samples alone (weight 1); a BSDF-sampled ray that hits a light adds nothing.
    LightOnly,
    /// BSDF samples alone: no light samples for area lights where the path goes on.
    BsdfOnly,
}

/// Default image width in pixels.
pub const DEFAULT_WIDTH: u32 = 800;
/// Default image height in pixels.
pub const DEFAULT_HEIGHT: u32 = 600;
/// Default ray-tree depth cap: up to five reflections or refractions after the camera ray.
pub const DEFAULT_MAX_DEPTH: u32 = 5;
/// Default samples per pixel: one ray through each pixel centre.
pub const DEFAULT_SPP: u32 = 1;
/// Default adaptive anti-aliasing threshold: the largest channel difference between corner
/// samples, on sRGB-encoded values in [0, 1] (0.05 ≈ 13 of 255 levels: an edge visible at a glance).
pub const DEFAULT_AA_THRESHOLD: f32 = 0.05;
/// Default deepest subdivision: level 3 splits a pixel into at most 8×8 squares (81 samples).
pub const DEFAULT_AA_MAX_LEVEL: u32 = 3;
/// Deepest subdivision accepted (level 8: 256×256 squares, 66 049 samples in one pixel).
pub const MAX_AA_LEVEL: u32 = 8;
/// POV-Ray's `adc_bailout` default, 1/255: below this a ray cannot change an 8-bit pixel.
pub const DEFAULT_MIN_WEIGHT: f32 = 1.0 / 255.0;
/// Default sampling seed.
pub const DEFAULT_SEED: u64 = 0;
/// Default exposure in stops: radiance as rendered.
pub const DEFAULT_EXPOSURE: f32 = 0.0;
/// Default light samples per shading point for an area light without its own `samples`.
pub const DEFAULT_LIGHT_SAMPLES: u32 = 16;

/// Path tracer: bounces before Russian roulette may end a path (`crate::path`).
pub const ROULETTE_AFTER: u32 = 3;
/// Path tracer: the smallest survival probability of Russian roulette (bounds a survivor's
/// weight by 20).
pub const MIN_SURVIVAL: f32 = 0.05;

/// How to render: every knob of the accuracy/time trade-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub integrator: IntegratorKind,
    pub model: ReflectionModel,
    /// Cap on the ray tree: 0 = camera rays only; each reflection or refraction adds a level.
    pub max_depth: u32,
    /// Samples per pixel (stratified, jittered, box-filtered; 1 = the pixel centre). Used by
    /// [`AaMode::Fixed`] only.
    pub spp: u32,
    /// Fixed or adaptive anti-aliasing.
    pub aa: AaMode,
    /// Adaptive AA: subdivide where corner samples differ by more than this (largest channel,
    /// sRGB-encoded, clamped to [0, 1]).
    pub aa_threshold: f32,
    /// Adaptive AA: deepest subdivision level (0 = pixel corners only).
    pub aa_max_level: u32,
    /// Adaptive depth control: secondary rays whose path weight's largest channel is below
    /// this are not traced (Hall & Greenberg 1983; POV-Ray `adc_bailout` = 1/255). 0 disables.
    pub min_weight: f32,
    /// Changes the jitter of every pixel; the same seed gives the same bits.
    pub seed: u64,
    /// Stratified samples per shading point of an area light that does not give its own
    /// `samples` (the path tracer takes them at the first hit and one at later ones).
    pub light_samples: u32,
    /// The path tracer's strategy for area lights (default [`LightSampling::Mis`]).
    pub light_sampling: LightSampling,
    /// Render only this window of the frame (tiles for job schedulers); `None` = whole frame.
    pub window: Option<PixelWindow>,
    /// Fixed AA: trace only samples `A..B` of each pixel's `spp` (a slice of a progressive
    /// job; slices weighted by their sample counts add up to the full render). `None` = all.
    pub sample_range: Option<(u32, u32)>,
    /// PNG output: radiance is scaled by 2^exposure (stops, EV) before the tone curve. EXR
    /// output ignores it (linear radiance); its header records it.
    pub exposure: f32,
    /// PNG output: the tone curve after the exposure, before the sRGB encode (`crate::tone`).
    pub tonemap: ToneCurve,
}

impl Default for RenderSettings {
    /// The defaults of every setting: what a scene file's `[render]` table and the CLI's flags
    /// leave unsaid (README "Scene format"). The one definition; the `DEFAULT_*` constants
    /// are its fields.
    fn default() -> RenderSettings {
        RenderSettings {
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Phong,
            max_depth: DEFAULT_MAX_DEPTH,
            spp: DEFAULT_SPP,
            aa: AaMode::Fixed,
            aa_threshold: DEFAULT_AA_THRESHOLD,
            aa_max_level: DEFAULT_AA_MAX_LEVEL,
            min_weight: DEFAULT_MIN_WEIGHT,
            seed: DEFAULT_SEED,
            light_samples: DEFAULT_LIGHT_SAMPLES,
            light_sampling: LightSampling::Mis,
            window: None,
            sample_range: None,
            exposure: DEFAULT_EXPOSURE,
            tonemap: ToneCurve::None,
        }
    }
}

impl RenderSettings {
    /// What a PNG writer applies before the sRGB encode: [`Self::exposure`] and
    /// [`Self::tonemap`].
    pub fn tone(&self) -> crate::tone::Tone {
        crate::tone::Tone::new(self.exposure, self.tonemap)
    }

    /// The pixels to render: [`RenderSettings::window`] or the whole frame.
    pub fn window(&self) -> PixelWindow {
        self.window
            .unwrap_or(PixelWindow::full(self.width, self.height))
    }

    /// The samples of each pixel this render traces: `sample_range`, or `0..spp`.
    pub fn samples(&self) -> std::ops::Range<u32> {
        let (a, b) = self.sample_range.unwrap_or((0, self.spp.max(1)));
        a..b
    }
}
