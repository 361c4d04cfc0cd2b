//! The effect plan: before rendering, decide which effects this scene and these settings call
//! for, so that the renderer traces no ray and evaluates no term that no material or light needs.
//!
//! Every decision is conservative: an effect is turned off only when it provably contributes
//! nothing to any pixel (see [`crate::reach`] for the proofs), so the image is the
//! one the full tracer would make.

use crate::camera::Camera;
use crate::reach::{light_reach_with, used_materials};
use crate::sampler::strata;
use crate::settings::{AaMode, IntegratorKind, RenderSettings};
use crate::world::World;
use illum_math::Rgb;
use illum_shading::{Light, LightKind, Material};
use serde::Serialize;

/// One decision of the plan, with the reason printed by `illum check` and put in `--stats`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Decision {
    pub effect: String,
    pub enabled: bool,
    pub reason: String,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffectPlan {
    /// Trace mirror-reflection rays (some material in use has `reflect > 0`).
    pub reflection: bool,
    /// Trace refraction rays (some material in use has `transmit > 0`). Total internal
    /// reflection of a transmissive material sends its transmitted share along the mirror
    /// direction; that ray belongs to the refraction branch and is counted as a refraction ray.
    pub refraction: bool,
    /// Shadow rays may pass through transmissive surfaces (and must visit every crossing);
    /// otherwise the cheaper first-blocker query answers.
    pub transmitted_shadows: bool,
    /// Per light: its diffuse and specular ("direct") term can reach a surface the camera can
    /// see. When false only its ambient term is added, and no shadow ray is traced for it.
    pub direct: Vec<bool>,
    /// Per light: trace shadow rays.
    pub shadow_rays: Vec<bool>,
    /// Per light: evaluate the distance attenuation `1/(a + b·d + c·d²)`.
    pub attenuation: Vec<bool>,
    /// Per light: stratified samples per shading point (an area light's `samples`, else the
    /// settings' `light_samples`; 0 for point and directional lights), and their grid.
    pub light_samples: Vec<u32>,
    pub light_strata: Vec<(u32, u32)>,
    /// The area lights (indices into `World::lights`): rays meet them after the accelerator.
    /// Empty for a scene of point and directional lights, which then traces what it always did.
    pub emitters: Vec<usize>,
    /// Some material in use has `ks > 0` (the highlight is evaluated only for those).
    pub specular: bool,
    /// Path tracer: sample diffuse and specular bounces (some material in use has `kd` or
    /// `ks > 0`, `max_depth > 0`, and something emits: a light or the background).
    pub scatter: bool,
    /// Path tracer: escaping paths carry the background radiance (it is not black).
    pub environment: bool,
    /// More than one sample per pixel (fixed `spp > 1`, or adaptive anti-aliasing).
    pub supersampling: bool,
    pub decisions: Vec<Decision>,
}

/// `"name"` or `#index` for material `i`.
fn label(names: &[String], i: usize) -> String {
    names
        .get(i)
        .map_or_else(|| format!("#{i}"), |n| format!("\"{n}\""))
}

fn list(items: &[String]) -> String {
    const SHOWN: usize = 6;
    if items.len() <= SHOWN {
        items.join(", ")
    } else {
        format!(
            "{} and {} more",
            items[..SHOWN].join(", "),
            items.len() - SHOWN
        )
    }
}

impl EffectPlan {
    /// The plan for `world` seen by `camera` with `settings`; materials are named by index.
    pub fn new(world: &World, camera: &Camera, settings: &RenderSettings) -> EffectPlan {
        EffectPlan::with_names(world, camera, settings, &[])
    }

