//! What a render needs: geometry, materials, lights, camera and settings.

use crate::camera::Camera;
use crate::film::PixelWindow;
use illum_geometry::Accel;
use illum_math::Rgb;
use illum_shading::{Light, Material, ReflectionModel};

/// The scene content, independent of how it is rendered.
#[derive(Clone, Debug)]
pub struct World {
    pub accel: Accel,
    /// Indexed by [`illum_geometry::MaterialId`].
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Radiance of rays that hit nothing.
    pub background: Rgb,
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

/// How to render: every knob of the accuracy/time trade-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub integrator: IntegratorKind,
    pub model: ReflectionModel,
    /// Cap on the ray tree: 0 = camera rays only; each reflection or refraction adds a level.
    pub max_depth: u32,
    /// Samples per pixel (stratified, jittered, box-filtered; 1 = the pixel centre).
    pub spp: u32,
    /// Adaptive depth control: secondary rays whose path weight's largest channel is below
    /// this are not traced (Hall & Greenberg 1983; POV-Ray `adc_bailout` = 1/255). 0 disables.
    pub min_weight: f32,
    /// Changes the jitter of every pixel; the same seed gives the same bits.
    pub seed: u64,
    /// Render only this window of the frame (tiles for job schedulers); `None` = whole frame.
    pub window: Option<PixelWindow>,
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
