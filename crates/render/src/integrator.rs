//! The local and Whitted integrators, one tracer: the local integrator is the Whitted tracer
//! with no secondary rays (the effect plan turns them off), so "the same local model at every
//! hit" is true by construction, not by keeping two copies in step. Each other integrator is a
//! file of its own; `pixel::sample` picks one by a `match` on [`crate::IntegratorKind`].

use crate::area::{emitter_blocks, nearest_emitter, stratified};
use crate::differential::RayDifferential;
use crate::plan::EffectPlan;
use crate::settings::RenderSettings;
use crate::stats::RenderStats;
use crate::stream::SampleStream;
use crate::texturing::{AtHit, material_at};
use crate::world::World;
use illum_geometry::{Accel, SurfaceHit};
use illum_math::spawn::{spawn_ray, spawn_ray_to};
use illum_math::{Ray, Rgb, Vec3A};
use illum_shading::delta::delta_lobes;
use illum_shading::{AreaShape, Light, LightKind, Material};
use std::f32::consts::FRAC_1_PI;
use std::ops::ControlFlow;

/// Read-only state shared by every thread during a render: what every integrator reads.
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
pub(crate) struct Oriented {
    /// Geometric normal on the side the ray came from (two-sided), or the shape's own.
    pub(crate) geom: Vec3A,
    /// Shading normal, same side as `geom`.
    pub(crate) shading: Vec3A,
    /// The ray arrived on the side the shape's normal points to (outside of a closed shape).
    pub(crate) entering: bool,
}

