//! Error metrics of a test image against a reference image of the same size.
//!
//! Definitions (README "Error metrics" repeats them for users):
//! - **RMSE**: `sqrt(mean((v − ref)²))` on linear radiance, the mean taken over every pixel and
//!   the three channels R, G, B with equal weight (the mean of the three per-channel means; the
//!   same thing, since every channel has the same number of pixels). No clamping.
//! - **relMSE**: pbrt-v4's relative MSE (its `MRSE`), `mean((v − ref)² / (ref + 0.01)²)`, same
//!   linear values, same averaging over pixels and channels. The 0.01 keeps black reference
//!   pixels from dividing by zero.
//! - **PSNR**: `10·log10(255² / MSE₈)` in dB, where `MSE₈` is the mean squared difference of the
//!   8-bit sRGB values (the PNG files), over pixels and channels. Identical images have
//!   `MSE₈ = 0` and PSNR = +∞, written `inf` in CSV, JSON and Markdown (JSON has no infinity).
//! - **FLIP**: NVIDIA's LDR-FLIP (Andersson et al. 2020) through the `nv-flip` crate, the mean of
//!   the per-pixel FLIP error map of the 8-bit sRGB images at 67 pixels per degree (FLIP's
//!   default: a 0.7 m wide monitor of 3840 pixels seen from 0.7 m). 0 = identical, 1 = maximal.

use illum_math::Rgb;
use illum_render::output::srgb_encode;

/// The four error metrics of one image against a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorMetrics {
    pub rmse: f64,
    pub relmse: f64,
    /// +∞ for images whose 8-bit sRGB values are identical.
    pub psnr: f64,
    pub flip: f64,
}

impl ErrorMetrics {
    /// The metrics of an image against itself.
    pub const ZERO: ErrorMetrics = ErrorMetrics {
        rmse: 0.0,
        relmse: 0.0,
        psnr: f64::INFINITY,
        flip: 0.0,
    };
}

/// An image: linear RGB pixels, row-major, `width × height`.
#[derive(Clone, Copy, Debug)]
pub struct ImageRef<'a> {
    pub width: u32,
    pub height: u32,
    pub pixels: &'a [Rgb],
}

impl<'a> ImageRef<'a> {
    pub fn of_film(film: &'a illum_render::Film) -> ImageRef<'a> {
        ImageRef {
            width: film.width(),
            height: film.height(),
            pixels: &film.pixels,
        }
    }

    /// 8-bit sRGB bytes (what the PNG files hold).
    pub fn srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| [srgb_encode(p.x), srgb_encode(p.y), srgb_encode(p.z)])
            .collect()
    }
}

fn channels(p: Rgb) -> [f64; 3] {
    [f64::from(p.x), f64::from(p.y), f64::from(p.z)]
}

fn check_sizes(test: &ImageRef<'_>, reference: &ImageRef<'_>) {
    assert_eq!(
        (test.width, test.height),
        (reference.width, reference.height),
        "images of different sizes"
    );
    assert_eq!(test.pixels.len(), (test.width * test.height) as usize);
    assert_eq!(reference.pixels.len(), test.pixels.len());
}

/// The mean of `term(v, ref)` over every pixel and the three channels, on linear values.
fn channel_mean(
    test: &ImageRef<'_>,
    reference: &ImageRef<'_>,
    term: impl Fn(f64, f64) -> f64,
) -> f64 {
    check_sizes(test, reference);
    let n = 3 * test.pixels.len();
    if n == 0 {
        return 0.0;
    }
    let sum: f64 = test
        .pixels
        .iter()
        .zip(reference.pixels)
        .map(|(&t, &r)| {
            let (t, r) = (channels(t), channels(r));
            (0..3).map(|c| term(t[c], r[c])).sum::<f64>()
        })
        .sum();
    sum / n as f64
}

/// Root mean squared error on linear values (mean over pixels and the three channels).
pub fn rmse(test: &ImageRef<'_>, reference: &ImageRef<'_>) -> f64 {
    channel_mean(test, reference, |v, r| (v - r).powi(2)).sqrt()
}

