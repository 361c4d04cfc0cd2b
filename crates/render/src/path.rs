//! The path tracer: unidirectional path tracing of the same scene the local and Whitted
//! integrators shade (Kajiya 1986, "The rendering equation"; the estimator of pbrt-v4's
//! `PathIntegrator`).
//!
//! At every hit with a diffuse or specular lobe, next-event estimation adds each point and
//! directional light (delta lights: only a shadow ray can reach them), with the lecture's
//! units (radiant intensity `π·Ld`, see `illum_shading::brdf`), so at the first hit under the
//! default BRDF this is the local model without its ambient term, bit for bit. Shadow rays stop
//! at any surface, transmissive or not: light reaches a point through glass only along paths
//! (there are no caustics from point lights in a unidirectional tracer; pbrt and Mitsuba
//! agree). Then one scattering is sampled: a lobe of the BRDF by importance, or the mirror or
//! glass branch of the Whitted tracer, each chosen by its share of the albedo's luminance.
//! Area lights are found both ways: by next-event estimation (stratified samples at the first
//! hit, one at later ones) and by a BSDF-sampled ray that hits one, the two combined by multiple
//! importance sampling with the power heuristic (Veach 1995), so no light is counted twice.
//! Where the vertex's BSDF sample will not look for emitters (the depth cap, no bounces
//! planned) light sampling alone counts, with weight 1.
//! A path that escapes carries the background radiance: the constant environment is found by
//! BSDF sampling alone (cosine-weighted sampling already draws what it would, so there is no
//! light sample to weigh against and no multiple importance sampling). No ambient term.
//!
//! `max_depth` counts bounces after the camera ray, as in Whitted: 0 is direct light at the
//! first hit. After [`ROULETTE_AFTER`] bounces Russian roulette ends a path with probability
//! `1 − q`, `q` the largest channel of its throughput clamped to `[0.05, 1]`, and divides the
//! survivors by `q`: unbiased, with the weight of a surviving path bounded by 20.

use crate::area::{area_shape, emitter_blocks, nearest_emitter, power_heuristic, stratified};
use crate::differential::RayDifferential;
use crate::integrator::{Oriented, Tracer, orient, shadow_ray};
use crate::settings::{LightSampling, MIN_SURVIVAL, ROULETTE_AFTER};
use crate::stats::RenderStats;
use crate::stream::SampleStream;
use crate::texturing::material_at;
use illum_geometry::SurfaceHit;
use illum_math::spawn::{spawn_ray, spawn_ray_to};
use illum_math::{Ray, Rgb, Vec3A};
use illum_shading::brdf::luminance;
use illum_shading::delta::delta_lobes;
use illum_shading::{AreaShape, Light, LightKind, Lobes};
use std::f32::consts::FRAC_1_PI;

/// The largest f32 below 1.
const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// What the next ray of a path is, for the statistics.
#[derive(Clone, Copy)]
enum Bounce {
    Reflection,
    Refraction,
}

/// The vertex a BSDF-sampled ray left, for weighing an emitter it hits against light sampling.
#[derive(Clone, Copy)]
struct BsdfVertex {
    /// Where the ray started.
    origin: Vec3A,
    /// Density of the lobes' sampling of its direction.
    pdf: f32,
    /// It was the first hit (which takes each area light's full sample count).
    first: bool,
}

fn count(kind: Bounce, stats: &mut RenderStats) {
    match kind {
        Bounce::Reflection => stats.rays.reflection += 1,
        Bounce::Refraction => stats.rays.refraction += 1,
    }
}

