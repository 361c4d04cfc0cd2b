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
        let p = Ladder::for_scene(
            8,
            &LadderScene {
                parametric: true,
                aperture_radius: None,
                area_lights: false,
            },
        );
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
    fn a_lens_scene_sweeps_the_aperture_instead_of_adaptive_aa() {
        let l = Ladder::for_scene(
            8,
            &LadderScene {
                parametric: false,
                aperture_radius: Some(0.2),
                area_lights: false,
            },
        );
        assert_eq!(l.steps.len(), 20, "21 − 4 adaptive rows + 3 aperture rows");
        assert!(l.steps.iter().all(|s| s.sweep != Sweep::AaThreshold));
        let rows: Vec<(String, Option<f32>)> = l
            .steps
            .iter()
            .filter(|s| s.sweep == Sweep::Aperture)
            .map(|s| (s.setting.label(), s.setting.aperture))
            .collect();
        assert_eq!(
            rows,
            [
                ("whitted d8 w0 16spp ap0".to_string(), Some(0.0)),
                ("whitted d8 w0 16spp ap0.05".to_string(), Some(0.05)),
                ("whitted d8 w0 16spp ap0.1".to_string(), Some(0.1)),
            ]
        );
        assert_eq!(l.steps[l.reference].setting.label(), "whitted d8 w0 64spp");
        // The rows' cameras: the pinhole, and the scene's lens narrowed at its focus.
        let base = Camera::new(
            illum_math::Vec3A::new(0.0, 0.0, 5.0),
            illum_math::Vec3A::ZERO,
            illum_math::Vec3A::Y,
            illum_render::Projection::Perspective { fov_y_deg: 40.0 },
        )
        .unwrap()
        .with_lens(0.2, Some(5.0))
        .unwrap();
        let cams: Vec<_> = l
            .steps
            .iter()
            .filter(|s| s.sweep == Sweep::Aperture)
            .map(|s| s.setting.camera(&base).lens())
            .collect();
        assert_eq!(cams[0], None);
        assert_eq!(
            cams[2].map(|l| (l.aperture_radius, l.focus_distance)),
            Some((0.1, 5.0))
        );
        assert_eq!(
            l.steps[0].setting.camera(&base),
            base,
            "other rows: the scene's"
        );
        assert_eq!(l.steps[0].setting.knob_values()[7], "scene");
    }

    #[test]
    fn an_area_light_scene_sweeps_light_samples_over_the_lights_own() {
        let l = Ladder::for_scene(
            8,
            &LadderScene {
                area_lights: true,
                ..LadderScene::default()
            },
        );
        assert_eq!(l.steps.len(), 25);
        let rows: Vec<String> = l
            .steps
            .iter()
            .filter(|s| s.sweep == Sweep::LightSamples)
            .map(|s| s.setting.label())
            .collect();
        assert_eq!(
            rows,
            [1, 4, 16, 64].map(|n| format!("whitted d8 w0 1spp ls{n}"))
        );
        let scene = illum_scene::load_str(
            "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
             [[light]]\nkind = \"sphere\"\ncenter = [0, 2, 0]\nradius = 0.5\n\
             radiance = [1, 1, 1]\nsamples = 3\n",
            std::path::Path::new("t.toml"),
        )
        .expect("valid scene")
        .scene;
        let row = l.steps.last().unwrap().setting;
        assert_eq!(row.apply(&scene.settings).light_samples, 64);
        let world = row
            .world(&scene.world)
            .expect("the light's own samples cleared");
        assert!(matches!(world.lights[0].kind, LightKind::Area(a) if a.samples.is_none()));
        assert!(LadderScene::of(&scene.world, &scene.camera).area_lights);
        assert!(l.steps[0].setting.world(&scene.world).is_none());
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
            aperture: None,
            light_samples: Some(5),
        }
        .apply(&base);
        assert_eq!(
            (s.integrator, s.max_depth, s.min_weight, s.spp),
            (IntegratorKind::Whitted, 3, 1.0 / 64.0, 16)
        );
        assert_eq!((s.width, s.height, s.seed, s.model), (7, 5, 42, base.model));
        assert_eq!(s.light_samples, 5);
        assert_eq!(min_weight_label(1.0 / 255.0), "1/255");
        assert_eq!(min_weight_label(0.3), "0.3");
    }
}
