//! The ladder of accuracy settings that `illum study` sweeps.
//!
//! Every knob of the trade-off is a field of [`Setting`]; [`Setting::apply`] is the one place
//! a knob becomes a render setting, and [`KNOBS`] lists the CSV columns. The ladder varies one
//! knob at a time, in this order (rows of `study.csv` come out in it):
//!
//! 1. `integrator`: local (ray casting, hard shadows), at spp 1;
//! 2. `max_depth`: the Whitted tracer at depth 0, 1, …, top (default 8), `min_weight` 0, spp 1;
//! 3. `min_weight` (adaptive depth control): 1/1024, 1/255, 1/64, 1/16 at the top depth, spp 1
//!    (0 is the last row of step 2);
//! 4. `spp`: 4, 16, 64 at the top depth, `min_weight` 0 (spp 1 is the last row of step 2).
//!
//! A setting appears once: where a sweep would repeat a setting an earlier sweep already has,
//! the row is not repeated. The reference is the most accurate setting: Whitted, top depth,
//! `min_weight` 0, the largest spp — the last row.
//!
//! Extension points (knobs other work brings; each is a field of `Setting`, a column in
//! [`KNOBS`], a line in `apply` and a sweep here):
//! - adaptive anti-aliasing thresholds, once `RenderSettings` has the `aa` settings: a sweep
//!   after `spp`, the reference at the strictest threshold;
//! - tessellation levels with and without exact Newton refinement, for scenes with parametric
//!   surfaces, once the scene format has the per-object `tessellation` / `exact` knobs: a sweep
//!   only when the scene has such a surface.

use illum_render::{IntegratorKind, RenderSettings};

/// Which knob a row of the ladder varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sweep {
    Integrator,
    MaxDepth,
    MinWeight,
    Spp,
}

impl Sweep {
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Integrator => "integrator",
            Sweep::MaxDepth => "max_depth",
            Sweep::MinWeight => "min_weight",
            Sweep::Spp => "spp",
        }
    }
}

/// One point of the ladder: a value for every knob.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    pub integrator: IntegratorKind,
    pub max_depth: u32,
    /// Stored as the exact fraction's f32, labelled by [`min_weight_label`].
    pub min_weight: f32,
    pub spp: u32,
}

/// The knob columns of `study.csv`, in order.
pub const KNOBS: [&str; 4] = ["integrator", "max_depth", "min_weight", "spp"];

/// `min_weight` thresholds of the full ladder, as (denominator, label): 0 first, then the
/// adaptive-depth thresholds from strict to loose (1/255 is POV-Ray's `adc_bailout` default).
pub const MIN_WEIGHTS: [(u32, &str); 4] =
    [(1024, "1/1024"), (255, "1/255"), (64, "1/64"), (16, "1/16")];

/// Samples per pixel of the full ladder.
pub const SPPS: [u32; 4] = [1, 4, 16, 64];

/// The default top of the depth sweep.
pub const DEFAULT_TOP_DEPTH: u32 = 8;

/// The label of a `min_weight` value: `0`, `1/255`, …, or its decimal value.
pub fn min_weight_label(w: f32) -> String {
    if w == 0.0 {
        return "0".into();
    }
    for (d, label) in MIN_WEIGHTS {
        if w == 1.0 / d as f32 {
            return label.into();
        }
    }
    format!("{w}")
}

impl Setting {
    /// The render settings of this point: `base` (resolution, model, seed, camera-independent
    /// settings from the scene and flags) with every knob replaced.
    pub fn apply(&self, base: &RenderSettings) -> RenderSettings {
        RenderSettings {
            integrator: self.integrator,
            max_depth: self.max_depth,
            min_weight: self.min_weight,
            spp: self.spp,
            window: None,
            ..*base
        }
    }

    /// A short label for plots and tables, e.g. `whitted d8 w1/255 1spp`, `local 1spp`.
    pub fn label(&self) -> String {
        match self.integrator {
            IntegratorKind::Local => format!("local {}spp", self.spp),
            IntegratorKind::Whitted => format!(
                "whitted d{} w{} {}spp",
                self.max_depth,
                min_weight_label(self.min_weight),
                self.spp
            ),
        }
    }

    /// The knob values as CSV fields, in [`KNOBS`] order.
    pub fn knob_values(&self) -> [String; 4] {
        [
            self.integrator.name().to_string(),
            self.max_depth.to_string(),
            format!("{}", self.min_weight),
            self.spp.to_string(),
        ]
    }
}

