//! The display transform of 8-bit output: an exposure scale, then a tone curve, applied to each
//! linear channel just before the sRGB encode of a PNG. EXR output never passes through here:
//! it keeps the linear radiance the renderer computed.

/// How linear radiance (after the exposure scale) maps into [0, 1] before the sRGB encode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ToneCurve {
    /// Clamp to [0, 1] (what the sRGB encode does anyway): today's PNGs.
    #[default]
    None,
    /// Reinhard et al. 2002, "Photographic Tone Reproduction for Digital Images", the global
    /// operator x / (1 + x), applied per RGB channel.
    Reinhard,
    /// Narkowicz 2015, "ACES Filmic Tone Mapping Curve": the rational fit
    /// x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14) of the ACES RRT + ODT, clamped to [0, 1],
    /// per channel, with no pre-scale of its own (`--exposure` is the only scale).
    Aces,
}

/// Every curve with its name in scene files and on the command line.
pub const TONE_CURVES: &[(&str, ToneCurve)] = &[
    ("none", ToneCurve::None),
    ("reinhard", ToneCurve::Reinhard),
    ("aces", ToneCurve::Aces),
];

/// Largest |exposure| in stops accepted: 2^±32 spans any radiance an f32 film holds usefully.
pub const MAX_EXPOSURE: f32 = 32.0;

impl ToneCurve {
    pub fn name(self) -> &'static str {
        match self {
            ToneCurve::None => "none",
            ToneCurve::Reinhard => "reinhard",
            ToneCurve::Aces => "aces",
        }
    }

    pub fn from_name(name: &str) -> Option<ToneCurve> {
        TONE_CURVES.iter().find(|c| c.0 == name).map(|c| c.1)
    }

    /// The curve at `x` (≥ 0, finite or +∞; NaN and negative values map to 0).
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        // `max` drops NaN; the upper bound keeps ∞/∞ out of the rational curves.
        let x = x.max(0.0);
        match self {
            ToneCurve::None => x.min(1.0),
            ToneCurve::Reinhard => {
                let x = x.min(f32::MAX);
                x / (1.0 + x)
            }
            ToneCurve::Aces => {
                // The fit reaches 1 at x ≈ 7.25 and stays above it: clamping x at 16 changes
                // no result and keeps the products finite.
                let x = x.min(16.0);
                let y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
                y.clamp(0.0, 1.0)
            }
        }
    }
}

/// Exposure and curve together: what a PNG writer applies to every channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tone {
    /// 2^exposure, the linear scale.
    scale: f32,
    curve: ToneCurve,
}

impl Tone {
    /// The identity: exposure 0, no curve (a PNG is then the clamped sRGB encode alone).
    pub const IDENTITY: Tone = Tone {
        scale: 1.0,
        curve: ToneCurve::None,
    };

    /// `exposure` in stops (EV): radiance is scaled by 2^exposure before the curve.
    pub fn new(exposure: f32, curve: ToneCurve) -> Tone {
        Tone {
            // In f64 so that whole stops give exact powers of two.
            scale: (f64::from(exposure)).exp2() as f32,
            curve,
        }
    }

    /// Whether the transform changes nothing (the sRGB encode clamps to [0, 1] by itself).
    pub fn is_identity(&self) -> bool {
        self.scale == 1.0 && self.curve == ToneCurve::None
    }

    /// One linear channel, exposed and tone mapped, in [0, 1].
    #[inline]
    pub fn map(&self, linear: f32) -> f32 {
        self.curve.apply(linear * self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_at_closed_form_points() {
        // Reinhard: x / (1 + x): 1 → 1/2, 3 → 3/4, 0 → 0, ∞ → 1.
        assert_eq!(ToneCurve::Reinhard.apply(1.0), 0.5);
        assert_eq!(ToneCurve::Reinhard.apply(3.0), 0.75);
        assert_eq!(ToneCurve::Reinhard.apply(0.0), 0.0);
        assert_eq!(ToneCurve::Reinhard.apply(f32::INFINITY), 1.0);
        assert_eq!(ToneCurve::Reinhard.apply(f32::MAX), 1.0);
        // ACES (Narkowicz): 1 → 2.54 / 3.16; 0.5 → 0.64 / 0.9325; 0 → 0; large → 1.
        let aces = |x: f64| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
        for x in [0.18f32, 0.5, 1.0, 2.0, 4.0] {
            let want = aces(f64::from(x)).min(1.0);
            let got = f64::from(ToneCurve::Aces.apply(x));
            assert!((got - want).abs() < 1e-6, "aces({x}) = {got}, want {want}");
        }
        assert!((ToneCurve::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-6);
        assert_eq!(ToneCurve::Aces.apply(0.0), 0.0);
        assert_eq!(ToneCurve::Aces.apply(7.5), 1.0);
        assert_eq!(ToneCurve::Aces.apply(1e30), 1.0);
        assert_eq!(ToneCurve::Aces.apply(f32::INFINITY), 1.0);
        // None clamps.
        assert_eq!(ToneCurve::None.apply(0.25), 0.25);
        assert_eq!(ToneCurve::None.apply(7.0), 1.0);
        for c in [ToneCurve::None, ToneCurve::Reinhard, ToneCurve::Aces] {
            assert_eq!(c.apply(f32::NAN), 0.0, "{c:?}");
            assert_eq!(c.apply(-2.0), 0.0, "{c:?}");
        }
    }

    #[test]
    fn the_aces_fit_is_monotone_and_reaches_one_where_clamped() {
        // Clamping the input at 16 is exact only if the fit is ≥ 1 from there on.
        let mut last = 0.0f32;
        for i in 0..=2000 {
            let y = ToneCurve::Aces.apply(i as f32 * 0.01);
            assert!(y >= last, "monotone at {}", i as f32 * 0.01);
            last = y;
        }
        assert!(ToneCurve::Aces.apply(7.2) < 1.0 && ToneCurve::Aces.apply(7.3) == 1.0);
    }

    #[test]
    fn exposure_scales_by_powers_of_two() {
        assert_eq!(Tone::new(1.0, ToneCurve::None).map(0.25), 0.5);
        assert_eq!(Tone::new(-2.0, ToneCurve::None).map(2.0), 0.5);
        assert_eq!(Tone::new(0.5, ToneCurve::None).map(0.5), 0.5 * 2f32.sqrt());
        // Exposure before the curve: 2^1 · 0.5 = 1 → Reinhard 1/2.
        assert_eq!(Tone::new(1.0, ToneCurve::Reinhard).map(0.5), 0.5);
        assert!(Tone::new(0.0, ToneCurve::None).is_identity());
        assert!(!Tone::new(0.0, ToneCurve::Reinhard).is_identity());
        assert!(!Tone::new(1.0, ToneCurve::None).is_identity());
        assert_eq!(Tone::new(0.0, ToneCurve::None), Tone::IDENTITY);
        // The largest exposures stay finite scales; the curves saturate, never NaN.
        let big = Tone::new(MAX_EXPOSURE, ToneCurve::Reinhard);
        assert_eq!(big.map(f32::MAX), 1.0);
        assert_eq!(Tone::new(MAX_EXPOSURE, ToneCurve::Aces).map(f32::MAX), 1.0);
    }

    #[test]
    fn names_round_trip() {
        for &(name, c) in TONE_CURVES {
            assert_eq!(c.name(), name);
            assert_eq!(ToneCurve::from_name(name), Some(c));
        }
        assert_eq!(ToneCurve::from_name("filmic"), None);
    }
}
