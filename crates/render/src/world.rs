//! What a render needs: geometry, materials, lights, camera and settings.

use crate::camera::Camera;
use crate::film::PixelWindow;
use illum_geometry::{Accel, Primitive};
use illum_math::Rgb;
use illum_shading::{Light, Material, ReflectionModel};

/// The scene content, independent of how it is rendered.
#[derive(Clone, Debug)]
pub struct World {
    pub accel: Accel,
    /// The primitives `accel` was built from (input order): the effect plan reads their shapes
    /// to prove which lights can reach which surfaces.
    pub primitives: Vec<Primitive>,
    /// Indexed by [`illum_geometry::MaterialId`].
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Radiance of rays that hit nothing.
    pub background: Rgb,
}

impl World {
    /// Builds the accelerator over `primitives` and keeps them for the effect plan.
    pub fn new(
        primitives: Vec<Primitive>,
        materials: Vec<Material>,
        lights: Vec<Light>,
        background: Rgb,
    ) -> World {
        World {
            accel: Accel::build(&primitives),
            primitives,
            materials,
            lights,
            background,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntegratorKind {
    /// Ray casting with the local model and hard shadows (no secondary rays but shadow rays).
    Local,
    /// Whitted (1980): the local model at every hit plus mirror reflection and refraction.
    Whitted,
}

impl IntegratorKind {
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Local => "local",
            IntegratorKind::Whitted => "whitted",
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

/// Default adaptive anti-aliasing threshold: the largest channel difference between corner
/// samples, on sRGB-encoded values in [0, 1] (0.05 ≈ 13 of 255 levels: an edge visible at a glance).
pub const DEFAULT_AA_THRESHOLD: f32 = 0.05;
/// Default deepest subdivision: level 3 splits a pixel into at most 8×8 squares (81 samples).
pub const DEFAULT_AA_MAX_LEVEL: u32 = 3;
/// Deepest subdivision accepted (level 8: 256×256 squares, 66 049 samples in one pixel).
pub const MAX_AA_LEVEL: u32 = 8;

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
    /// Render only this window of the frame (tiles for job schedulers); `None` = whole frame.
    pub window: Option<PixelWindow>,
}

impl Default for RenderSettings {
    /// The scene format's defaults (README "Scene format").
    fn default() -> RenderSettings {
        RenderSettings {
            width: 800,
            height: 600,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Phong,
            max_depth: 5,
            spp: 1,
            aa: AaMode::Fixed,
            aa_threshold: DEFAULT_AA_THRESHOLD,
            aa_max_level: DEFAULT_AA_MAX_LEVEL,
            min_weight: 1.0 / 255.0,
            seed: 0,
            window: None,
        }
    }
}

impl RenderSettings {
    pub fn window(&self) -> PixelWindow {
        self.window
            .unwrap_or(PixelWindow::full(self.width, self.height))
    }
}

/// A loaded scene: world, camera and the settings the file asked for.
#[derive(Clone, Debug)]
pub struct Scene {
    pub world: World,
    pub camera: Camera,
    pub settings: RenderSettings,
}