/// pbrt-v4's relative MSE: `mean((v − ref)² / (ref + 0.01)²)` over pixels and channels.
pub fn relmse(test: &ImageRef<'_>, reference: &ImageRef<'_>) -> f64 {
    channel_mean(test, reference, |v, r| (v - r).powi(2) / (r + 0.01).powi(2))
}

/// PSNR in dB of 8-bit sRGB bytes (any layout, same length): `10·log10(255²/MSE)`, +∞ when equal.
pub fn psnr_srgb8(test: &[u8], reference: &[u8]) -> f64 {
    assert_eq!(test.len(), reference.len(), "images of different sizes");
    if test.is_empty() {
        return f64::INFINITY;
    }
    let sum: f64 = test
        .iter()
        .zip(reference)
        .map(|(&a, &b)| (f64::from(a) - f64::from(b)).powi(2))
        .sum();
    let mse = sum / test.len() as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// FLIP's default viewing condition: 67 pixels per degree.
pub const FLIP_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// The per-pixel LDR-FLIP error map (values in [0, 1], row-major) of two 8-bit sRGB RGB images.
pub fn flip_map(test: &[u8], reference: &[u8], width: u32, height: u32) -> Vec<f32> {
    assert_eq!(test.len(), reference.len(), "images of different sizes");
    assert_eq!(test.len(), 3 * (width * height) as usize);
    if test == reference {
        // FLIP of identical images is 0 by definition; skip the filters (also for empty images,
        // which the C++ code does not accept).
        return vec![0.0; (width * height) as usize];
    }
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference);
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test);
    nv_flip::flip(r, t, FLIP_PIXELS_PER_DEGREE).to_vec()
}

/// Mean of an error map.
pub fn mean(map: &[f32]) -> f64 {
    if map.is_empty() {
        return 0.0;
    }
    map.iter().map(|&v| f64::from(v)).sum::<f64>() / map.len() as f64
}

/// All four metrics, plus the FLIP error map (for heat maps).
pub fn measure(test: &ImageRef<'_>, reference: &ImageRef<'_>) -> (ErrorMetrics, Vec<f32>) {
    check_sizes(test, reference);
    let (t8, r8) = (test.srgb8(), reference.srgb8());
    let map = flip_map(&t8, &r8, test.width, test.height);
    let metrics = ErrorMetrics {
        rmse: rmse(test, reference),
        relmse: relmse(test, reference),
        psnr: psnr_srgb8(&t8, &r8),
        flip: mean(&map),
    };
    (metrics, map)
}

/// A metric as written in CSV, JSON strings and Markdown: shortest round-trip decimal, `inf`
/// for +∞ (PSNR of identical images).
pub fn format_value(v: f64) -> String {
    if v == f64::INFINITY {
        "inf".to_string()
    } else if v.is_nan() {
        "nan".to_string()
    } else {
        format!("{v}")
    }
}

