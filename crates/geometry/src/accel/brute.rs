//! The reference the BVH is tested against: every primitive, in input order, against the same
//! prepared ray. No deduplication, no tree; the same tie order `(t, input, slot)`.

use super::frame::RayFrame;
use super::prim::{self, Prim, Tables};
use super::{Best, Primitive, finish_closest};
use crate::shape::Plane;
use crate::{MaterialId, SurfaceHit};
use illum_math::Ray;
use std::ops::ControlFlow;

#[derive(Clone, Debug)]
pub struct BruteForce {
    prims: Vec<Prim>,
    tables: Tables,
    planes: Vec<(Plane, MaterialId, u32)>,
    frame: RayFrame,
}

impl BruteForce {
    pub fn build(input: &[Primitive]) -> BruteForce {
        let ex = prim::expand(input, false);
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

    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let bounded = self.frame.prepare(ray, t_max).and_then(|prep| {
            let mut best = Best::new(prep.t_max);
            for (slot, p) in self.prims.iter().enumerate() {
                if let Some(h) = p.intersect(&self.tables, &prep.ray, best.limit()) {
                    best.offer(h, p.input, slot);
                }
            }
            let (h, _, slot) = best.hit?;
            let t = prep.shift + h.t;
            (t < t_max).then_some((prep, h, slot, t))
        });
        finish_closest(ray, t_max, bounded, &self.planes, |slot| {
            (&self.prims[slot], &self.tables)
        })
    }

    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if self
            .planes
            .iter()
            .any(|(p, _, _)| p.intersect(ray, t_max).is_some())
        {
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
        for (p, m, _) in &self.planes {
            if p.intersect(ray, t_max).is_some() && visit(*m, 1).is_break() {
                return false;
            }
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
