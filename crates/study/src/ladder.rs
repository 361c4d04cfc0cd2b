//! The ladder of accuracy settings that `illum study` sweeps.
//!
//! Every knob of the trade-off is a field of [`Setting`]; [`Setting::apply`] is the one place
//! a knob becomes a render setting, and [`KNOBS`] lists the CSV columns. The ladder varies one
//! knob at a time, in this order (rows of `study.csv` come out in it):
//!
//! 1. `integrator`: local (ray casting, hard shadows), at spp 1, with `max_depth` and
//!    `min_weight` 0: the local render traces no secondary rays, so it has no depth to cap and
//!    no weight to cut (the values in its row are what it renders with);
//! 2. `max_depth`: the Whitted tracer at depth 0, 1, …, top (default 8), `min_weight` 0, spp 1;
//! 3. `min_weight` (adaptive depth control): 1/1024, 1/255, 1/64, 1/16 at the top depth, spp 1
//!    (0 is the last row of step 2);
//! 4. `spp`: 4, 16, 64 at the top depth, `min_weight` 0 (spp 1 is the last row of step 2);
//! 5. `aa_threshold`: adaptive anti-aliasing (Whitted 1980) at thresholds 0.2, 0.1, 0.05, 0.02
//!    (max level 3), top depth, `min_weight` 0;
//! 6. `tessellation`, only for scenes with parametric surfaces: every parametric surface at
//!    4, 8, 16, 32 cells per unit of parameter, first with the grid as the surface
//!    (`exact = false`), then with exact Newton refinement (`exact = true`);
//! 7. `light_samples`, only for scenes with area lights ([`Ladder::with_light_samples`]): 1,
//!    4, 16, 64 stratified samples per shading point for every area light without its own
//!    `samples`, top depth, spp 1.
//!
//! A setting appears once: where a sweep would repeat a setting an earlier sweep already has,
//! the row is not repeated: `min_weight` 0 and spp 1 are the last row of step 2. So the full
//! ladder has `top_depth + 13` rows (1 + top_depth + 1 + 4 + 3 + 4): 21 at the default top depth
//! 8, and 8 more (29) with the tessellation sweep. The reference is the most accurate setting:
//! Whitted, top depth, `min_weight` 0, the largest spp (the last row of step 4).
//!
//! Tessellation is a property of the scene's geometry, not of `RenderSettings`: a row with
//! `tessellation` set renders a copy of the world whose parametric surfaces are re-gridded
//! ([`Setting::world`]); its time is the render's, the BVH rebuild is not counted.

use illum_geometry::{Parametric, Primitive, Shape};
use illum_render::{AaMode, IntegratorKind, RenderSettings, World};

/// Which knob a row of the ladder varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sweep {
    Integrator,
    MaxDepth,
    MinWeight,
    Spp,
    AaThreshold,
    Tessellation,
    LightSamples,
}

impl Sweep {
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Integrator => "integrator",
            Sweep::MaxDepth => "max_depth",
            Sweep::MinWeight => "min_weight",
            Sweep::Spp => "spp",
            Sweep::AaThreshold => "aa_threshold",
            Sweep::Tessellation => "tessellation",
            Sweep::LightSamples => "light_samples",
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
    /// `Some(t)`: adaptive anti-aliasing at threshold `t` (max level [`AA_MAX_LEVEL`]); `None`:
    /// fixed `spp` samples per pixel.
    pub aa_threshold: Option<f32>,
    /// `Some((n, exact))`: every parametric surface re-gridded at `n` with `exact`; `None`: as
    /// the scene has them.
    pub tessellation: Option<(u32, bool)>,
    /// `Some(n)`: `light_samples = n` (every area light without its own `samples`); `None`: as
    /// the scene and flags say.
    pub light_samples: Option<u32>,
}

/// The knob columns of `study.csv`, in order.
pub const KNOBS: [&str; 8] = [
    "integrator",
    "max_depth",
    "min_weight",
    "spp",
    "aa_threshold",
    "tessellation",
    "exact",
    "light_samples",
];

/// Adaptive AA thresholds of the full ladder (largest sRGB channel difference), loose to strict.
pub const AA_THRESHOLDS: [f32; 4] = [0.2, 0.1, 0.05, 0.02];
/// Subdivision depth of the adaptive AA rows.
pub const AA_MAX_LEVEL: u32 = 3;
/// Tessellation levels of the full ladder (scenes with parametric surfaces only).
pub const TESSELLATIONS: [u32; 4] = [4, 8, 16, 32];

