//! The integrators. Both run the same code: the local integrator is the Whitted tracer with no
//! secondary rays (the effect plan turns them off), so "the same local model at every hit" is
//! true by construction, not by keeping two copies in step.

use crate::plan::EffectPlan;
use crate::stats::RenderStats;
use crate::world::{RenderSettings, World};
use illum_geometry::SurfaceHit;
use illum_math::spawn::{spawn_ray, spawn_ray_to};
use illum_math::vector::{reflect, refract};
use illum_math::{Ray, Rgb, Vec3A};
use illum_shading::{LightKind, Material, fresnel};
use std::ops::ControlFlow;

/// Read-only state shared by every thread during a render.
pub struct Tracer<'a> {
    pub world: &'a World,
    pub settings: &'a RenderSettings,
    pub plan: &'a EffectPlan,
}

/// Which branch of the ray tree a secondary ray belongs to (for the statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RayKind {
    Reflection,
    Refraction,
}

/// A hit with its normals oriented for shading.
struct Oriented {
    /// Geometric normal on the side the ray came from (two-sided), or the shape's own.
    geom: Vec3A,
    /// Shading normal, same side as `geom`.
    shading: Vec3A,
    /// The ray arrived on the side the shape's normal points to (outside of a closed shape).
    entering: bool,
}

fn orient(hit: &SurfaceHit, dir: Vec3A, m: &Material) -> Oriented {
    let entering = hit.geom_normal.dot(dir) < 0.0;
    if entering || !m.two_sided {
        Oriented {
            geom: hit.geom_normal,
            shading: hit.shading_normal,
            entering,
        }
    } else {
        Oriented {
            geom: -hit.geom_normal,
            shading: -hit.shading_normal,
            entering,
        }
    }
}