    /// The same plan, with material names (indexed by material id) in the reasons. The names
    /// change only the reasons' text, never a decision.
    pub fn with_names(
        world: &World,
        camera: &Camera,
        settings: &RenderSettings,
        names: &[String],
    ) -> EffectPlan {
        let used = used_materials(world);
        // A path gathers only what a light or the background emits: with neither, no bounce
        // can change a pixel.
        let emits = world.background != Rgb::ZERO
            || world
                .lights
                .iter()
                .any(|l| light_reach_with(world, camera, settings, l, &used).is_ok());
        let mut p = Planner {
            world,
            camera,
            settings,
            names,
            used,
            path: settings.integrator == IntegratorKind::Path,
            emits,
            decisions: Vec::new(),
        };
        let reflecting = p.in_use_where(Material::reflects);
        let transmitting = p.in_use_where(Material::transmits);
        let reflection = p.reflection_rays(&reflecting);
        let refraction = p.refraction_rays(&transmitting);
        let scattering = p.in_use_where(|m| m.diffuse != Rgb::ZERO || m.specular != Rgb::ZERO);
        let scatter = p.path_bounces(&scattering);
        let environment = p.environment_light();
        p.adaptive_depth_control(reflection || refraction);
        let n = world.lights.len();
        let (mut direct, mut shadow_rays, mut attenuation) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let (mut light_samples, mut light_strata, mut emitters) =
            (Vec::new(), Vec::new(), Vec::new());
        for (i, light) in world.lights.iter().enumerate() {
            let lit = p.direct_light(i, light);
            direct.push(lit);
            shadow_rays.push(p.shadow_rays(i, light, lit));
            attenuation.push(p.distance_attenuation(i, light, lit));
            let n = p.light_samples(i, light, lit);
            light_samples.push(n);
            light_strata.push(strata(n.max(1)));
            if matches!(light.kind, LightKind::Area(_)) {
                emitters.push(i);
            }
        }
        let transmitted_shadows =
            p.transmitted_shadows(&transmitting, shadow_rays.iter().any(|&s| s));
        let specular = p.specular_highlights();
        let supersampling = p.supersampling();
        EffectPlan {
            reflection,
            refraction,
            transmitted_shadows,
            direct,
            shadow_rays,
            attenuation,
            light_samples,
            light_strata,
            emitters,
            specular,
            scatter,
            environment,
            supersampling,
            decisions: p.decisions,
        }
    }
}

/// One plan in the making: what its steps read, and the decisions taken so far. Each step
/// below takes one effect's decision, records it with its reason, and returns it.
struct Planner<'a> {
    world: &'a World,
    camera: &'a Camera,
    settings: &'a RenderSettings,
    names: &'a [String],
    /// [`used_materials`] of the world: `used[m]` when some primitive carries material `m`.
    used: Vec<bool>,
    /// The integrator is the path tracer.
    path: bool,
    /// Some light reaches a surface, or the background is not black.
    emits: bool,
    decisions: Vec<Decision>,
}