/// `min_weight` thresholds of the full ladder, as (denominator, label): 0 first, then the
/// adaptive-depth thresholds from strict to loose (1/255 is POV-Ray's `adc_bailout` default).
pub const MIN_WEIGHTS: [(u32, &str); 4] =
    [(1024, "1/1024"), (255, "1/255"), (64, "1/64"), (16, "1/16")];

/// Light samples per shading point of the `light_samples` sweep (scenes with area lights).
pub const LIGHT_SAMPLES: [u32; 4] = [1, 4, 16, 64];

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
        let (aa, aa_threshold, aa_max_level) = match self.aa_threshold {
            Some(t) => (AaMode::Adaptive, t, AA_MAX_LEVEL),
            None => (AaMode::Fixed, base.aa_threshold, base.aa_max_level),
        };
        RenderSettings {
            integrator: self.integrator,
            max_depth: self.max_depth,
            min_weight: self.min_weight,
            spp: self.spp,
            aa,
            aa_threshold,
            aa_max_level,
            light_samples: self.light_samples.unwrap_or(base.light_samples),
            window: None,
            ..*base
        }
    }

    /// The world this point renders: `base` itself, or for a tessellation row a copy whose
    /// parametric surfaces are re-gridded (and the accelerator rebuilt).
    pub fn world(&self, base: &World) -> Option<World> {
        let (n, exact) = self.tessellation?;
        let prims: Vec<Primitive> = base
            .primitives
            .iter()
            .map(|p| match &p.shape {
                Shape::Parametric(q) => Primitive {
                    shape: Parametric::new(q.surface().clone(), n, exact)
                        .map_or_else(|| p.shape.clone(), Shape::Parametric),
                    material: p.material,
                },
                _ => p.clone(),
            })
            .collect();
        Some(World::new(
            prims,
            base.materials.clone(),
            base.lights.clone(),
            base.background,
        ))
    }

    /// A short label for plots and tables, e.g. `whitted d8 w1/255 1spp`, `local 1spp`.
    pub fn label(&self) -> String {
        let mut label = self.base_label();
        if let Some(t) = self.aa_threshold {
            label = label.replace(&format!(" {}spp", self.spp), &format!(" aa{t}"));
        }
        if let Some((n, exact)) = self.tessellation {
            label.push_str(&format!(
                " tess{n}{}",
                if exact { " exact" } else { " grid" }
            ));
        }
        if let Some(n) = self.light_samples {
            label.push_str(&format!(" ls{n}"));
        }
        label
    }

    fn base_label(&self) -> String {
        match self.integrator {
            IntegratorKind::Local => format!("local {}spp", self.spp),
            IntegratorKind::Whitted => format!(
                "whitted d{} w{} {}spp",
                self.max_depth,
                min_weight_label(self.min_weight),
                self.spp
            ),
            IntegratorKind::Path => format!("path d{} {}spp", self.max_depth, self.spp),
        }
    }

    /// The knob values as CSV fields, in [`KNOBS`] order.
    pub fn knob_values(&self) -> [String; 8] {
        [
            self.integrator.name().to_string(),
            self.max_depth.to_string(),
            format!("{}", self.min_weight),
            self.spp.to_string(),
            self.aa_threshold
                .map_or_else(|| "fixed".to_string(), |t| t.to_string()),
            self.tessellation
                .map_or_else(|| "scene".to_string(), |(n, _)| n.to_string()),
            self.tessellation
                .map_or_else(|| "scene".to_string(), |(_, e)| e.to_string()),
            self.light_samples
                .map_or_else(|| "scene".to_string(), |n| n.to_string()),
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
        Ladder::for_scene(top_depth, false)
    }

    /// The full ladder; with `parametric` (the scene has parametric surfaces) the tessellation
    /// sweep is added.
    pub fn for_scene(top_depth: u32, parametric: bool) -> Ladder {
        let weights: Vec<f32> = MIN_WEIGHTS.iter().map(|(d, _)| 1.0 / *d as f32).collect();
        let tess: &[u32] = if parametric { &TESSELLATIONS } else { &[] };
        Ladder::build(top_depth, &weights, &SPPS, &AA_THRESHOLDS, tess)
    }

    /// The small ladder of `--quick`: depth 0…2, `min_weight` 1/255, spp 1 and 4.
    pub fn quick() -> Ladder {
        Ladder::build(2, &[1.0 / 255.0], &[1, 4], &[], &[])
    }

    /// This ladder with the `light_samples` sweep added (for scenes with area lights): the
    /// Whitted tracer at the top depth and one sample per pixel, every area light without its
    /// own `samples` at each of [`LIGHT_SAMPLES`]. The reference stays the scene's own light samples at the top spp.
    pub fn with_light_samples(mut self) -> Ladder {
        let Some(top) = self.steps.iter().map(|s| s.setting.max_depth).max() else {
            return self;
        };
        for n in LIGHT_SAMPLES {
            self.steps.push(Step {
                sweep: Sweep::LightSamples,
                setting: Setting {
                    integrator: IntegratorKind::Whitted,
                    max_depth: top,
                    min_weight: 0.0,
                    spp: 1,
                    aa_threshold: None,
                    tessellation: None,
                    light_samples: Some(n),
                },
            });
        }
        self
    }

    fn build(top_depth: u32, weights: &[f32], spps: &[u32], aa: &[f32], tess: &[u32]) -> Ladder {
        let whitted = |max_depth, min_weight, spp| Setting {
            integrator: IntegratorKind::Whitted,
            max_depth,
            min_weight,
            spp,
            aa_threshold: None,
            tessellation: None,
            light_samples: None,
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
                max_depth: 0,
                min_weight: 0.0,
                spp: 1,
                aa_threshold: None,
                tessellation: None,
                light_samples: None,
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
        for &t in aa {
            push(
                Sweep::AaThreshold,
                Setting {
                    aa_threshold: Some(t),
                    ..whitted(top_depth, 0.0, 1)
                },
            );
        }
        for exact in [false, true] {
            for &n in tess {
                push(
                    Sweep::Tessellation,
                    Setting {
                        tessellation: Some((n, exact)),
                        ..whitted(top_depth, 0.0, 1)
                    },
                );
            }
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
        expect.extend(["0.2", "0.1", "0.05", "0.02"].map(|t| format!("whitted d8 w0 aa{t}")));
        assert_eq!(labels, expect);
        assert_eq!(l.steps[l.reference].setting.label(), "whitted d8 w0 64spp");
        let p = Ladder::for_scene(8, true);
        let tess: Vec<String> = p
            .steps
            .iter()
            .filter(|s| s.sweep == Sweep::Tessellation)
            .map(|s| s.setting.label())
            .collect();
        let mut want: Vec<String> = [4, 8, 16, 32]
            .iter()
            .map(|n| format!("whitted d8 w0 1spp tess{n} grid"))
            .collect();
        want.extend(
            [4, 8, 16, 32]
                .iter()
                .map(|n| format!("whitted d8 w0 1spp tess{n} exact")),
        );
        assert_eq!(tess, want, "grid first, then exact, coarse to fine");
        assert_eq!(l.steps[l.reference].setting.spp, 64);
        let a = Ladder::full(8).with_light_samples();
        let ls: Vec<String> = a.steps[21..].iter().map(|s| s.setting.label()).collect();
        assert_eq!(
            ls,
            [1, 4, 16, 64].map(|n| format!("whitted d8 w0 1spp ls{n}"))
        );
        assert_eq!(a.reference, l.reference);
        // The counts the module docs give.
        assert_eq!((l.steps.len(), p.steps.len()), (21, 29));
        for top in [0, 1, 3, 12] {
            assert_eq!(
                Ladder::full(top).steps.len(),
                top as usize + 13,
                "top {top}"
            );
        }
    }

    #[test]
    fn the_local_row_has_the_depth_and_weight_it_renders_with() {
        for l in [Ladder::full(8), Ladder::quick()] {
            let local = &l.steps[0].setting;
            assert_eq!(local.integrator, IntegratorKind::Local);
            assert_eq!((local.max_depth, local.min_weight), (0, 0.0));
            let knobs = local.knob_values();
            assert_eq!((knobs[1].as_str(), knobs[2].as_str()), ("0", "0"));
        }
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
            aa_threshold: None,
            tessellation: None,
            light_samples: None,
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
