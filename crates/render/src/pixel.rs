//! One camera sample ([`sample`]: where the integrator is chosen) and a fixed-AA pixel from
//! its samples ([`fixed_pixel`]). The tile loop (`frame`) and adaptive anti-aliasing
//! (`adaptive`) both build on this file, and it uses neither.

use crate::camera::Camera;
use crate::differential::{RayDifferential, camera_differential};
use crate::integrator::Tracer;
use crate::sampler::{PixelRng, grid_offset, mix64, permute, strata};
use crate::settings::IntegratorKind;
use crate::stats::RenderStats;
use crate::stream::SampleStream;
use illum_math::Rgb;

/// Which sample a camera sample is: sample `index` of pixel `(x, y)`, whose samples are
/// stratified on `grid` ([`strata`] of the pixel's sample count). The lens's and the path
/// tracer's random numbers are a function of it (and the seed) alone.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleKey {
    pub(crate) x: u32,
    pub(crate) y: u32,
    pub(crate) index: u32,
    pub(crate) grid: (u32, u32),
    /// [`SampleStream::pixel_hash`] of `(x, y)`.
    pub(crate) pixel: u64,
}

impl SampleKey {
    /// Sample `index` of pixel `(x, y)` on `grid`.
    #[inline]
    pub(crate) fn new(x: u32, y: u32, index: u32, grid: (u32, u32)) -> SampleKey {
        SampleKey::of_pixel(x, y, SampleStream::pixel_hash(x, y), index, grid)
    }

    /// [`SampleKey::new`] with the pixel's hash already computed.
    #[inline]
    fn of_pixel(x: u32, y: u32, pixel: u64, index: u32, grid: (u32, u32)) -> SampleKey {
        SampleKey {
            x,
            y,
            index,
            grid,
            pixel,
        }
    }
}

/// The lens position of sample `key` in [0, 1)², stratified like the film positions: on the
/// same grid, but each sample's lens stratum is its film stratum's image under a permutation
/// drawn per pixel (pbrt's stratified sampler shuffles each dimension pair the same way), so the
/// lens strata do not follow the film strata. The jitter is the stream's first two numbers.
#[inline]
fn lens_position(key: SampleKey, seed: u64, stream: &mut SampleStream) -> [f32; 2] {
    let (nx, ny) = key.grid;
    let n = nx * ny;
    // A constant apart from the other per-pixel keys (sampler.rs, stream.rs).
    let shuffle =
        mix64(seed ^ ((u64::from(key.y) << 32) | u64::from(key.x)) ^ 0x2545_f491_4f6c_dd1d) as u32;
    let stratum = permute(key.index % n.max(1), n, shuffle);
    let [jx, jy] = stream.next_array();
    [
        ((stratum % nx) as f32 + jx) / nx as f32,
        ((stratum / nx) as f32 + jy) / ny as f32,
    ]
}

/// The offset rays of the camera sample at film position `(x, y)` through lens position `lens`
/// (`None`: the pinhole's). Through a lens they start at the sample's own lens point and pass
/// through the plane-of-focus points of the film positions `s` right and down (pbrt-v4's
/// thin-lens ray differentials), so the footprint is the pinhole's at every depth; offset rays
/// from the eye would add the lens offset to it off focus.
#[inline]
pub(crate) fn sample_differential(
    camera: &Camera,
    (x, y): (f32, f32),
    (width, height): (u32, u32),
    s: f32,
    lens: Option<[f32; 2]>,
) -> Option<RayDifferential> {
    let Some(u) = lens else {
        return camera_differential(camera, (x, y), (width, height), s);
    };
    let rx = camera.lens_ray(x + s, y, width, height, u)?;
    let ry = camera.lens_ray(x, y + s, width, height, u)?;
    Some(RayDifferential {
        rx_origin: rx.origin,
        rx_dir: rx.dir,
        ry_origin: ry.origin,
        ry_dir: ry.dir,
    })
}