/// One row of the ladder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub sweep: Sweep,
    pub setting: Setting,
}

/// The settings to sweep, in order, and which one is the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Ladder {
    pub steps: Vec<Step>,
    /// Index of the most accurate setting.
    pub reference: usize,
}

impl Ladder {
    /// The full ladder with the depth sweep going up to `top_depth`.
    pub fn full(top_depth: u32) -> Ladder {
        let weights: Vec<f32> = MIN_WEIGHTS.iter().map(|(d, _)| 1.0 / *d as f32).collect();
        Ladder::build(top_depth, &weights, &SPPS)
    }

    /// The small ladder of `--quick`: depth 0…2, `min_weight` 1/255, spp 1 and 4.
    pub fn quick() -> Ladder {
        Ladder::build(2, &[1.0 / 255.0], &[1, 4])
    }

    fn build(top_depth: u32, weights: &[f32], spps: &[u32]) -> Ladder {
        let whitted = |max_depth, min_weight, spp| Setting {
            integrator: IntegratorKind::Whitted,
            max_depth,
            min_weight,
            spp,
        };
        let mut steps: Vec<Step> = Vec::new();
        let mut push = |sweep, setting: Setting| {
            if !steps.iter().any(|s| s.setting == setting) {
                steps.push(Step { sweep, setting });
            }
        };
        push(
            Sweep::Integrator,
            Setting {
                integrator: IntegratorKind::Local,
                max_depth: top_depth,
                min_weight: 0.0,
                spp: 1,
            },
        );
        for d in 0..=top_depth {
            push(Sweep::MaxDepth, whitted(d, 0.0, 1));
        }
        for &w in weights {
            push(Sweep::MinWeight, whitted(top_depth, w, 1));
        }
        for &n in spps {
            push(Sweep::Spp, whitted(top_depth, 0.0, n));
        }
        let top_spp = spps.iter().copied().max().unwrap_or(1);
        let reference = steps
            .iter()
            .position(|s| s.setting == whitted(top_depth, 0.0, top_spp))
            .expect("the ladder holds its most accurate setting");
        Ladder { steps, reference }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_ladder_order_and_reference() {
        let l = Ladder::full(8);
        let labels: Vec<String> = l.steps.iter().map(|s| s.setting.label()).collect();
        let mut expect = vec!["local 1spp".to_string()];
        expect.extend((0..=8).map(|d| format!("whitted d{d} w0 1spp")));
        expect.extend(["1/1024", "1/255", "1/64", "1/16"].map(|w| format!("whitted d8 w{w} 1spp")));
        expect.extend([4, 16, 64].map(|n| format!("whitted d8 w0 {n}spp")));
        assert_eq!(labels, expect);
        assert_eq!(l.reference, l.steps.len() - 1);
        assert_eq!(l.steps[l.reference].setting.spp, 64);
    }

    #[test]
    fn quick_ladder() {
        let l = Ladder::quick();
        let labels: Vec<String> = l.steps.iter().map(|s| s.setting.label()).collect();
        assert_eq!(
            labels,
            [
                "local 1spp",
                "whitted d0 w0 1spp",
                "whitted d1 w0 1spp",
                "whitted d2 w0 1spp",
                "whitted d2 w1/255 1spp",
                "whitted d2 w0 4spp"
            ]
        );
        assert_eq!(l.reference, 5);
    }

    #[test]
    fn apply_replaces_every_knob_and_keeps_the_rest() {
        // From a scene file, so the test does not spell out every field of RenderSettings.
        let scene = illum_scene::load_str(
            "[render]\nwidth = 7\nheight = 5\nmodel = \"blinn\"\nspp = 9\nmin_weight = 0.5\nseed = 42\n\
             [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n",
            std::path::Path::new("t.toml"),
        )
        .expect("valid scene");
        let base = scene.scene.settings;
        let s = Setting {
            integrator: IntegratorKind::Whitted,
            max_depth: 3,
            min_weight: 1.0 / 64.0,
            spp: 16,
        }
        .apply(&base);
        assert_eq!(
            (s.integrator, s.max_depth, s.min_weight, s.spp),
            (IntegratorKind::Whitted, 3, 1.0 / 64.0, 16)
        );
        assert_eq!((s.width, s.height, s.seed, s.model), (7, 5, 42, base.model));
        assert_eq!(min_weight_label(1.0 / 255.0), "1/255");
        assert_eq!(min_weight_label(0.3), "0.3");
    }
}
