//! The reference the BVH is tested against: every primitive, in input order, against the same
//! prepared ray. No deduplication, no tree; the same tie order `(t, input, slot)`.

use super::best::Best;
use super::expand;
use super::frame::RayFrame;
use super::prim::{PackedPrim, Primitive, Tables};
use super::query::{closest_hit_with, planes_block, visit_planes};
use crate::shape::Plane;
use crate::{MaterialId, SurfaceHit};
use illum_math::Ray;
use std::ops::ControlFlow;

#[derive(Clone, Debug)]
pub struct BruteForce {
    prims: Vec<PackedPrim>,
    tables: Tables,
    planes: Vec<(Plane, MaterialId, u32)>,
    frame: RayFrame,
}

impl BruteForce {
    pub fn build(input: &[Primitive]) -> BruteForce {
        let ex = expand::expand(input, false);
        let raw: Vec<_> = ex.prims.iter().map(|p| p.bounds(&ex.tables)).collect();
        let frame = RayFrame::new(raw.iter().copied());
        BruteForce {
            prims: ex.prims,
            tables: ex.tables,
            planes: ex.planes,
            frame,
        }
    }

    /// Bounded primitives after expansion (grid triangles counted one by one).
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// The closest hit by testing every primitive in turn: an independent search (no tree, no
    /// deduplication) around the same preparation and record as [`super::Accel::closest_hit`].
    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let (prims, tables) = (&self.prims, &self.tables);
        closest_hit_with(
            &self.frame,
            ray,
            t_max,
            &self.planes,
            prims,
            tables,
            |prep| {
                let mut best = Best::new(prep.t_max);
                for (slot, p) in prims.iter().enumerate() {
                    if let Some(h) = p.intersect(tables, &prep.ray, best.limit()) {
                        best.offer(h, p.input, slot);
                    }
                }
                best.hit.map(|(h, _, slot)| (h, slot))
            },
        )
    }

    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if planes_block(&self.planes, ray, t_max) {
            return true;
        }
        let Some(prep) = self.frame.prepare(ray, t_max) else {
            return false;
        };
        self.prims.iter().any(|p| {
            p.intersect(&self.tables, &prep.ray, prep.t_max)
                .is_some_and(|h| prep.shift + h.t < t_max)
        })
    }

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
        for p in &self.prims {
            let n = p.crossings(&self.tables, &prep.ray, prep.t_max);
            if n > 0 && visit(p.material, n).is_break() {
                return false;
            }
        }
        true
    }
}
