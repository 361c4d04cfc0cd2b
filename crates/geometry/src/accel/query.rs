//! The queries: closest hit, occlusion and transmissive crossings, each through the layout the
//! build chose (a row of primitives, the CWBVH, or the BVH2), with one tie order `(t, input,
//! slot)` so that every traversal order returns what [`super::BruteForce`] returns.

use super::best::Best;
use super::frame::{Prepared, RayFrame};
use super::prim::{PackedPrim, Tables};
use super::types::{Accel, Tree};
use super::wide::packet::{PACKET, octant_inv4};
use super::wide::{self, ClosestQuery, OcclusionQuery};
use crate::shape::{Plane, ShapeHit, WatertightRay};
use crate::{MaterialId, SurfaceHit};
use illum_math::Ray;
use obvhs::ray::RayHit;
use std::ops::ControlFlow;

impl Accel {
    /// Closest bounded hit on the prepared ray (`t` on `prep.ray`), as `(hit, slot)`.
    #[inline]
    fn closest_bounded(&self, prep: &Prepared) -> Option<(ShapeHit, usize)> {
        let (prims, surfaces, ray, kappa) = (&self.prims, &self.tables, &prep.ray, prep.kappa);
        let mut best = Best::new(prep.t_max);
        if let Tree::Linear = self.tree {
            // The traversal closure's body, written out so it inlines: a closure call per
            // primitive costs a 3-sphere render a tenth of its instructions (docs/performance.md).
            // Only the row's candidates: the slots it leaves out are spheres whose test returns
            // `None` (the same clear miss, four at a time).
            let mut candidates = self.linear_candidates(ray);
            while candidates != 0 {
                let slot = candidates.trailing_zeros() as usize;
                candidates &= candidates - 1;
                let p = &prims[slot];
                if let Some(h) = p.intersect(surfaces, ray, best.limit()) {
                    best.offer(h, p.input, slot);
                }
            }
            return best.hit.map(|(h, _, slot)| (h, slot));
        }
        // Trees only: a scene of spheres small enough for the linear layout would pay the
        // triangle set-up for nothing.
        let wray = WatertightRay::new(ray);
        let mut q = ClosestQuery {
            prims,
            tables: surfaces,
            ray,
            wray: &wray,
            kappa,
            best,
        };
        match &self.tree {
            Tree::Empty | Tree::Linear => {}
            Tree::Wide(b) => wide::closest(b, self.frame.bvh_ray(prep)?, &mut q),
            Tree::Binary(b) => {
                let mut rh = RayHit::none();
                b.ray_traverse(self.frame.bvh_ray(prep)?, &mut rh, |_, slot| {
                    wide::closest_test(&mut q, slot).unwrap_or(f32::INFINITY)
                });
            }
        }
        q.best.hit.map(|(h, _, slot)| (h, slot))
    }

    /// The linear layout's slots that `ray` may hit, one bit each: all but the spheres of its
    /// row with a clear miss (the build gives every linear layout a row).
    #[inline(always)]
    fn linear_candidates(&self, ray: &Ray) -> u64 {
        self.row.as_ref().map_or(0, |row| row.candidates(ray))
    }