impl Tracer<'_> {
    /// Radiance arriving along `ray` at tree level `depth` (0 = camera ray), whose contribution
    /// to the pixel is scaled by `weight` (used only by adaptive depth control). `deepest`
    /// records the deepest level traced.
    pub fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        weight: Rgb,
        stats: &mut RenderStats,
        deepest: &mut u32,
    ) -> Rgb {
        *deepest = (*deepest).max(depth);
        let Some(hit) = self.world.accel.closest_hit(ray, f32::INFINITY) else {
            return self.world.background;
        };
        let m = &self.world.materials[hit.material as usize];
        let o = orient(&hit, ray.dir, m);
        let v = -ray.dir;
        let mut color = self.shade_local(&hit, &o, v, m, stats);
        // The plan turns off whole branches: with neither, this is the local integrator.
        let mut kr = if self.plan.reflection {
            m.reflect
        } else {
            Rgb::ZERO
        };
        let mut kt = if self.plan.refraction {
            m.transmit
        } else {
            Rgb::ZERO
        };
        if kr == Rgb::ZERO && kt == Rgb::ZERO {
            return color;
        }
        // The side of the shape's own geometric normal the ray arrived on decides entering or
        // leaving (`o.entering`); `n_in` is the normal facing the incoming ray.
        let n_in = if o.entering {
            hit.shading_normal
        } else {
            -hit.shading_normal
        };
        // Relative index η_incident / η_transmitted (the outside is vacuum, η = 1).
        let eta = if o.entering { 1.0 / m.ior } else { m.ior };
        let mut tir = false;
        let refracted = if kt == Rgb::ZERO {
            None
        } else if m.ior == 1.0 {
            // No bending and no total internal reflection at a matched interface.
            Some(ray.dir)
        } else {
            let t = refract(ray.dir, n_in, eta);
            tir = t.is_none();
            t
        };
        if m.fresnel {
            // Exact dielectric Fresnel: kr·F and kt·(1 − F); F = 1 under total internal
            // reflection, so the transmitted share is already 0 there.
            let cos_i = -ray.dir.dot(n_in);
            let f = fresnel::dielectric(cos_i, 1.0 / eta);
            kr *= f;
            kt *= 1.0 - f;
        }
        if tir {
            stats.total_internal_reflections += 1;
            // Total internal reflection: the transmitted share goes into reflection (never a
            // zero-vector ray). One ray along the mirror direction carries kr + kt; it is
            // counted as a refraction ray when the material itself does not reflect (kr = 0),
            // so a scene without reflective materials traces no reflection rays.
            let k = kr + kt;
            if k != Rgb::ZERO {
                let kind = if kr == Rgb::ZERO {
                    RayKind::Refraction
                } else {
                    RayKind::Reflection
                };
                let dir = reflect(ray.dir, n_in);
                if let Some(c) = self.secondary(&hit, dir, depth, weight, k, kind, stats, deepest) {
                    color += k * c;
                }
            }
            return color;
        }
        if kr != Rgb::ZERO {
            let dir = reflect(ray.dir, n_in);
            let kind = RayKind::Reflection;
            if let Some(c) = self.secondary(&hit, dir, depth, weight, kr, kind, stats, deepest) {
                color += kr * c;
            }
        }
        if let (Some(dir), true) = (refracted, kt != Rgb::ZERO) {
            let kind = RayKind::Refraction;
            if let Some(c) = self.secondary(&hit, dir, depth, weight, kt, kind, stats, deepest) {
                color += kt * c;
            }
        }
        color
    }

    /// Traces a reflected or refracted ray unless the depth cap or adaptive depth control
    /// forbids it; a forbidden ray contributes black (`None`), as in POV-Ray.
    #[allow(clippy::too_many_arguments)]
    fn secondary(
        &self,
        hit: &SurfaceHit,
        dir: Vec3A,
        depth: u32,
        weight: Rgb,
        k: Rgb,
        kind: RayKind,
        stats: &mut RenderStats,
        deepest: &mut u32,
    ) -> Option<Rgb> {
        if depth >= self.settings.max_depth {
            stats.rays_cut_by_max_depth += 1;
            return None;
        }
        // Hall & Greenberg (1983): the ray's largest possible share of the pixel.
        let child_weight = weight * k;
        if child_weight.max_element() < self.settings.min_weight {
            stats.rays_saved_by_adc += 1;
            return None;
        }
        let ray = spawn_ray(hit.point, hit.point_error, hit.geom_normal, dir)?;
        match kind {
            RayKind::Reflection => stats.rays.reflection += 1,
            RayKind::Refraction => stats.rays.refraction += 1,
        }
        Some(self.radiance(&ray, depth + 1, child_weight, stats, deepest))
    }

    /// The local model at a hit, summed over lights:
    /// `Σ ka·La + att·T·(kd·Ld·max(l·n,0) + ks·Ls·S)`, with `T` the shadow transmittance.
    fn shade_local(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        v: Vec3A,
        m: &Material,
        stats: &mut RenderStats,
    ) -> Rgb {
        let model = self.settings.model;
        let (ka, kd) = m.ambient_diffuse_at(hit.point);
        let mut out = Rgb::ZERO;
        for (i, light) in self.world.lights.iter().enumerate() {
            // Ambient: neither attenuated nor shadowed.
            out += ka * light.ambient;
            if !self.plan.direct[i] {
                // The plan proved this light's direct term is 0 wherever a ray can get.
                continue;
            }
            let Some(inc) = light.incidence(hit.point) else {
                continue;
            };
            let direct = model.direct(kd, m, light, o.shading, inc.l, v);
            // No highlight and no diffuse here (l·n ≤ 0, or kd = ks = 0): no shadow ray either.
            if direct == Rgb::ZERO || inc.attenuation == 0.0 {
                continue;
            }
            let visibility = if self.plan.shadow_rays[i] {
                self.shadow_transmittance(hit, o, light.kind, inc.l, stats)
            } else {
                Rgb::ONE
            };
            if visibility != Rgb::ZERO {
                out += inc.attenuation * visibility * direct;
            }
        }
        out
    }

    /// Product of `transmit` over every surface crossing between the hit and the light
    /// (0 when an opaque surface blocks it). Shadow rays are not bent (Whitted 1980; POV-Ray).
    fn shadow_transmittance(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        kind: LightKind,
        l: Vec3A,
        stats: &mut RenderStats,
    ) -> Rgb {
        let spawned = match kind {
            LightKind::Point { position } => {
                spawn_ray_to(hit.point, hit.point_error, o.geom, position)
            }
            LightKind::Directional { .. } => {
                spawn_ray(hit.point, hit.point_error, o.geom, l).map(|r| (r, f32::INFINITY))
            }
        };
        let Some((ray, t_max)) = spawned else {
            return Rgb::ONE;
        };
        stats.rays.shadow += 1;
        let accel = &self.world.accel;
        if !self.plan.transmitted_shadows {
            return if accel.occluded(&ray, t_max) {
                Rgb::ZERO
            } else {
                Rgb::ONE
            };
        }
        let materials = &self.world.materials;
        let mut t = Rgb::ONE;
        accel.visit_crossings(&ray, t_max, |mat, crossings| {
            let kt = materials[mat as usize].transmit;
            t *= Rgb::new(
                kt.x.powi(crossings as i32),
                kt.y.powi(crossings as i32),
                kt.z.powi(crossings as i32),
            );
            if t.max_element() > 0.0 {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        });
        if t.max_element() > 0.0 { t } else { Rgb::ZERO }
    }
}
