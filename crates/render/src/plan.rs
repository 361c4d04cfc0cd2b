//! The effect plan: before rendering, decide which effects this scene and these settings call
//! for, so that the renderer traces no ray that no material or light needs.

use crate::world::{IntegratorKind, RenderSettings, World};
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
    /// Trace mirror-reflection rays.
    pub reflection: bool,
    /// Trace refraction rays.
    pub refraction: bool,
    /// Shadow rays may pass through transmissive surfaces (and must visit every crossing);
    /// otherwise the cheaper first-blocker query answers.
    pub transmitted_shadows: bool,
    /// Per light: trace shadow rays.
    pub shadow_rays: Vec<bool>,
    /// Evaluate the specular lobe at all.
    pub specular: bool,
    pub decisions: Vec<Decision>,
}

impl EffectPlan {
    pub fn new(world: &World, settings: &RenderSettings) -> EffectPlan {
        let used = world.accel.used_materials(world.materials.len());
        let mats = || {
            world
                .materials
                .iter()
                .zip(&used)
                .filter(|(_, u)| **u)
                .map(|(m, _)| m)
        };
        let whitted = settings.integrator == IntegratorKind::Whitted;
        let any_reflect = mats().any(|m| m.reflects() || (m.fresnel && m.transmits()));
        let any_transmit = mats().any(|m| m.transmits());
        let any_specular = mats().any(|m| m.specular.max_element() > 0.0);
        let mut decisions = Vec::new();
        let mut decide = |effect: &str, enabled: bool, reason: String| {
            decisions.push(Decision {
                effect: effect.to_string(),
                enabled,
                reason,
            });
            enabled
        };
        let secondary_reason = |any: bool, what: &str| -> String {
            if !whitted {
                "the local integrator traces no secondary rays".into()
            } else if settings.max_depth == 0 {
                "max_depth = 0: camera rays only".into()
            } else if any {
                format!("a material in use has non-zero {what}")
            } else {
                format!("no material in use has non-zero {what}")
            }
        };
        let reflection = decide(
            "reflection rays",
            whitted && settings.max_depth > 0 && any_reflect,
            secondary_reason(any_reflect, "reflect"),
        );
        let refraction = decide(
            "refraction rays",
            whitted && settings.max_depth > 0 && any_transmit,
            secondary_reason(any_transmit, "transmit"),
        );
        let transmitted_shadows = decide(
            "shadows through transmissive surfaces",
            any_transmit,
            if any_transmit {
                "a material in use transmits: shadow rays visit every crossing".into()
            } else {
                "nothing transmits: shadow rays stop at the first blocker".into()
            },
        );
        let specular = decide(
            "specular highlights",
            any_specular,
            if any_specular {
                "a material in use has ks > 0".into()
            } else {
                "every ks is 0".into()
            },
        );
        let mut shadow_rays = Vec::with_capacity(world.lights.len());
        for (i, light) in world.lights.iter().enumerate() {
            let lit = light.diffuse.max_element() > 0.0 || light.specular.max_element() > 0.0;
            let (on, why) = if !light.cast_shadows {
                (false, "cast_shadows = false".to_string())
            } else if !lit {
                (
                    false,
                    "the light has no diffuse or specular intensity".to_string(),
                )
            } else if world.accel.is_empty() {
                (false, "the scene has no surfaces".to_string())
            } else {
                (true, "the light casts shadows".to_string())
            };
            shadow_rays.push(decide(&format!("shadow rays, light {i}"), on, why));
            let att = !light.is_unattenuated();
            decide(
                &format!("distance attenuation, light {i}"),
                att,
                if att {
                    "attenuation differs from [1, 0, 0]".into()
                } else {
                    "attenuation is [1, 0, 0] or the light is directional".into()
                },
            );
        }
        let aa = settings.spp > 1;
        decide(
            "supersampling",
            aa,
            if aa {
                format!("spp = {}", settings.spp)
            } else {
                "spp = 1: one ray through each pixel centre".into()
            },
        );
        EffectPlan {
            reflection,
            refraction,
            transmitted_shadows,
            shadow_rays,
            specular,
            decisions,
        }
    }
}
