//! The queries: closest hit, occlusion and transmissive crossings, each through the layout the
//! build chose (a row of primitives, the CWBVH, or the BVH2), with one tie order `(t, input,
//! slot)` so that every traversal order returns what [`super::BruteForce`] returns.

use super::best::Best;
use super::frame::{Prepared, RayFrame};
use super::prim::{PackedPrim, Tables};
use super::types::{Accel, Tree};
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

/// Planes against the best bounded hit, then the full record for the winner.
#[inline]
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