/// Orients the hit's normals for shading: toward the ray on a two-sided material, as the shape
/// gives them on a one-sided one. No ray direction is needed: the side the ray came from is the
/// hit's `front_face`, which the shape decided robustly (the root taken for a sphere), where
/// the sign of an f32 `n·d` can be wrong at grazing angles.
pub(crate) fn orient(hit: &SurfaceHit, m: &Material) -> Oriented {
    let entering = hit.front_face;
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
    /// records the deepest level traced; `stream` holds the sample's numbers for area lights.
    /// Textures are read at their finest level.
    pub fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        weight: Rgb,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
        deepest: &mut u32,
    ) -> Rgb {
        self.radiance_with_differential((ray, None), depth, weight, stream, stats, deepest)
    }

    /// [`Tracer::radiance`] of a ray with its differential `diff`, which sizes texture
    /// lookups (mip level) here and along mirror and glass rays.
    pub fn radiance_with_differential(
        &self,
        (ray, diff): (&Ray, Option<&RayDifferential>),
        depth: u32,
        weight: Rgb,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
        deepest: &mut u32,
    ) -> Rgb {
        let hit = self.world.accel.closest_hit(ray, f32::INFINITY);
        let mut shadows = Shadows::Trace;
        self.radiance_at_hit(
            (ray, diff),
            hit,
            &mut shadows,
            depth,
            weight,
            stream,
            stats,
            deepest,
        )
    }

    /// [`Tracer::radiance_with_differential`] given the ray's closest hit `hit` (as
    /// `Accel::closest_hit(ray, ∞)` returns it), the local model at `hit` taking its shadow
    /// rays' answers from `shadows`: camera rays traced as a packet come in here.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn radiance_at_hit(
        &self,
        (ray, diff): (&Ray, Option<&RayDifferential>),
        hit: Option<SurfaceHit>,
        shadows: &mut Shadows<'_>,
        depth: u32,
        weight: Rgb,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
        deepest: &mut u32,
    ) -> Rgb {
        *deepest = (*deepest).max(depth);
        if let Some(e) = self.emitter_seen(ray, hit.as_ref()) {
            return e;
        }
        let Some(hit) = hit else {
            return self.world.background;
        };
        stats.refine_fallbacks += u64::from(hit.refine_fallback);
        if let Shadows::Shaded { color, rays } = *shadows
            && !(self.plan.reflection || self.plan.refraction)
        {
            // The recording pass's value is the whole answer: no branch follows, so the
            // material (with its texture lookups) is not read a second time.
            stats.rays.shadow += u64::from(rays);
            return color;
        }
        let m = &self.world.materials[hit.material as usize];
        let mut scratch = None;
        let at = material_at(self.world, &hit, m, diff, &mut scratch);
        let m = at.material;
        let o = orient(&hit, m);
        let v = -ray.dir;
        let mut color = match *shadows {
            // The recording pass's value, exact when none of its shadow rays was blocked.
            Shadows::Shaded { color, rays } => {
                stats.rays.shadow += u64::from(rays);
                color
            }
            _ => self.shade_local(&hit, &o, v, at, shadows, stream, stats),
        };
        // The plan turns off whole branches: with neither, this is the local integrator.
        let reflects = self.plan.reflection && m.reflect != Rgb::ZERO;
        let transmits = self.plan.refraction && m.transmit != Rgb::ZERO;
        if !(reflects || transmits) {
            return color;
        }
        // The side of the shape's own geometric normal the ray arrived on decides entering or
        // leaving (`o.entering`); `n_in` faces the incoming ray, and the geometric normal on
        // the same side keeps mirror rays above the true surface.
        let (n_in, g_in) = if o.entering {
            (hit.shading_normal, hit.geom_normal)
        } else {
            (-hit.shading_normal, -hit.geom_normal)
        };
        // The mirror and glass branches, Fresnel and total internal reflection included: the
        // same function the path tracer samples them with.
        let d = delta_lobes(
            m,
            ray.dir,
            n_in,
            g_in,
            o.entering,
            self.plan.reflection,
            self.plan.refraction,
        );
        if d.total_internal_reflection {
            stats.total_internal_reflections += 1;
            // The transmitted share goes into reflection (never a zero-vector ray): one ray
            // along the mirror direction carries kr + kt. It counts as a refraction ray when
            // the material itself does not reflect, so a scene without reflective materials
            // traces no reflection rays.
            let k = d.reflect;
            if k != Rgb::ZERO {
                let kind = if reflects {
                    RayKind::Reflection
                } else {
                    RayKind::Refraction
                };
                let dir = d.reflect_dir;
                let rdiff = diff.and_then(|r| r.reflected(hit.point, n_in));
                let branch = (dir, k, kind, rdiff.as_ref());
                if let Some(c) = self.secondary(&hit, branch, depth, weight, stream, stats, deepest)
                {
                    color += k * c;
                }
            }
            return color;
        }
        if d.reflect != Rgb::ZERO {
            let (dir, kr) = (d.reflect_dir, d.reflect);
            let rdiff = diff.and_then(|r| r.reflected(hit.point, n_in));
            let branch = (dir, kr, RayKind::Reflection, rdiff.as_ref());
            if let Some(c) = self.secondary(&hit, branch, depth, weight, stream, stats, deepest) {
                color += kr * c;
            }
        }
        if let (Some(dir), true) = (d.transmit_dir, d.transmit != Rgb::ZERO) {
            let kt = d.transmit;
            let eta = if o.entering { 1.0 / m.ior } else { m.ior };
            let tdiff = diff.and_then(|r| r.refracted(hit.point, n_in, eta));
            let branch = (dir, kt, RayKind::Refraction, tdiff.as_ref());
            if let Some(c) = self.secondary(&hit, branch, depth, weight, stream, stats, deepest) {
                color += kt * c;
            }
        }
        color
    }

    /// The area light `ray` meets before the surface `hit` (or at all, when it hits nothing):
    /// its radiance from the emitting side, black from the other.
    #[inline]
    pub(crate) fn emitter_seen(&self, ray: &Ray, hit: Option<&SurfaceHit>) -> Option<Rgb> {
        if self.plan.emitters.is_empty() {
            return None;
        }
        let t_max = hit.map_or(f32::INFINITY, |h| h.t);
        let (i, e) = nearest_emitter(self.world, &self.plan.emitters, ray, t_max)?;
        Some(if e.front {
            self.world.lights[i].diffuse
        } else {
            Rgb::ZERO
        })
    }

    /// Traces a reflected or refracted ray (`branch`: direction, coefficient, kind) unless the
    /// depth cap or adaptive depth control forbids it; a forbidden ray contributes black
    /// (`None`), as in POV-Ray.
    #[allow(clippy::too_many_arguments)]
    fn secondary(
        &self,
        hit: &SurfaceHit,
        (dir, k, kind, diff): (Vec3A, Rgb, RayKind, Option<&RayDifferential>),
        depth: u32,
        weight: Rgb,
        stream: &mut SampleStream,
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
        Some(self.radiance_with_differential(
            (&ray, diff),
            depth + 1,
            child_weight,
            stream,
            stats,
            deepest,
        ))
    }

    /// The shadow rays a camera ray's hit would trace, noted into `rays[light][k]` (`Shadows::
    /// Record`), for a block of pixels whose shadow rays are then traced as packets; returns
    /// the local model's value with every one of them unblocked. Only for worlds where
    /// [`Tracer::packet_shadows`] holds.
    pub(crate) fn record_shadows(
        &self,
        (ray, diff): (&Ray, Option<&RayDifferential>),
        hit: &SurfaceHit,
        rays: &mut ShadowRays,
        k: usize,
        stats: &mut RenderStats,
    ) -> Rgb {
        // `radiance_at_hit`'s shading point, its local model with every shadow ray noted.
        let m = &self.world.materials[hit.material as usize];
        let mut scratch = None;
        let at = material_at(self.world, hit, m, diff, &mut scratch);
        let o = orient(hit, at.material);
        let mut shadows = Shadows::Record { rays, k };
        // Point and directional lights only: the stream is not read.
        let mut stream = SampleStream::of_pixel(0, 0, 0);
        self.shade_local(hit, &o, -ray.dir, at, &mut shadows, &mut stream, stats)
    }

    /// True when a hit's shadow rays may be answered by packets (`Shadows::Known`): every light
    /// a point or directional one (no stream numbers, at most [`MAX_PACKET_LIGHTS`]), and a
    /// shadow ray's transmittance its occlusion (no emitters to meet, no transmissive shadows).
    pub(crate) fn packet_shadows(&self) -> bool {
        let lights = &self.world.lights;
        lights.len() <= MAX_PACKET_LIGHTS
            && lights.iter().all(|l| !matches!(l.kind, LightKind::Area(_)))
            && self.plan.emitters.is_empty()
            && !self.plan.transmitted_shadows
    }

    /// The local model at a hit, summed over lights:
    /// `Σ ka·La + att·T·(kd·Ld·max(l·n,0) + ks·Ls·S)`, with `T` the shadow transmittance; an
    /// area light's direct term is that integrated over its solid angle (`area_local`).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn shade_local(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        v: Vec3A,
        at: AtHit<'_>,
        shadows: &mut Shadows<'_>,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        let model = self.settings.model;
        // Textures are already applied (`material_at`).
        let (m, ka, kd) = (at.material, at.ambient, at.diffuse);
        let mut out = Rgb::ZERO;
        for (i, light) in self.world.lights.iter().enumerate() {
            // Ambient: neither attenuated nor shadowed.
            out += ka * light.ambient;
            if !self.plan.direct[i] {
                // The plan proved this light's direct term is 0 wherever a ray can get.
                continue;
            }
            if let LightKind::Area(a) = &light.kind {
                let at = LocalPoint { hit, o, v, m, kd };
                out += self.area_local(&at, i, light, &a.shape, stream, stats);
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
                match shadows {
                    // `Shaded` never gets here (`radiance_at_hit` takes its value instead).
                    Shadows::Trace | Shadows::Shaded { .. } => {
                        self.shadow_transmittance(hit, o, light.kind, inc.l, stats)
                    }
                    Shadows::Record { rays, k } => {
                        if let Some(segment) = shadow_ray(hit, o, light.kind, inc.l) {
                            rays.segments[i][*k] = segment;
                            rays.noted[i] |= 1 << *k;
                        }
                        Rgb::ONE
                    }
                    Shadows::Known { rays, blocked, k } => {
                        if rays.noted[i] >> *k & 1 == 0 {
                            Rgb::ONE
                        } else {
                            stats.rays.shadow += 1;
                            if blocked[i] >> *k & 1 == 1 {
                                Rgb::ZERO
                            } else {
                                Rgb::ONE
                            }
                        }
                    }
                }
            } else {
                Rgb::ONE
            };
            if visibility != Rgb::ZERO {
                out += inc.attenuation * visibility * direct;
            }
        }
        out
    }

    /// The lecture's model integrated over area light `i`'s solid angle Ω:
    /// `(1/π)·∫_Ω (kd·max(n·l,0) + ks·S(l,v))·L·T dω` (with `Ld = Ls = L`), estimated from the
    /// light's stratified samples, each `direct(l)·T/(π·pdf(l))`. For a small sphere at
    /// distance d this is the point light `Ld = L·r²` with `attenuation = [0, 0, 1]`.
    fn area_local(
        &self,
        at: &LocalPoint<'_>,
        i: usize,
        light: &Light,
        shape: &AreaShape,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        let LocalPoint { hit, o, v, m, kd } = *at;
        let n = self.plan.light_samples[i];
        let grid = self.plan.light_strata[i];
        let mut sum = Rgb::ZERO;
        for j in 0..n {
            let u = stratified(j, grid, stream.next_array());
            let Some(s) = shape.sample(hit.point, u) else {
                continue;
            };
            let direct = self.settings.model.direct(kd, m, light, o.shading, s.l, v);
            if direct == Rgb::ZERO {
                continue;
            }
            let visibility = if self.plan.shadow_rays[i] {
                match spawn_ray_to(hit.point, hit.point_error, o.geom, s.point) {
                    Some((ray, t_max)) => {
                        stats.rays.shadow += 1;
                        self.transmittance(&ray, t_max, Some(i))
                    }
                    None => Rgb::ONE,
                }
            } else {
                Rgb::ONE
            };
            if visibility != Rgb::ZERO {
                sum += direct * visibility / s.pdf;
            }
        }
        sum * (FRAC_1_PI / n.max(1) as f32)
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
        let Some((ray, t_max)) = shadow_ray(hit, o, kind, l) else {
            return Rgb::ONE;
        };
        stats.rays.shadow += 1;
        self.transmittance(&ray, t_max, None)
    }

    /// [`Tracer::shadow_transmittance`] along `ray` up to `t_max`: area lights other than
    /// light `except` (the one the ray goes to) are opaque.
    fn transmittance(&self, ray: &Ray, t_max: f32, except: Option<usize>) -> Rgb {
        let emitters = &self.plan.emitters;
        if !emitters.is_empty() && emitter_blocks(self.world, emitters, ray, t_max, except) {
            return Rgb::ZERO;
        }
        let ray = *ray;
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
            // A sphere is crossed once or twice: `powi` (a libcall per channel) multiplies
            // 1·kt and 1·(kt·kt) for those, the same bits as these products.
            t *= match crossings {
                1 => kt,
                2 => kt * kt,
                n => Rgb::new(
                    kt.x.powi(n as i32),
                    kt.y.powi(n as i32),
                    kt.z.powi(n as i32),
                ),
            };
            if t.max_element() > 0.0 {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        });
        if t.max_element() > 0.0 { t } else { Rgb::ZERO }
    }
}