    /// The nearest hit with `0 < t < t_max`.
    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        closest_hit_with(
            &self.frame,
            ray,
            t_max,
            &self.planes,
            &self.prims,
            &self.tables,
            |prep| self.closest_bounded(prep),
        )
    }

    /// True when any surface lies on the segment `0 < t < t_max`.
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if planes_block(&self.planes, ray, t_max) {
            return true;
        }
        let Some(prep) = self.frame.prepare(ray, t_max) else {
            return false;
        };
        let (prims, surfaces, pray) = (&self.prims, &self.tables, &prep.ray);
        let blocks = |h: Option<ShapeHit>| h.is_some_and(|h| prep.shift + h.t < t_max);
        if let Tree::Linear = self.tree {
            let mut candidates = self.linear_candidates(pray);
            while candidates != 0 {
                let p = &prims[candidates.trailing_zeros() as usize];
                candidates &= candidates - 1;
                if blocks(p.intersect(surfaces, pray, prep.t_max)) {
                    return true;
                }
            }
            return false;
        }
        let wray = WatertightRay::new(pray);
        let q = OcclusionQuery {
            prims,
            tables: surfaces,
            prep: &prep,
            wray: &wray,
            t_max,
        };
        let Some(traverse_ray) = self.frame.bvh_ray(&prep) else {
            return false;
        };
        match &self.tree {
            Tree::Empty | Tree::Linear => false,
            Tree::Wide(b) => wide::occluded(b, traverse_ray, &q),
            // obvhs stops an any-hit traversal at the first `t` below the ray's `tmax`.
            Tree::Binary(b) => !b.ray_traverse_miss(traverse_ray, |_, slot| {
                if wide::blocks(&q, slot) {
                    0.0
                } else {
                    f32::INFINITY
                }
            }),
        }
    }

    /// The most rays [`Accel::closest_hits`] and [`Accel::occluded_rays`] take at once.
    pub const PACKET: usize = PACKET;

    /// True when [`Accel::closest_hits`] and [`Accel::occluded_rays`] trace packets (the tree
    /// is the CWBVH); otherwise they take the rays one at a time, and callers gain nothing by
    /// batching them.
    pub fn traces_packets(&self) -> bool {
        matches!(self.tree, Tree::Wide(_))
    }

    /// [`Accel::closest_hit`] of each of up to [`Accel::PACKET`] rays: `out[i]` for `rays[i]`,
    /// the same hits bit for bit. Where the tree is the CWBVH, the rays of one octant are traced
    /// as one packet (`wide/packet.rs`), which reads each node once for all of them.
    pub fn closest_hits(&self, rays: &[Ray], t_max: f32, out: &mut [Option<SurfaceHit>]) {
        assert!(rays.len() <= PACKET && out.len() == rays.len());
        let Tree::Wide(bvh) = &self.tree else {
            for (o, r) in out.iter_mut().zip(rays) {
                *o = self.closest_hit(r, t_max);
            }
            return;
        };
        let mut pk = self.packet(rays.len(), |i| Some((&rays[i], t_max)));
        if pk.active == 0 {
            for (o, r) in out.iter_mut().zip(rays) {
                *o = finish_closest(r, t_max, None, &self.planes, &self.prims, &self.tables);
            }
            return;
        }
        let (preps, wrays) = (&pk.preps, &pk.wrays);
        let mut qs: [ClosestQuery; PACKET] = std::array::from_fn(|i| ClosestQuery {
            prims: &self.prims,
            tables: &self.tables,
            ray: &preps[i].ray,
            wray: &wrays[i],
            kappa: self.frame.kappa(),
            best: Best::new(if pk.prepared >> i & 1 == 1 {
                preps[i].t_max
            } else {
                0.0
            }),
        });
        let mut active = pk.active;
        while active != 0 {
            let (group, oct) = octant_group(&pk.bvh, active);
            active &= !group;
            if group.count_ones() == 1 {
                let i = group.trailing_zeros() as usize;
                wide::closest(bvh, pk.bvh[i], &mut qs[i]);
            } else {
                wide::closest_packet(bvh, &mut pk.bvh, group, oct, &mut qs);
            }
        }
        for (i, (o, r)) in out.iter_mut().zip(rays).enumerate() {
            let bounded = (pk.prepared >> i & 1 == 1)
                .then_some(preps[i])
                .and_then(|prep| {
                    let (h, _, slot) = qs[i].best.hit?;
                    let t = prep.shift + h.t;
                    (t < t_max).then_some((prep, h, slot, t))
                });
            *o = finish_closest(r, t_max, bounded, &self.planes, &self.prims, &self.tables);
        }
    }

    /// [`Accel::occluded`] of each of up to [`Accel::PACKET`] segments `(ray, t_max)`: bit `i`
    /// of the result is set when segment `i` is blocked. Traced in packets as
    /// [`Accel::closest_hits`] is.
    pub fn occluded_rays(&self, rays: &[(Ray, f32)]) -> u32 {
        assert!(rays.len() <= PACKET);
        self.occluded_of(rays.len(), |i| Some(&rays[i]))
    }

    /// [`Accel::occluded_rays`] of the segments of `rays` whose bit is set in `mask` (the others
    /// are not read): bit `i` of the result for `rays[i]`.
    pub fn occluded_where(&self, rays: &[(Ray, f32); PACKET], mask: u32) -> u32 {
        if mask == 0 {
            return 0;
        }
        self.occluded_of(PACKET, |i| (mask >> i & 1 == 1).then_some(&rays[i]))
    }

    /// The occlusion of segments `0..n`, segment `i` being `segment(i)` (`None`: left out).
    #[inline(always)]
    fn occluded_of<'r>(&self, n: usize, segment: impl Fn(usize) -> Option<&'r (Ray, f32)>) -> u32 {
        let Tree::Wide(bvh) = &self.tree else {
            return (0..n).fold(0, |m, i| {
                let b = segment(i).is_some_and(|(r, t)| self.occluded(r, *t));
                m | u32::from(b) << i
            });
        };
        let mut blocked = 0u32;
        let mut t_maxes = [0.0; PACKET];
        let mut pk = self.packet(n, |i| {
            let (r, t_max) = segment(i)?;
            if planes_block(&self.planes, r, *t_max) {
                blocked |= 1 << i;
                return None;
            }
            t_maxes[i] = *t_max;
            Some((r, *t_max))
        });
        if pk.active == 0 {
            return blocked;
        }
        let (preps, wrays) = (&pk.preps, &pk.wrays);
        let qs: [OcclusionQuery; PACKET] = std::array::from_fn(|i| OcclusionQuery {
            prims: &self.prims,
            tables: &self.tables,
            prep: &preps[i],
            wray: &wrays[i],
            t_max: t_maxes[i],
        });
        let mut active = pk.active;
        while active != 0 {
            let (group, oct) = octant_group(&pk.bvh, active);
            active &= !group;
            if group.count_ones() == 1 {
                let i = group.trailing_zeros() as usize;
                blocked |= u32::from(wide::occluded(bvh, pk.bvh[i], &qs[i])) << i;
            } else {
                blocked |= wide::occluded_packet(bvh, &mut pk.bvh, group, oct, &qs);
            }
        }
        blocked
    }

    /// Rays `0..n` made ready for a packet traversal, each the `(ray, t_max)` that `ray(i)`
    /// gives (`None`: left out): [`RayFrame::prepare`], the obvhs ray of those that enter the
    /// padded scene box, their watertight set-up. One pass writing each ray's values once into
    /// arrays that start as copies of one placeholder (never read for a ray left out).
    #[inline(always)]
    fn packet<'r>(&self, n: usize, mut ray: impl FnMut(usize) -> Option<(&'r Ray, f32)>) -> Packet {
        let placeholder = Ray {
            origin: glam::Vec3A::ZERO,
            dir: glam::Vec3A::X,
        };
        let mut pk = Packet {
            preps: [self.frame.placeholder(placeholder); PACKET],
            bvh: [obvhs::ray::Ray::new_inf(glam::Vec3A::ZERO, glam::Vec3A::X); PACKET],
            wrays: [WatertightRay::new(&placeholder); PACKET],
            prepared: 0,
            active: 0,
        };
        for i in 0..n {
            let Some(prep) = ray(i).and_then(|(r, t_max)| self.frame.prepare(r, t_max)) else {
                continue;
            };
            pk.preps[i] = prep;
            pk.prepared |= 1 << i;
            if let Some(b) = self.frame.bvh_ray(&prep) {
                pk.bvh[i] = b;
                pk.wrays[i] = WatertightRay::new(&prep.ray);
                pk.active |= 1 << i;
            }
        }
        pk
    }

    /// Calls `visit(material, crossings)` for every primitive the segment `0 < t < t_max`
    /// crosses (in no particular order; each primitive once, a dropped duplicate with its own
    /// material); stops as soon as `visit` breaks. Returns `true` when the walk completed.
    pub fn visit_crossings(
        &self,
        ray: &Ray,
        t_max: f32,
        mut visit: impl FnMut(MaterialId, u32) -> ControlFlow<()>,
    ) -> bool {
        if !visit_planes(&self.planes, ray, t_max, &mut visit) {
            return false;
        }
        let Some(prep) = self.frame.prepare(ray, t_max) else {
            return true;
        };
        let (prims, surfaces, dups, pray) = (&self.prims, &self.tables, &self.dups, &prep.ray);
        // True to go on.
        let mut visit_slot = |slot: usize| -> bool {
            let p = &prims[slot];
            let n = p.crossings(surfaces, pray, prep.t_max);
            if n > 0 {
                if visit(p.material, n).is_break() {
                    return false;
                }
                for d in dups.of(slot) {
                    if visit(d.material, n).is_break() {
                        return false;
                    }
                }
            }
            true
        };
        // obvhs stops an any-hit traversal at the first `t` below the ray's `tmax`.
        let closure = |_: &obvhs::ray::Ray, slot: usize| -> f32 {
            if visit_slot(slot) { f32::INFINITY } else { 0.0 }
        };
        match &self.tree {
            Tree::Empty => true,
            Tree::Linear => {
                // A sphere the row leaves out has no roots: no crossings to visit.
                let mut candidates = self.linear_candidates(pray);
                while candidates != 0 {
                    let slot = candidates.trailing_zeros() as usize;
                    candidates &= candidates - 1;
                    if !visit_slot(slot) {
                        return false;
                    }
                }
                true
            }
            Tree::Wide(b) => self
                .frame
                .bvh_ray(&prep)
                .is_none_or(|r| b.ray_traverse_miss(r, closure)),
            Tree::Binary(b) => self
                .frame
                .bvh_ray(&prep)
                .is_none_or(|r| b.ray_traverse_miss(r, closure)),
        }
    }
}

