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
//! 7. `aperture_radius`, only for scenes whose camera has a thin lens: the pinhole (0) and a
//!    quarter and a half of the scene's aperture, at its focus distance, top depth,
//!    `min_weight` 0, spp 16 (depth of field needs samples; the spp sweep shows how many the
//!    scene's own aperture needs). A lens scene has no `aa_threshold` sweep: with a lens,
//!    adaptive anti-aliasing takes fixed samples (the effect plan says why);
//! 8. `light_samples`, only for scenes with area lights: 1, 4, 16, 64 samples per shading
//!    point of every area light (its own `samples` overridden), top depth, `min_weight` 0,
//!    spp 1.
//!
//! A setting appears once: where a sweep would repeat a setting an earlier sweep already has,
//! the row is not repeated: `min_weight` 0 and spp 1 are the last row of step 2. So the full
//! ladder has `top_depth + 13` rows (1 + top_depth + 1 + 4 + 3 + 4): 21 at the default top depth
//! 8, 8 more (29) with the tessellation sweep, a lens scene 3 aperture rows for the 4
//! adaptive ones (20), and a scene with area lights 4 more. The reference is the most accurate setting:
//! Whitted, top depth, `min_weight` 0, the largest spp (the last row of step 4).
//!
//! Tessellation is a property of the scene's geometry, not of `RenderSettings`: a row with
//! `tessellation` set renders a copy of the world whose parametric surfaces are re-gridded
//! ([`Setting::world`]); its time is the render's, the BVH rebuild is not counted. The
//! aperture is the camera's ([`Setting::camera`]); a `light_samples` row sets the render's
//! `light_samples` and renders a copy of the world without the lights' own `samples`.

use illum_geometry::{Parametric, Primitive, Shape};
use illum_render::{AaMode, Camera, IntegratorKind, RenderSettings, World};
use illum_shading::LightKind;

/// Which knob a row of the ladder varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sweep {
    Integrator,
    MaxDepth,
    MinWeight,
    Spp,
    AaThreshold,
    Tessellation,
    Aperture,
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
            Sweep::Aperture => "aperture_radius",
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
    /// `Some(r)`: the camera's lens at aperture radius `r` (0 = pinhole), its focus distance
    /// kept; `None`: the camera as the scene has it.
    pub aperture: Option<f32>,
    /// `Some(n)`: `n` samples per shading point of every area light; `None`: as the scene
    /// has them.
    pub light_samples: Option<u32>,
}

/// The knob columns of `study.csv`, in order.
pub const KNOBS: [&str; 9] = [
    "integrator",
    "max_depth",
    "min_weight",
    "spp",
    "aa_threshold",
    "tessellation",
    "exact",
    "aperture_radius",
    "light_samples",
];

/// Adaptive AA thresholds of the full ladder (largest sRGB channel difference), loose to strict.
pub const AA_THRESHOLDS: [f32; 4] = [0.2, 0.1, 0.05, 0.02];
/// Subdivision depth of the adaptive AA rows.
pub const AA_MAX_LEVEL: u32 = 3;
/// Tessellation levels of the full ladder (scenes with parametric surfaces only).
pub const TESSELLATIONS: [u32; 4] = [4, 8, 16, 32];
/// Aperture radii of the full ladder as fractions of the scene's (scenes with a lens only).
pub const APERTURE_FRACTIONS: [f32; 3] = [0.0, 0.25, 0.5];
/// Samples per pixel of the aperture rows.
pub const APERTURE_SPP: u32 = 16;
/// Area-light samples per shading point of the full ladder (scenes with area lights only).
pub const LIGHT_SAMPLES: [u32; 4] = [1, 4, 16, 64];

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
        if self.light_samples.is_some() {
            return own_samples_cleared(base);
        }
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

    /// The camera this point renders with: `base`, or its lens at this point's aperture.
    pub fn camera(&self, base: &Camera) -> Camera {
        match self.aperture {
            Some(r) => base
                .with_lens(r, base.lens().map(|l| l.focus_distance))
                .unwrap_or(*base),
            None => *base,
        }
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
        if let Some(r) = self.aperture {
            label.push_str(&format!(" ap{r}"));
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
    pub fn knob_values(&self) -> [String; 9] {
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
            self.aperture
                .map_or_else(|| "scene".to_string(), |r| r.to_string()),
            self.light_samples
                .map_or_else(|| "scene".to_string(), |n| n.to_string()),
        ]
    }
}