/// The most lights a block's shadow packets serve ([`Tracer::packet_shadows`]).
pub(crate) const MAX_PACKET_LIGHTS: usize = 4;

/// A block's shadow rays: `segments[light][pixel]` (the ray with its `t_max`), valid where
/// bit `pixel` of `noted[light]` is set. Kept for a whole tile, so only `noted` is reset per
/// block and a segment is written once, whole, when the local model notes it.
pub(crate) struct ShadowRays {
    pub segments: [[(Ray, f32); Accel::PACKET]; MAX_PACKET_LIGHTS],
    pub noted: [u32; MAX_PACKET_LIGHTS],
}

impl ShadowRays {
    pub(crate) fn new() -> ShadowRays {
        let unused = (
            Ray {
                origin: Vec3A::ZERO,
                dir: Vec3A::X,
            },
            0.0,
        );
        ShadowRays {
            segments: [[unused; Accel::PACKET]; MAX_PACKET_LIGHTS],
            noted: [0; MAX_PACKET_LIGHTS],
        }
    }
}

/// Where the local model's shadow rays get their answer.
pub(crate) enum Shadows<'a> {
    /// Each is traced when it comes (`shadow_transmittance`).
    Trace,
    /// Each is noted in `rays` for pixel `k` of a block and counted as unblocked:
    /// the pass before the block's shadow packets.
    Record { rays: &'a mut ShadowRays, k: usize },
    /// The packets' answers for pixel `k`: bit `k` of `blocked[light]` for the ray noted in
    /// `rays` (the same ray, since the same hit asks again).
    Known {
        rays: &'a ShadowRays,
        blocked: &'a [u32; MAX_PACKET_LIGHTS],
        k: usize,
    },
    /// The local model's value from the recording pass, `rays` shadow rays noted and none
    /// blocked: what `Known` would compute again (each unblocked ray's visibility is 1 in both).
    Shaded { color: Rgb, rays: u32 },
}

/// A shading point as the local model reads it.
#[derive(Clone, Copy)]
struct LocalPoint<'a> {
    hit: &'a SurfaceHit,
    o: &'a Oriented,
    v: Vec3A,
    m: &'a Material,
    /// kd at the point (the checker applied).
    kd: Rgb,
}

/// The shadow ray from a hit toward a light (on the side the normal `o.geom` faces) and how far
/// it may go: to `illum_math::spawn::SHADOW_EPSILON` short of a point light, without end toward a directional one.
/// `None` when no valid ray leaves the surface (the light then counts as unblocked). Shared by
/// the Whitted tracer and the path tracer's next-event estimation.
pub(crate) fn shadow_ray(
    hit: &SurfaceHit,
    o: &Oriented,
    kind: LightKind,
    l: Vec3A,
) -> Option<(Ray, f32)> {
    match kind {
        LightKind::Point { position } => spawn_ray_to(hit.point, hit.point_error, o.geom, position),
        LightKind::Directional { .. } => {
            spawn_ray(hit.point, hit.point_error, o.geom, l).map(|r| (r, f32::INFINITY))
        }
        // Sampled points, not the light: the callers spawn toward each.
        LightKind::Area(_) => None,
    }
}

#[cfg(test)]
mod tests;