/// A packet's rays ready for the traversal ([`Accel::packet`]).
struct Packet {
    preps: [Prepared; PACKET],
    bvh: [obvhs::ray::Ray; PACKET],
    wrays: [WatertightRay; PACKET],
    /// Rays that [`RayFrame::prepare`] took, one bit each.
    prepared: u32,
    /// Prepared rays that enter the padded scene box: the traversal's rays.
    active: u32,
}

/// The rays of `active` in the octant of its first ray, and that octant (obvhs's `oct_inv4`).
#[inline]
fn octant_group(rays: &[obvhs::ray::Ray; PACKET], active: u32) -> (u32, u32) {
    let oct = octant_inv4(rays[active.trailing_zeros() as usize].direction);
    let mut group = 0;
    let mut m = active;
    while m != 0 {
        let i = m.trailing_zeros();
        m &= m - 1;
        group |= u32::from(octant_inv4(rays[i as usize].direction) == oct) << i;
    }
    (group, oct)
}

/// True when a plane lies on the segment `0 < t < t_max` (planes are tested beside the tree).
#[inline]
pub(crate) fn planes_block(planes: &[(Plane, MaterialId, u32)], ray: &Ray, t_max: f32) -> bool {
    planes
        .iter()
        .any(|(p, _, _)| p.intersect(ray, t_max).is_some())
}

