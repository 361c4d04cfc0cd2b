//! One camera sample ([`sample`]: where the integrator is chosen) and a fixed-AA pixel from
//! its samples ([`fixed_pixel`]). The tile loop (`frame`) and adaptive anti-aliasing
//! (`adaptive`) both build on this file, and it uses neither.

use crate::camera::Camera;
use crate::integrator::Tracer;
use crate::sampler::{PixelRng, sample_offset};
use crate::settings::IntegratorKind;
use crate::stats::RenderStats;
use illum_math::Rgb;

/// One camera sample at film position `(fx, fy)`: never NaN or infinite.
#[inline]
pub(crate) fn sample(
    tracer: &Tracer<'_>,
    camera: &Camera,
    fx: f32,
    fy: f32,
    stats: &mut RenderStats,
) -> Rgb {
    let s = tracer.settings;
    stats.samples += 1;
    let Some(ray) = camera.ray(fx, fy, s.width, s.height) else {
        stats.nonfinite_samples += 1;
        return Rgb::ZERO;
    };
    stats.rays.camera += 1;
    // One arm per integrator, each in its own file.
    let value = match s.integrator {
        // One tracer (integrator.rs): the local integrator is the Whitted tracer with the
        // effect plan's secondary rays off.
        IntegratorKind::Local | IntegratorKind::Whitted => {
            let mut deepest = 0;
            let value = tracer.radiance(&ray, 0, Rgb::ONE, stats, &mut deepest);
            stats.record_tree_depth(deepest);
            value
        }
    };
    // Last line of defence (pbrt-v4 does the same per camera sample): count and replace.
    if value.is_finite() {
        value
    } else {
        stats.nonfinite_samples += 1;
        Rgb::ZERO
    }
}

/// Pixel `(x, y)` as the box-filtered mean of `spp` stratified jittered samples (1 = the
/// pixel centre); the jitter depends only on the pixel and the seed.
#[inline]
pub(crate) fn fixed_pixel(
    tracer: &Tracer<'_>,
    camera: &Camera,
    x: u32,
    y: u32,
    spp: u32,
    stats: &mut RenderStats,
) -> Rgb {
    let mut rng = PixelRng::new(x, y, tracer.settings.seed);
    let mut sum = Rgb::ZERO;
    for k in 0..spp {
        let (dx, dy) = sample_offset(k, spp, &mut rng);
        sum += sample(tracer, camera, x as f32 + dx, y as f32 + dy, stats);
    }
    sum * (1.0 / spp as f32)
}
