//! Adaptive anti-aliasing (Whitted 1980, §"Anti-aliasing"): sample the pixel corners; where the
//! four corners of a square differ by more than a threshold, split it into four and sample the
//! five new points (edge midpoints and centre); recurse down to a maximum level. The pixel is
//! the area-weighted average of its leaf squares, each the mean of its four corners.
//!
//! Every sample depends only on its own film coordinates (dyadic fractions of the pixel grid,
//! exact in f32), so a corner shared by two pixels or two tiles has the same value whoever
//! traces it, and the image is the same bits for any thread count or tile schedule.

use crate::camera::Camera;
use crate::film::PixelWindow;
use crate::integrator::Tracer;
use crate::pixel::{SampleKey, sample};
use crate::stats::RenderStats;
use illum_math::{Rgb, Vec3A};

/// The sRGB transfer curve (IEC 61966-2-1) of a linear value clamped to [0, 1], unquantised:
/// the threshold compares what the eye sees on an 8-bit display, so an edge in a dark region
/// counts as much as one in a bright region.
#[inline]
fn srgb_curve(linear: f32) -> f32 {
    let v = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A sample with its sRGB encoding (for the contrast test).
#[derive(Clone, Copy)]
struct Corner {
    value: Rgb,
    encoded: Vec3A,
}

impl Corner {
    fn new(value: Rgb) -> Corner {
        Corner {
            value,
            encoded: Vec3A::new(
                srgb_curve(value.x),
                srgb_curve(value.y),
                srgb_curve(value.z),
            ),
        }
    }
}

/// True when the largest channel spread of the four corners exceeds `threshold`.
#[inline]
fn differs(c: &[Corner; 4], threshold: f32) -> bool {
    let lo = c[0]
        .encoded
        .min(c[1].encoded)
        .min(c[2].encoded.min(c[3].encoded));
    let hi = c[0]
        .encoded
        .max(c[1].encoded)
        .max(c[2].encoded.max(c[3].encoded));
    (hi - lo).max_element() > threshold
}

struct Refiner<'t, 'a> {
    tracer: &'t Tracer<'a>,
    camera: &'t Camera,
    threshold: f32,
    max_level: u32,
}

impl Refiner<'_, '_> {
    fn at(&self, x: f32, y: f32, stats: &mut RenderStats) -> Corner {
        // The key names the corner's pixel and its dyadic position in it (levels ≤ 8: a
        // multiple of 1/256), so area-light samples differ between corners and depend on the
        // position alone. The path tracer and a lens never sample adaptively (frame.rs).
        let frac = |c: f32| ((c.fract() * 256.0) as u32) & 255;
        let key = SampleKey::new(x as u32, y as u32, frac(x) | (frac(y) << 8), (1, 1));
        Corner::new(sample(self.tracer, self.camera, x, y, key, stats))
    }

    /// The mean radiance over the square `[x, x+size] × [y, y+size]` at subdivision `level`,
    /// given its corners (top-left, top-right, bottom-left, bottom-right).
    fn square(
        &self,
        x: f32,
        y: f32,
        size: f32,
        c: [Corner; 4],
        level: u32,
        stats: &mut RenderStats,
    ) -> Rgb {
        if level >= self.max_level || !differs(&c, self.threshold) {
            return (c[0].value + c[1].value + c[2].value + c[3].value) * 0.25;
        }
        let h = size * 0.5;
        let [tl, tr, bl, br] = c;
        let top = self.at(x + h, y, stats);
        let left = self.at(x, y + h, stats);
        let mid = self.at(x + h, y + h, stats);
        let right = self.at(x + size, y + h, stats);
        let bottom = self.at(x + h, y + size, stats);
        stats.aa_extra_samples += 5;
        let l = level + 1;
        let a = self.square(x, y, h, [tl, top, left, mid], l, stats);
        let b = self.square(x + h, y, h, [top, tr, mid, right], l, stats);
        let cc = self.square(x, y + h, h, [left, mid, bl, bottom], l, stats);
        let d = self.square(x + h, y + h, h, [mid, right, bottom, br], l, stats);
        (a + b + cc + d) * 0.25
    }
}

/// Renders `tile` with adaptive anti-aliasing; pixels row-major.
pub fn render_tile_adaptive(
    tracer: &Tracer<'_>,
    camera: &Camera,
    tile: PixelWindow,
    stats: &mut RenderStats,
) -> Vec<Rgb> {
    let s = tracer.settings;
    let r = Refiner {
        tracer,
        camera,
        threshold: s.aa_threshold,
        max_level: s.aa_max_level,
    };
    let (tw, th) = (tile.width() as usize, tile.height() as usize);
    let cw = tw + 1;
    // The tile's corner grid: one allocation per tile, none per ray.
    let mut corners = Vec::with_capacity(cw * (th + 1));
    for j in 0..=th {
        for i in 0..=tw {
            let (x, y) = ((tile.x0 as usize + i) as f32, (tile.y0 as usize + j) as f32);
            corners.push(r.at(x, y, stats));
        }
    }
    stats.aa_corner_samples += corners.len() as u64;
    let mut pixels = Vec::with_capacity(tile.area());
    for j in 0..th {
        for i in 0..tw {
            let c = [
                corners[j * cw + i],
                corners[j * cw + i + 1],
                corners[(j + 1) * cw + i],
                corners[(j + 1) * cw + i + 1],
            ];
            let (x, y) = ((tile.x0 as usize + i) as f32, (tile.y0 as usize + j) as f32);
            let before = stats.aa_extra_samples;
            pixels.push(r.square(x, y, 1.0, c, 0, stats));
            if stats.aa_extra_samples > before {
                stats.aa_subdivided_pixels += 1;
            }
        }
    }
    pixels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_matches_the_standard() {
        assert_eq!(srgb_curve(0.0), 0.0);
        assert!((srgb_curve(1.0) - 1.0).abs() < 1e-6);
        // IEC 61966-2-1: linear 0.5 encodes to 0.735357.
        assert!((srgb_curve(0.5) - 0.735_357).abs() < 1e-5);
        assert_eq!(srgb_curve(f32::NAN), 0.0);
        assert_eq!(srgb_curve(7.0), srgb_curve(1.0), "clamped");
    }

    #[test]
    fn contrast_test_uses_the_largest_channel_spread() {
        let c = |r: f32, g: f32| Corner::new(Rgb::new(r, g, 0.0));
        let flat = [c(0.2, 0.2); 4];
        assert!(!differs(&flat, 0.0), "identical corners never subdivide");
        let edge = [c(0.2, 0.2), c(0.2, 0.2), c(0.2, 0.2), c(0.2, 0.3)];
        let spread = srgb_curve(0.3) - srgb_curve(0.2);
        assert!(differs(&edge, spread - 1e-4));
        assert!(!differs(&edge, spread + 1e-4));
    }
}