/// A metric as a JSON value: a number, or the string `"inf"` for +∞.
pub fn json_value(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::String(format_value(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(pixels: &[Rgb], w: u32) -> ImageRef<'_> {
        ImageRef {
            width: w,
            height: pixels.len() as u32 / w,
            pixels,
        }
    }

    #[test]
    fn rmse_and_relmse_by_hand() {
        // Two pixels; differences per channel: (0.1, 0, 0.3) and (0, 0.2, 0).
        let reference = [Rgb::new(0.5, 0.0, 1.0), Rgb::new(0.09, 0.19, 0.0)];
        let test = [Rgb::new(0.6, 0.0, 0.7), Rgb::new(0.09, 0.39, 0.0)];
        let (t, r) = (img(&test, 2), img(&reference, 2));
        // MSE = (0.01 + 0.09 + 0.04) / 6 = 0.14 / 6.
        let expect_rmse = (0.14f64 / 6.0).sqrt();
        assert!(
            (rmse(&t, &r) - expect_rmse).abs() < 1e-6,
            "{}",
            rmse(&t, &r)
        );
        // relMSE = (0.01/0.51² + 0.09/1.01² + 0.04/0.2²) / 6.
        let expect_rel = (0.01 / 0.51f64.powi(2) + 0.09 / 1.01f64.powi(2) + 0.04 / 0.04) / 6.0;
        assert!(
            (relmse(&t, &r) - expect_rel).abs() < 1e-6,
            "{} vs {expect_rel}",
            relmse(&t, &r)
        );
        // Symmetric for RMSE, not for relMSE (the reference is in the denominator).
        assert!((rmse(&r, &t) - expect_rmse).abs() < 1e-6);
        assert!((relmse(&r, &t) - expect_rel).abs() > 1e-3);
    }

    #[test]
    fn relmse_of_a_black_reference_uses_the_0_01_guard() {
        let reference = [Rgb::ZERO];
        let test = [Rgb::new(0.01, 0.0, 0.0)];
        // (0.01)²/(0.01)² / 3 = 1/3.
        let v = relmse(&img(&test, 1), &img(&reference, 1));
        assert!((v - 1.0 / 3.0).abs() < 1e-6, "{v}");
    }

    #[test]
    fn psnr_by_hand_and_identical_is_infinite() {
        // One byte off by 255 among 4 bytes: MSE = 255²/4, PSNR = 10·log10(4) = 6.0206 dB.
        let a = [0u8, 10, 20, 255];
        let b = [0u8, 10, 20, 0];
        assert!((psnr_srgb8(&a, &b) - 10.0 * 4f64.log10()).abs() < 1e-9);
        // Off by 1 everywhere: MSE = 1, PSNR = 20·log10(255) = 48.1308 dB.
        let c = [1u8, 11, 21, 254];
        assert!((psnr_srgb8(&a, &c) - 20.0 * 255f64.log10()).abs() < 1e-9);
        assert_eq!(psnr_srgb8(&a, &a), f64::INFINITY);
        assert_eq!(format_value(psnr_srgb8(&a, &a)), "inf");
        assert_eq!(json_value(f64::INFINITY), serde_json::json!("inf"));
        assert_eq!(json_value(1.5), serde_json::json!(1.5));
    }

    #[test]
    fn psnr_is_on_the_srgb_bytes_not_linear_values() {
        // Linear 0.5 and 0.25 encode to 188 and 137: MSE₈ = 51², PSNR = 20·log10(255/51).
        let (a, b) = ([Rgb::splat(0.5)], [Rgb::splat(0.25)]);
        let (m, _) = measure(&img(&a, 1), &img(&b, 1));
        assert!(
            (m.psnr - 20.0 * (255.0f64 / 51.0).log10()).abs() < 1e-9,
            "{}",
            m.psnr
        );
    }

    #[test]
    fn identical_images_have_zero_error() {
        let px: Vec<Rgb> = (0..64)
            .map(|i| Rgb::new(i as f32 / 64.0, 0.3, 1.0 - i as f32 / 64.0))
            .collect();
        let (m, map) = measure(&img(&px, 8), &img(&px, 8));
        assert_eq!(m, ErrorMetrics::ZERO);
        assert!(map.iter().all(|&v| v == 0.0));
        // The C++ FLIP agrees when asked directly.
        let b = img(&px, 8).srgb8();
        let direct = nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(8, 8, &b),
            nv_flip::FlipImageRgb8::with_data(8, 8, &b),
            FLIP_PIXELS_PER_DEGREE,
        )
        .to_vec();
        assert!(direct.iter().all(|&v| v == 0.0), "{direct:?}");
    }

    /// FLIP of two uniform images, in closed form. A constant image has no edges or points,
    /// so FLIP reduces to its colour term: the HyAB distance of the Hunt-adjusted CIELab colours
    /// raised to qc = 0.7, remapped so that pc·cmax ↦ pt = 0.95 and cmax ↦ 1, with cmax the
    /// distance from linear green to linear blue (Andersson et al. 2020, section 4.1; constants
    /// qc, pc, pt from the paper). Inputs are linear RGB.
    fn uniform_flip(p: [f64; 3], q: [f64; 3]) -> f64 {
        fn lab(rgb: [f64; 3]) -> [f64; 3] {
            // sRGB (D65) to XYZ, then CIELab with the D65 white; the FLIP paper's pipeline.
            let m = [
                [0.412_391, 0.357_584, 0.180_481],
                [0.212_639, 0.715_169, 0.072_192],
                [0.019_331, 0.119_195, 0.950_532],
            ];
            let white = [0.950_428_545, 1.0, 1.088_900_371];
            let f = |t: f64| {
                let d = 6.0 / 29.0;
                if t > d * d * d {
                    t.cbrt()
                } else {
                    t / (3.0 * d * d) + 4.0 / 29.0
                }
            };
            let xyz: Vec<f64> = (0..3)
                .map(|i| (m[i][0] * rgb[0] + m[i][1] * rgb[1] + m[i][2] * rgb[2]) / white[i])
                .map(f)
                .collect();
            let l = 116.0 * xyz[1] - 16.0;
            let (a, b) = (500.0 * (xyz[0] - xyz[1]), 200.0 * (xyz[1] - xyz[2]));
            // Hunt adjustment: chroma scaled by 0.01·L.
            [l, 0.01 * l * a, 0.01 * l * b]
        }
        let hyab = |p: [f64; 3], q: [f64; 3]| {
            (p[0] - q[0]).abs() + ((p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        let (qc, pc, pt) = (0.7, 0.4, 0.95);
        let cmax = hyab(lab([0.0, 1.0, 0.0]), lab([0.0, 0.0, 1.0])).powf(qc);
        let d = hyab(lab(p), lab(q)).powf(qc);
        if d < pc * cmax {
            d * pt / (pc * cmax)
        } else {
            pt + (d - pc * cmax) / (cmax - pc * cmax) * (1.0 - pt)
        }
    }

    #[test]
    fn flip_of_dark_grey_against_black_matches_the_closed_form() {
        // sRGB byte 71 (L* ≈ 30): 30^0.7 = 10.8 lies below pc·cmax, the lower (linear) branch.
        let g = f64::from(illum_render::output::srgb_decode(71));
        let expected = uniform_flip([g; 3], [0.0; 3]);
        assert!(expected > 0.3 && expected < 0.95, "{expected}");
        let grey = vec![Rgb::splat(g as f32); 16 * 16];
        let black = vec![Rgb::ZERO; 16 * 16];
        assert_eq!(img(&grey, 16).srgb8()[0], 71);
        let (m, _) = measure(&img(&grey, 16), &img(&black, 16));
        assert!((m.flip - expected).abs() < 1e-3, "{} vs {expected}", m.flip);
    }

    #[test]
    fn flip_of_black_against_white_matches_the_closed_form() {
        let expected = uniform_flip([0.0; 3], [1.0; 3]);
        // 100^0.7 = 25.1 lies above pc·cmax = 0.4·203.3^0.7 = 16.5: the upper branch, 0.9674.
        assert!((expected - 0.9674).abs() < 1e-4, "{expected}");
        let (w, h) = (16, 16);
        let black = vec![Rgb::ZERO; w * h];
        let white = vec![Rgb::ONE; w * h];
        let (m, map) = measure(&img(&black, w as u32), &img(&white, w as u32));
        assert!((m.flip - expected).abs() < 1e-3, "{} vs {expected}", m.flip);
        assert!(map.iter().all(|&v| (f64::from(v) - expected).abs() < 1e-3));
        assert_eq!(m.psnr, 0.0, "MSE₈ = 255²");
        assert!((m.rmse - 1.0).abs() < 1e-12);
        // relMSE = 1/1.01² (test is black, reference white).
        assert!((m.relmse - 1.0 / 1.01f64.powi(2)).abs() < 1e-9);
    }
}