impl Tracer<'_> {
    /// One path's estimate of the radiance arriving along the camera ray `ray`; `stream`
    /// holds the sample's random numbers. Never recurses, never allocates. Textures are read
    /// at their finest level.
    pub fn path_radiance(
        &self,
        ray: &Ray,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        self.path_radiance_with_differential(ray, None, stream, stats)
    }

    /// [`Tracer::path_radiance`] of a camera ray with its differential `diff`, which sizes
    /// texture lookups until the first bounce that is not a mirror or glass one.
    pub fn path_radiance_with_differential(
        &self,
        ray: &Ray,
        diff: Option<RayDifferential>,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        // The common scene (no area light, no differential: no image texture) gets a loop of
        // its own, without the emitter tests and the differential carried per bounce.
        if diff.is_none() && self.plan.emitters.is_empty() {
            self.trace_path::<true>(ray, None, stream, stats)
        } else {
            self.trace_path::<false>(ray, diff, stream, stats)
        }
    }

    /// The path loop; `PLAIN`: the plan has no emitters and `diff` is `None` (so it stays
    /// `None`), which the loop then need not test.
    #[inline(always)]
    fn trace_path<const PLAIN: bool>(
        &self,
        ray: &Ray,
        mut diff: Option<RayDifferential>,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        let world = self.world;
        let max_depth = self.settings.max_depth;
        let mut ray = *ray;
        let mut throughput = Rgb::ONE;
        let mut out = Rgb::ZERO;
        let mut bounces = 0u32;
        // The vertex the current ray was sampled from by the lobes, when light sampling there
        // was weighed against it; `None` for the camera ray and delta bounces (weight 1).
        let mut from: Option<BsdfVertex> = None;
        loop {
            let hit = world.accel.closest_hit(&ray, f32::INFINITY);
            if !PLAIN && !self.plan.emitters.is_empty() {
                let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
                if let Some((i, e)) = nearest_emitter(world, &self.plan.emitters, &ray, t_max) {
                    if e.front {
                        let w = self.emitter_weight(i, from, ray.dir, e.t);
                        out += throughput * world.lights[i].diffuse * w;
                    }
                    break;
                }
            }
            // By reference: the record stays where the query wrote it.
            let Some(hit) = hit.as_ref() else {
                if self.plan.environment {
                    out += throughput * world.background;
                }
                break;
            };
            stats.refine_fallbacks += u64::from(hit.refine_fallback);
            let m = &world.materials[hit.material as usize];
            let mut scratch = None;
            let at = material_at(
                world,
                hit,
                m,
                if PLAIN { None } else { diff.as_ref() },
                &mut scratch,
            );
            let m = at.material;
            let o = orient(hit, m);
            let v = -ray.dir;
            let lobes = Lobes::new(m, at.diffuse, self.settings.model);
            let at_cap = bounces >= max_depth;
            if !lobes.is_black() {
                // The lobes' sample from here looks for emitters unless the cap ends the path.
                let vertex = Vertex {
                    first: bounces == 0,
                    bsdf_follows: self.plan.scatter && !at_cap,
                };
                out += throughput * self.next_event(hit, &o, v, &lobes, vertex, stream, stats);
            }
            if at_cap && !self.plan.environment {
                break;
            }
            // A bounce's four numbers at once, two per hash: the branch choice (reused for
            // the lobe), the direction, and Russian roulette.
            let u: [f32; 4] = stream.next_array();
            let Some((dir, weight, kind, by_lobes)) = self.scatter(hit, &o, &ray, &lobes, u, stats)
            else {
                break;
            };
            if !PLAIN {
                from = (by_lobes && !self.plan.emitters.is_empty()).then(|| BsdfVertex {
                    origin: hit.point,
                    pdf: lobes.pdf(o.shading, dir, v),
                    first: bounces == 0,
                });
                diff = diff.and_then(|d| Self::carry(hit, &o, m, d, &ray, dir));
            }
            throughput *= weight;
            if throughput == Rgb::ZERO {
                break;
            }
            // At the depth cap the vertex still gets its direct light from the environment,
            // as it got the point lights' above: the sampled direction is traced once more and
            // adds the background if it escapes (the environment is found by BSDF sampling
            // only, so this ray is its direct-light sample; Mitsuba's `max_depth = D + 2`
            // counts it the same way). A path ended here is not a ray cut to black, and the
            // depth-cap statistics (Whitted's) do not count it.
            if at_cap {
                if let Some(last) = spawn_ray(hit.point, hit.point_error, hit.geom_normal, dir) {
                    count(kind, stats);
                    // Emitters are opaque; the ones it meets were counted by light sampling.
                    let emitters = &self.plan.emitters;
                    if !world.accel.occluded(&last, f32::INFINITY)
                        && (PLAIN || !emitter_blocks(world, emitters, &last, f32::INFINITY, None))
                    {
                        out += throughput * world.background;
                    }
                }
                break;
            }
            if bounces >= ROULETTE_AFTER {
                let q = throughput.max_element().clamp(MIN_SURVIVAL, 1.0);
                if u[3] >= q {
                    break;
                }
                throughput /= q;
            }
            let Some(next) = spawn_ray(hit.point, hit.point_error, hit.geom_normal, dir) else {
                break;
            };
            count(kind, stats);
            ray = next;
            bounces += 1;
        }
        stats.record_tree_depth(bounces);
        out
    }

    /// The differential of the next ray when it is the mirror or glass direction (reflected
    /// or refracted as that ray was); dropped after any other bounce.
    fn carry(
        hit: &SurfaceHit,
        o: &Oriented,
        m: &illum_shading::Material,
        d: RayDifferential,
        ray: &Ray,
        dir: Vec3A,
    ) -> Option<RayDifferential> {
        let (n_in, g_in) = if o.entering {
            (hit.shading_normal, hit.geom_normal)
        } else {
            (-hit.shading_normal, -hit.geom_normal)
        };
        // The delta branches give these directions exactly; a lobe sample equals the mirror
        // direction with probability 0 and never goes below the surface.
        if dir == illum_math::vector::reflect_above(ray.dir, n_in, g_in) {
            return d.reflected(hit.point, n_in);
        }
        if dir.dot(n_in) < 0.0 && m.transmits() {
            let eta = if o.entering { 1.0 / m.ior } else { m.ior };
            return d.refracted(hit.point, n_in, eta);
        }
        None
    }

    /// Samples the next direction at `hit` and its weight `f·cos/pdf` (delta branches: their
    /// coefficient), each branch chosen with probability proportional to the luminance of its
    /// albedo and divided by it, and whether the lobes (not a delta branch) drew it. `None`
    /// ends the path: nothing scatters, or the sample went below the surface (a zero sample,
    /// not redrawn).
    fn scatter(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        ray: &Ray,
        lobes: &Lobes<'_>,
        u: [f32; 4],
        stats: &mut RenderStats,
    ) -> Option<(Vec3A, Rgb, Bounce, bool)> {
        let m = &self.world.materials[hit.material as usize];
        let w_lobes = if self.plan.scatter {
            lobes.weight()
        } else {
            0.0
        };
        let reflect = self.plan.reflection && m.reflect != Rgb::ZERO;
        let transmit = self.plan.refraction && m.transmit != Rgb::ZERO;
        if !reflect && !transmit {
            // No delta branch (the common diffuse hit): the lobes are chosen with probability
            // 1, and the choice number picks the lobe.
            if !(w_lobes > 0.0) {
                return None;
            }
            return Self::sample_lobes(o, ray, lobes, [u[0], u[1], u[2]], 1.0)
                .map(|(d, w, k)| (d, w, k, true));
        }
        // The normals facing the incoming ray decide refraction, whatever `two_sided` says.
        let (n_in, g_in) = if o.entering {
            (hit.shading_normal, hit.geom_normal)
        } else {
            (-hit.shading_normal, -hit.geom_normal)
        };
        let delta = delta_lobes(m, ray.dir, n_in, g_in, o.entering, reflect, transmit);
        stats.total_internal_reflections += u64::from(delta.total_internal_reflection);
        let w_reflect = luminance(delta.reflect).max(0.0);
        let w_transmit = luminance(delta.transmit).max(0.0);
        let total = w_lobes + w_reflect + w_transmit;
        if !(total > 0.0) {
            return None;
        }
        let choice = u[0] * total;
        if choice < w_lobes {
            // The choice number rescaled to [0, 1) is uniform given the choice, so it also
            // picks the lobe (pbrt-v4 reuses sample dimensions the same way).
            let u0 = (choice / w_lobes).min(ONE_MINUS_EPSILON);
            return Self::sample_lobes(o, ray, lobes, [u0, u[1], u[2]], total / w_lobes)
                .map(|(d, w, k)| (d, w, k, true));
        }
        if choice < w_lobes + w_reflect || w_transmit == 0.0 {
            if w_reflect == 0.0 {
                return None;
            }
            let kind = if m.reflects() {
                Bounce::Reflection
            } else {
                // Total internal reflection of a material that does not reflect belongs to
                // the refraction branch, as in the Whitted tracer.
                Bounce::Refraction
            };
            return Some((
                delta.reflect_dir,
                delta.reflect * (total / w_reflect),
                kind,
                false,
            ));
        }
        let dir = delta.transmit_dir?;
        Some((
            dir,
            delta.transmit * (total / w_transmit),
            Bounce::Refraction,
            false,
        ))
    }

    /// A direction from the lobes for the numbers `u`, its weight times `inv_choice`, the
    /// reciprocal of the probability the lobes were chosen with.
    #[inline]
    fn sample_lobes(
        o: &Oriented,
        ray: &Ray,
        lobes: &Lobes<'_>,
        u: [f32; 3],
        inv_choice: f32,
    ) -> Option<(Vec3A, Rgb, Bounce)> {
        let s = lobes.sample(o.shading, -ray.dir, u)?;
        // A shading normal may tilt a sample under the true surface: it carries nothing.
        if !(s.dir.dot(o.geom) > 0.0) {
            return None;
        }
        Some((s.dir, s.weight * inv_choice, Bounce::Reflection))
    }

    /// Next-event estimation: every light the plan keeps, through an unblocked shadow ray,
    /// `att·π·f·(n·l)` with the light's `Ld` and `Ls` (see `Lobes::direct`); area lights by
    /// [`Tracer::area_next_event`].
    #[allow(clippy::too_many_arguments)]
    fn next_event(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        v: Vec3A,
        lobes: &Lobes<'_>,
        vertex: Vertex,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        let mut out = Rgb::ZERO;
        for (i, light) in self.world.lights.iter().enumerate() {
            if !self.plan.direct[i] {
                continue;
            }
            if let LightKind::Area(a) = &light.kind {
                let at = (hit, o, v, lobes);
                out += self.area_next_event(at, i, light, &a.shape, vertex, stream, stats);
                continue;
            }
            let Some(inc) = light.incidence(hit.point) else {
                continue;
            };
            let direct = lobes.direct(light, o.shading, inc.l, v);
            if direct == Rgb::ZERO || inc.attenuation == 0.0 {
                continue;
            }
            if self.plan.shadow_rays[i] && self.blocked(hit, o, light.kind, inc.l, stats) {
                continue;
            }
            out += inc.attenuation * direct;
        }
        out
    }

    /// Area light `i` at a vertex: its stratified samples (all of them at the first hit, one
    /// later), each `π·f·(n·l)·L/(π·pdf)` times its power-heuristic weight against the lobes'
    /// sampling where that looks for emitters (`vertex.bsdf_follows`; lights that cast shadows only,
    /// since a BSDF ray cannot pass a blocker).
    #[allow(clippy::too_many_arguments)]
    fn area_next_event(
        &self,
        (hit, o, v, lobes): (&SurfaceHit, &Oriented, Vec3A, &Lobes<'_>),
        i: usize,
        light: &Light,
        shape: &AreaShape,
        vertex: Vertex,
        stream: &mut SampleStream,
        stats: &mut RenderStats,
    ) -> Rgb {
        let (n, grid) = if vertex.first {
            (self.plan.light_samples[i], self.plan.light_strata[i])
        } else {
            (1, (1, 1))
        };
        let shadows = self.plan.shadow_rays[i];
        let weighed = match self.settings.light_sampling {
            LightSampling::Mis => vertex.bsdf_follows && shadows,
            LightSampling::LightOnly => false,
            LightSampling::BsdfOnly if vertex.bsdf_follows && shadows => return Rgb::ZERO,
            LightSampling::BsdfOnly => false,
        };
        let mut sum = Rgb::ZERO;
        for j in 0..n {
            let u = stratified(j, grid, stream.next_array());
            let Some(s) = shape.sample(hit.point, u) else {
                continue;
            };
            let direct = lobes.direct(light, o.shading, s.l, v);
            if direct == Rgb::ZERO {
                continue;
            }
            if shadows && self.blocked_toward(hit, o, s.point, i, stats) {
                continue;
            }
            let w = if weighed {
                // The lobes never keep a direction under the true surface.
                let pdf_bsdf = if s.l.dot(o.geom) > 0.0 {
                    lobes.pdf(o.shading, s.l, v)
                } else {
                    0.0
                };
                power_heuristic(n as f32 * s.pdf, pdf_bsdf)
            } else {
                1.0
            };
            sum += direct * (w / s.pdf);
        }
        sum * (FRAC_1_PI / n.max(1) as f32)
    }

    /// The weight of area light `i`'s radiance reached by a ray in direction `dir` that met it
    /// at distance `t`: 1 from the camera or a delta bounce, the power heuristic against light
    /// sampling from a vertex that weighed it (0 for a light that casts no shadows: light
    /// sampling alone counts it, blockers and all).
    fn emitter_weight(&self, i: usize, from: Option<BsdfVertex>, dir: Vec3A, t: f32) -> f32 {
        let Some(from) = from else {
            return 1.0;
        };
        if !self.plan.direct[i] {
            return 1.0;
        }
        if !self.plan.shadow_rays[i] {
            return 0.0;
        }
        match self.settings.light_sampling {
            LightSampling::Mis => {}
            LightSampling::LightOnly => return 0.0,
            LightSampling::BsdfOnly => return 1.0,
        }
        let Some(shape) = area_shape(self.world, i) else {
            return 1.0;
        };
        let n = if from.first {
            self.plan.light_samples[i]
        } else {
            1
        };
        let pdf_light = n as f32 * shape.pdf_hit(from.origin, dir, t);
        power_heuristic(from.pdf, pdf_light)
    }

    /// Whether any surface or another area light lies between the hit and the point `target`
    /// on area light `i`.
    fn blocked_toward(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        target: Vec3A,
        i: usize,
        stats: &mut RenderStats,
    ) -> bool {
        let Some((ray, t_max)) = spawn_ray_to(hit.point, hit.point_error, o.geom, target) else {
            return false;
        };
        stats.rays.shadow += 1;
        let emitters = &self.plan.emitters;
        self.world.accel.occluded(&ray, t_max)
            || emitter_blocks(self.world, emitters, &ray, t_max, Some(i))
    }

    /// Whether any surface lies between the hit and the light (first-blocker query).
    fn blocked(
        &self,
        hit: &SurfaceHit,
        o: &Oriented,
        kind: LightKind,
        l: Vec3A,
        stats: &mut RenderStats,
    ) -> bool {
        let Some((ray, t_max)) = shadow_ray(hit, o, kind, l) else {
            return false;
        };
        stats.rays.shadow += 1;
        let emitters = &self.plan.emitters;
        self.world.accel.occluded(&ray, t_max)
            || (!emitters.is_empty() && emitter_blocks(self.world, emitters, &ray, t_max, None))
    }
}

/// What next-event estimation needs to know of a vertex.
#[derive(Clone, Copy)]
struct Vertex {
    /// The path's first hit.
    first: bool,
    /// The lobes' sample from here will look for emitters: weigh light samples against it.
    bsdf_follows: bool,
}

#[cfg(test)]
mod tests;