/// One camera sample at film position `(fx, fy)`: never NaN or infinite.
#[inline]
pub(crate) fn sample(
    tracer: &Tracer<'_>,
    camera: &Camera,
    fx: f32,
    fy: f32,
    key: SampleKey,
    stats: &mut RenderStats,
) -> Rgb {
    let s = tracer.settings;
    stats.samples += 1;
    // A pinhole draws nothing from the stream; a lens takes its first two numbers.
    let mut stream = SampleStream::of_pixel(key.pixel, key.index, s.seed);
    let lens = camera
        .lens()
        .map(|_| lens_position(key, s.seed, &mut stream));
    let ray = match lens {
        Some(u) => camera.lens_ray(fx, fy, s.width, s.height, u),
        None => camera.ray(fx, fy, s.width, s.height),
    };
    let Some(ray) = ray else {
        stats.nonfinite_samples += 1;
        return Rgb::ZERO;
    };
    stats.rays.camera += 1;
    // Only texture lookups read the differential.
    let diff = if tracer.world.textures.images.is_empty() {
        None
    } else {
        let spacing = 1.0 / (s.spp.max(1) as f32).sqrt();
        sample_differential(camera, (fx, fy), (s.width, s.height), spacing, lens)
    };
    // One arm per integrator, each in its own file.
    let value = match s.integrator {
        // One tracer (integrator.rs): the local integrator is the Whitted tracer with the
        // effect plan's secondary rays off. Its area lights' samples come from the sample's
        // stream, after the lens's.
        IntegratorKind::Local | IntegratorKind::Whitted => {
            let mut deepest = 0;
            let value = tracer.radiance_with_differential(
                (&ray, diff.as_ref()),
                0,
                Rgb::ONE,
                &mut stream,
                stats,
                &mut deepest,
            );
            stats.record_tree_depth(deepest);
            value
        }
        // Path tracing (path.rs): its random numbers from the sample's own stream.
        IntegratorKind::Path => {
            tracer.path_radiance_with_differential(&ray, diff, &mut stream, stats)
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

/// Pixel `(x, y)` as the box-filtered mean of its samples `range` of `spp` stratified jittered
/// ones (1 = the pixel centre); the jitter depends only on the pixel, the sample index and the
/// seed, so a slice `A..B` traces the samples a render of all `spp` traces.
#[inline]
pub(crate) fn fixed_pixel(
    tracer: &Tracer<'_>,
    camera: &Camera,
    (x, y): (u32, u32),
    spp: u32,
    range: std::ops::Range<u32>,
    stats: &mut RenderStats,
) -> Rgb {
    let pixel = SampleStream::pixel_hash(x, y);
    let inv_count = 1.0 / range.len().max(1) as f32;
    if spp == 1 {
        // The pixel centre (`grid_offset` draws nothing for one sample): no generator and no
        // grid to set up.
        let mut sum = Rgb::ZERO;
        for index in range {
            let key = SampleKey::of_pixel(x, y, pixel, index, (1, 1));
            sum += sample(tracer, camera, x as f32 + 0.5, y as f32 + 0.5, key, stats);
        }
        return sum * inv_count;
    }
    let mut rng = PixelRng::new(x, y, tracer.settings.seed);
    // `grid_offset` draws two numbers per sample when there is more than one.
    if spp > 1 {
        rng.skip(2 * u64::from(range.start));
    }
    // The stratification grid once per pixel, not per sample.
    let grid = strata(spp);
    let mut sum = Rgb::ZERO;
    for index in range {
        let (dx, dy) = grid_offset(index, grid, &mut rng);
        let key = SampleKey::of_pixel(x, y, pixel, index, grid);
        sum += sample(tracer, camera, x as f32 + dx, y as f32 + dy, key, stats);
    }
    sum * inv_count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;
    use illum_math::Vec3A;

    /// Off focus, a lens sample's footprint on a plane facing the camera is the pinhole's:
    /// both pairs of rays meet the same plane-of-focus points, so they spread alike with depth.
    #[test]
    fn a_lens_samples_footprint_is_the_pinholes_at_every_depth() {
        let pinhole = Camera::new(
            Vec3A::ZERO,
            -Vec3A::Z,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 40.0 },
        )
        .unwrap();
        let lens = pinhole.with_lens(0.25, Some(4.0)).unwrap();
        let (film, dims, s, u) = ((20.3, 11.7), (32, 24), 0.5, [0.95, 0.1]);
        let n = Vec3A::Z;
        for depth in [1.5f32, 4.0, 9.0] {
            let on_plane =
                |r: illum_math::Ray| r.origin + r.dir * ((-depth - r.origin.z) / r.dir.z);
            let p_pin = on_plane(pinhole.ray(film.0, film.1, dims.0, dims.1).unwrap());
            let p_lens = on_plane(lens.lens_ray(film.0, film.1, dims.0, dims.1, u).unwrap());
            let d_pin = sample_differential(&pinhole, film, dims, s, None).unwrap();
            let d_lens = sample_differential(&lens, film, dims, s, Some(u)).unwrap();
            let (px, py) = d_pin.footprint(p_pin, n).unwrap();
            let (lx, ly) = d_lens.footprint(p_lens, n).unwrap();
            let (want, got) = ((px - p_pin, py - p_pin), (lx - p_lens, ly - p_lens));
            let tol = 1e-4 * want.0.length();
            assert!(
                (got.0 - want.0).length() < tol && (got.1 - want.1).length() < tol,
                "depth {depth}: lens footprint {got:?}, pinhole {want:?}"
            );
        }
    }
}