/// Reports every plane the segment `0 < t < t_max` crosses to `visit`; false when it broke.
#[inline]
pub(crate) fn visit_planes(
    planes: &[(Plane, MaterialId, u32)],
    ray: &Ray,
    t_max: f32,
    visit: &mut impl FnMut(MaterialId, u32) -> ControlFlow<()>,
) -> bool {
    planes
        .iter()
        .all(|(p, m, _)| p.intersect(ray, t_max).is_none() || visit(*m, 1).is_continue())
}

/// Shared by [`Accel`] and [`super::BruteForce`], which differ only in `search`, the closest
/// bounded hit `(hit, slot)` on the prepared ray: the frame's preparation, the shift back to the
/// caller's `t`, then planes against the best bounded hit and the full record for the winner.
#[inline]
pub(crate) fn closest_hit_with(
    frame: &RayFrame,
    ray: &Ray,
    t_max: f32,
    planes: &[(Plane, MaterialId, u32)],
    prims: &[PackedPrim],
    tables: &Tables,
    search: impl FnOnce(&Prepared) -> Option<(ShapeHit, usize)>,
) -> Option<SurfaceHit> {
    let bounded = frame.prepare(ray, t_max).and_then(|prep| {
        let (h, slot) = search(&prep)?;
        let t = prep.shift + h.t;
        (t < t_max).then_some((prep, h, slot, t))
    });
    finish_closest(ray, t_max, bounded, planes, prims, tables)
}

/// Planes against the best bounded hit, then the full record for the winner. Inlined into both
/// callers: as a call it costs a small scene's render 7 % more instructions.
#[inline(always)]
fn finish_closest(
    ray: &Ray,
    t_max: f32,
    bounded: Option<(Prepared, ShapeHit, usize, f32)>,
    planes: &[(Plane, MaterialId, u32)],
    prims: &[PackedPrim],
    tables: &Tables,
) -> Option<SurfaceHit> {
    let mut best_plane: Option<(ShapeHit, usize)> = None;
    let mut best_key = bounded
        .as_ref()
        .map(|(_, _, slot, t)| (*t, prims[*slot].input));
    for (k, (p, _, input)) in planes.iter().enumerate() {
        let limit = best_key.map_or(t_max, |(t, _)| t.next_up());
        if let Some(h) = p.intersect(ray, limit)
            && best_key.is_none_or(|b| (h.t, *input) < b)
        {
            best_key = Some((h.t, *input));
            best_plane = Some((h, k));
        }
    }
    if let Some((h, k)) = best_plane {
        let (p, material, input) = &planes[k];
        let g = p.surface(ray, h);
        return Some(SurfaceHit {
            t: h.t,
            point: g.point,
            point_error: g.point_error,
            geom_normal: g.geom_normal,
            shading_normal: g.shading_normal,
            uv: g.uv,
            front_face: g.geom_normal.dot(ray.dir) < 0.0,
            prim: *input,
            sub: 0,
            material: *material,
            refine_fallback: false,
        });
    }
    let (prep, h, slot, t) = bounded?;
    let p = &prims[slot];
    let g = p.surface(tables, &prep.ray, h);
    Some(SurfaceHit {
        t,
        point: g.point,
        point_error: g.point_error,
        geom_normal: g.geom_normal,
        shading_normal: g.shading_normal,
        uv: g.uv,
        front_face: p.front_face(&prep.ray, &h, g.geom_normal),
        prim: p.input,
        sub: h.sub,
        material: p.material,
        refine_fallback: g.refine_fallback,
    })
}