/// A copy of `base` whose area lights take the render's `light_samples`, or `None` when none
/// has samples of its own (then `base` itself renders the same).
fn own_samples_cleared(base: &World) -> Option<World> {
    let own = |k: &LightKind| matches!(k, LightKind::Area(a) if a.samples.is_some());
    if !base.lights.iter().any(|l| own(&l.kind)) {
        return None;
    }
    let mut world = base.clone();
    for light in &mut world.lights {
        if let LightKind::Area(a) = &mut light.kind {
            a.samples = None;
        }
    }
    Some(world)
}

/// What the ladder needs to know of a scene to choose its sweeps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LadderScene {
    /// The scene has parametric surfaces (the tessellation sweep).
    pub parametric: bool,
    /// The camera's thin-lens aperture radius, if it has a lens (the aperture sweep).
    pub aperture_radius: Option<f32>,
    /// The scene has area lights (the light_samples sweep).
    pub area_lights: bool,
}

impl LadderScene {
    /// What `world` and `camera` call for.
    pub fn of(world: &World, camera: &Camera) -> LadderScene {
        LadderScene {
            parametric: world
                .primitives
                .iter()
                .any(|p| matches!(p.shape, Shape::Parametric(_))),
            aperture_radius: camera.lens().map(|l| l.aperture_radius),
            area_lights: world
                .lights
                .iter()
                .any(|l| matches!(l.kind, LightKind::Area(_))),
        }
    }
}

/// The values each sweep of [`Ladder::build`] takes.
#[derive(Clone, Copy)]
struct Sweeps<'a> {
    weights: &'a [f32],
    spps: &'a [u32],
    aa: &'a [f32],
    tess: &'a [u32],
    apertures: &'a [f32],
    light_samples: &'a [u32],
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
        Ladder::for_scene(top_depth, &LadderScene::default())
    }

    /// The full ladder with the sweeps `scene` calls for: tessellation for parametric
    /// surfaces, aperture (instead of adaptive AA) for a lens.
    pub fn for_scene(top_depth: u32, scene: &LadderScene) -> Ladder {
        let weights: Vec<f32> = MIN_WEIGHTS.iter().map(|(d, _)| 1.0 / *d as f32).collect();
        let tess: &[u32] = if scene.parametric {
            &TESSELLATIONS
        } else {
            &[]
        };
        let lens = scene.aperture_radius.filter(|&r| r > 0.0);
        let aa: &[f32] = if lens.is_some() { &[] } else { &AA_THRESHOLDS };
        let apertures: Vec<f32> = lens.map_or_else(Vec::new, |r| {
            APERTURE_FRACTIONS.iter().map(|f| f * r).collect()
        });
        let light_samples: &[u32] = if scene.area_lights {
            &LIGHT_SAMPLES
        } else {
            &[]
        };
        let sweeps = Sweeps {
            weights: &weights,
            spps: &SPPS,
            aa,
            tess,
            apertures: &apertures,
            light_samples,
        };
        Ladder::build(top_depth, &sweeps)
    }

    /// The small ladder of `--quick`: depth 0…2, `min_weight` 1/255, spp 1 and 4.
    pub fn quick() -> Ladder {
        let sweeps = Sweeps {
            weights: &[1.0 / 255.0],
            spps: &[1, 4],
            aa: &[],
            tess: &[],
            apertures: &[],
            light_samples: &[],
        };
        Ladder::build(2, &sweeps)
    }

    fn build(top_depth: u32, sw: &Sweeps<'_>) -> Ladder {
        let Sweeps {
            weights,
            spps,
            aa,
            tess,
            apertures,
            light_samples,
        } = *sw;
        let whitted = |max_depth, min_weight, spp| Setting {
            integrator: IntegratorKind::Whitted,
            max_depth,
            min_weight,
            spp,
            aa_threshold: None,
            tessellation: None,
            aperture: None,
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
                aperture: None,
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
        for &r in apertures {
            push(
                Sweep::Aperture,
                Setting {
                    aperture: Some(r),
                    ..whitted(top_depth, 0.0, APERTURE_SPP)
                },
            );
        }
        for &n in light_samples {
            push(
                Sweep::LightSamples,
                Setting {
                    light_samples: Some(n),
                    ..whitted(top_depth, 0.0, 1)
                },
            );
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
mod tests;