impl Planner<'_> {
    fn decide(&mut self, effect: String, enabled: bool, reason: String) -> bool {
        self.decisions.push(Decision {
            effect,
            enabled,
            reason,
        });
        enabled
    }

    /// The labels of the materials in use for which `pred` holds.
    fn in_use_where(&self, pred: impl Fn(&Material) -> bool) -> Vec<String> {
        let materials = self.world.materials.iter().enumerate();
        materials
            .filter(|&(i, m)| self.used[i] && pred(m))
            .map(|(i, _)| label(self.names, i))
            .collect()
    }

    /// Secondary rays need the Whitted integrator and a ray tree deeper than the camera ray,
    /// or the path tracer, bounces allowed and something emitting for them to find.
    fn secondary(&self) -> bool {
        let whitted = self.settings.integrator == IntegratorKind::Whitted;
        let deeper = self.settings.max_depth > 0;
        // The path tracer's last vertex still samples one direction: the environment's direct
        // light (see `path.rs`), so under a sky it scatters even at max_depth = 0.
        let path_depth = deeper || self.world.background != Rgb::ZERO;
        (whitted && deeper) || (self.path && self.emits && path_depth)
    }

    /// Why secondary rays of the kind that materials `mats` (with `what > 0`) need are traced
    /// or not.
    fn secondary_reason(&self, mats: &[String], what: &str) -> String {
        if self.settings.integrator == IntegratorKind::Local {
            "the local integrator traces no secondary rays".into()
        } else if self.path && !self.emits {
            "nothing emits (black background, no light reaches a surface): no path can gather light"
                .into()
        } else if self.settings.max_depth == 0 {
            "max_depth = 0: camera rays only".into()
        } else if mats.is_empty() {
            format!("no material in use has {what} > 0")
        } else {
            format!("{what} > 0 in {}", list(mats))
        }
    }

    /// Mirror rays, when some material in use reflects (`reflecting`).
    fn reflection_rays(&mut self, reflecting: &[String]) -> bool {
        let on = self.secondary() && !reflecting.is_empty();
        let reason = self.secondary_reason(reflecting, "reflect");
        self.decide("reflection rays".into(), on, reason)
    }

    /// Refraction rays, when some material in use transmits (`transmitting`).
    fn refraction_rays(&mut self, transmitting: &[String]) -> bool {
        let on = self.secondary() && !transmitting.is_empty();
        let mut reason = self.secondary_reason(transmitting, "transmit");
        if on {
            reason += " (total internal reflection sends the transmitted share along the mirror direction, counted here)";
        }
        self.decide("refraction rays".into(), on, reason)
    }

    /// Path tracer: diffuse and specular bounces, when some material in use has kd or ks > 0
    /// (`scattering`).
    fn path_bounces(&mut self, scattering: &[String]) -> bool {
        if !self.path {
            return false;
        }
        let on = self.secondary() && !scattering.is_empty();
        let reason = if on {
            format!(
                "kd or ks > 0 in {}: each bounce samples the BRDF, up to max_depth = {} (the last sample only finds the environment), Russian roulette after {} bounces",
                list(scattering),
                self.settings.max_depth,
                crate::settings::ROULETTE_AFTER
            )
        } else if scattering.is_empty() {
            "kd = ks = 0 in every material in use: nothing scatters diffusely".into()
        } else {
            self.secondary_reason(scattering, "kd or ks")
        };
        self.decide("diffuse and specular bounces".into(), on, reason)
    }

    /// Path tracer: the background as a constant environment, unless it is black.
    fn environment_light(&mut self) -> bool {
        if !self.path {
            return false;
        }
        let bg = self.world.background;
        let on = bg != Rgb::ZERO;
        let reason = if on {
            format!(
                "background {:?}: every path that escapes carries it (a constant environment, found by BSDF sampling)",
                bg.to_array()
            )
        } else {
            "the background is black: escaping paths add nothing and nothing samples it".into()
        };
        self.decide("environment light".into(), on, reason)
    }

    /// Hall & Greenberg's cut of low-weight secondary rays, when there are any (`secondary`).
    fn adaptive_depth_control(&mut self, secondary: bool) -> bool {
        let min_weight = self.settings.min_weight;
        let reason = if self.path {
            "the path tracer ends paths by Russian roulette instead".into()
        } else if !secondary {
            "no secondary rays".into()
        } else if min_weight > 0.0 {
            format!(
                "secondary rays whose path weight is below min_weight = {min_weight} are not traced"
            )
        } else {
            "min_weight = 0: every ray up to max_depth is traced".into()
        };
        self.decide(
            "adaptive depth control".into(),
            !self.path && secondary && min_weight > 0.0,
            reason,
        )
    }

    /// Light `i`'s diffuse and specular term, unless [`crate::reach::light_reach`] proves that
    /// it reaches nothing.
    fn direct_light(&mut self, i: usize, light: &Light) -> bool {
        let reach = light_reach_with(self.world, self.camera, self.settings, light, &self.used);
        let reason = match &reach {
            Ok(()) => "the light's diffuse/specular term can reach a visible surface".into(),
            Err(why) if self.path => format!("{why}: no next-event estimation for it"),
            Err(why) => format!("{why}: only its ambient term is added"),
        };
        self.decide(format!("direct light, light {i}"), reach.is_ok(), reason)
    }

    /// Shadow rays for light `i`, when it lights something (`lit`) and casts shadows.
    fn shadow_rays(&mut self, i: usize, light: &Light, lit: bool) -> bool {
        let reason = if !light.cast_shadows {
            "cast_shadows = false".into()
        } else if !lit {
            "the light lights no visible surface".into()
        } else {
            "the light casts shadows".into()
        };
        let on = lit && light.cast_shadows;
        self.decide(format!("shadow rays, light {i}"), on, reason)
    }

    /// Light `i`'s distance attenuation, when it lights something (`lit`) and is attenuated.
    fn distance_attenuation(&mut self, i: usize, light: &Light, lit: bool) -> bool {
        let on = lit && !light.is_unattenuated();
        let reason = if !lit {
            "the light lights no visible surface".into()
        } else if on {
            format!("attenuation = {:?}", light.attenuation)
        } else if matches!(light.kind, LightKind::Directional { .. }) {
            "a directional light is not attenuated".into()
        } else if matches!(light.kind, LightKind::Area(_)) {
            "an area light is not attenuated: its solid angle falls off with distance".into()
        } else {
            "attenuation is [1, 0, 0]".into()
        };
        self.decide(format!("distance attenuation, light {i}"), on, reason)
    }

    /// Area light `i`'s samples per shading point, when it lights something (`lit`); no
    /// decision for point and directional lights (one exact evaluation each).
    fn light_samples(&mut self, i: usize, light: &Light, lit: bool) -> u32 {
        let LightKind::Area(a) = &light.kind else {
            return 0;
        };
        let n = a.samples.unwrap_or(self.settings.light_samples).max(1);
        let source = if a.samples.is_some() {
            "the light's samples"
        } else {
            "[render] light_samples"
        };
        let reason = if !lit {
            "the light lights no visible surface".to_string()
        } else if self.path {
            format!(
                "{n} stratified samples at a path's first hit and 1 at later ones ({source}), each weighed against BSDF sampling by the power heuristic"
            )
        } else {
            format!("{n} stratified samples per shading point ({source})")
        };
        self.decide(format!("light samples, light {i}"), lit, reason);
        if lit { n } else { 0 }
    }

    /// Shadow rays that pass through transmissive surfaces (`transmitting`), when any shadow
    /// ray is traced (`any_shadow_rays`).
    fn transmitted_shadows(&mut self, transmitting: &[String], any_shadow_rays: bool) -> bool {
        let reason = if self.path {
            "the path tracer's shadow rays stop at every surface: light through glass arrives along paths".into()
        } else if !any_shadow_rays {
            "no shadow rays".into()
        } else if transmitting.is_empty() {
            "nothing transmits: shadow rays stop at the first blocker".into()
        } else {
            format!(
                "{} transmit: shadow rays visit every crossing and multiply its transmit",
                list(transmitting)
            )
        };
        let on = !self.path && !transmitting.is_empty() && any_shadow_rays;
        self.decide("shadows through transmissive surfaces".into(), on, reason)
    }

    /// One decision per material: its highlight, when it is in use and `ks > 0`. True when
    /// any material's is evaluated.
    fn specular_highlights(&mut self) -> bool {
        let mut specular = false;
        for (i, m) in self.world.materials.iter().enumerate() {
            let used = self.used[i];
            let on = used && m.specular != Rgb::ZERO;
            specular |= on;
            let reason = if !used {
                "no object uses this material".into()
            } else if on {
                format!("ks = {:?}", m.specular.to_array())
            } else {
                "ks = 0: the highlight is not evaluated".into()
            };
            let effect = format!("specular highlight, material {}", label(self.names, i));
            self.decide(effect, on, reason);
        }
        specular
    }

    /// More than one sample per pixel, unless the scene has no surfaces or one sample is asked.
    fn supersampling(&mut self) -> bool {
        let s = self.settings;
        let (on, reason) = if self.world.accel.is_empty() {
            (
                false,
                "the scene has no surfaces: every ray sees the background, one sample per pixel is exact".to_string(),
            )
        } else {
            match s.aa {
                AaMode::Adaptive if self.path => (
                    s.spp > 1,
                    format!(
                        "the path tracer takes spp = {} samples in every pixel: adaptive anti-aliasing would subdivide its noise everywhere",
                        s.spp
                    ),
                ),
                AaMode::Adaptive if self.camera.lens().is_some() => (
                    s.spp > 1,
                    format!(
                        "the thin lens takes spp = {} samples in every pixel: adaptive anti-aliasing would subdivide the noise of its blur everywhere",
                        s.spp
                    ),
                ),
                AaMode::Adaptive => (
                    true,
                    format!(
                        "adaptive (Whitted 1980): pixel corners first, a square is subdivided only where its corners differ by more than {} (sRGB), down to level {}; flat regions get no extra samples{}",
                        s.aa_threshold,
                        s.aa_max_level,
                        if s.spp > 1 {
                            format!(" (spp = {} is not used)", s.spp)
                        } else {
                            String::new()
                        }
                    ),
                ),
                AaMode::Fixed if s.spp > 1 => (
                    true,
                    format!("fixed: spp = {} stratified samples in every pixel", s.spp),
                ),
                AaMode::Fixed => (false, "spp = 1: one ray through each pixel centre".into()),
            }
        };
        self.decide("supersampling".into(), on, reason)
    }
}

#[cfg(test)]
mod tests;
