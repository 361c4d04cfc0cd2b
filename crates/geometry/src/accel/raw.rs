//! A raw obvhs traversal of the accelerator's own tree, for `benches/bvh.rs` only.

use super::types::{Accel, Tree};
use illum_math::{Ray, Vec3A};
use obvhs::ray::RayHit;

/// **For benchmarks only**: the raw obvhs traversal of an [`Accel`]'s own tree, to measure how
/// close the project's query path comes to obvhs's ceiling on the same rays (`benches/bvh.rs`).
///
/// "Raw" means: obvhs's own ray (`obvhs::ray::Ray::new`, its `1/d` clamp included), the same
/// CWBVH (or BVH2) the queries use, and a closure that only runs a triangle test on a
/// contiguous array in leaf order — obvhs's `Triangle::intersect` (Möller–Trumbore, the
/// closure obvhs's own benchmarks use) or illum's watertight test ([`RawTraversal::closest_watertight`]).
/// No scene-box clip, no ray frame, no tie ordering, no hit record, no planes. Only triangle
/// primitives are kept (spheres and cells are skipped), so it is meaningful for meshes.
/// Not a query API: it ignores every guard listed in the module doc.
pub struct RawTraversal<'a> {
    tree: &'a Tree,
    mt: Vec<obvhs::triangle::Triangle>,
    wt: Vec<crate::shape::Triangle>,
}

impl Accel {
    /// See [`RawTraversal`] (benchmarks only).
    pub fn raw_traversal(&self) -> RawTraversal<'_> {
        let wt: Vec<crate::shape::Triangle> = self
            .prims
            .iter()
            .map(|p| {
                // A triangle no ray can hit: spheres are not part of the raw measurement.
                p.triangle().unwrap_or(crate::shape::Triangle {
                    p0: Vec3A::splat(f32::NAN),
                    p1: Vec3A::splat(f32::NAN),
                    p2: Vec3A::splat(f32::NAN),
                })
            })
            .collect();
        let mt = wt
            .iter()
            .map(|t| obvhs::triangle::Triangle {
                v0: t.p0,
                v1: t.p1,
                v2: t.p2,
            })
            .collect();
        RawTraversal {
            tree: &self.tree,
            mt,
            wt,
        }
    }
}

impl RawTraversal<'_> {
    /// Closest `t` (∞ on a miss) of obvhs's traversal with obvhs's Möller–Trumbore closure.
    #[inline]
    pub fn closest(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> f32 {
        let tris = &self.mt;
        self.traverse(origin, dir, t_max, |r, id| tris[id].intersect(r))
    }

    /// As [`RawTraversal::closest`] with illum's watertight triangle test in the closure.
    #[inline]
    pub fn closest_watertight(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> f32 {
        let tris = &self.wt;
        self.traverse(origin, dir, t_max, |r, id| {
            let ir = Ray {
                origin: r.origin,
                dir: r.direction,
            };
            tris[id]
                .intersect(&ir, r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
    }

    /// obvhs's closest-hit traversal of the tree with the leaf test `f`.
    #[inline]
    fn traverse(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        t_max: f32,
        f: impl Fn(&obvhs::ray::Ray, usize) -> f32,
    ) -> f32 {
        let mut ray = obvhs::ray::Ray::new(origin, dir, 0.0, t_max);
        let mut rh = RayHit::none();
        match self.tree {
            Tree::Empty => {}
            Tree::Linear => {
                for id in 0..self.wt.len() {
                    ray.tmax = ray.tmax.min(f(&ray, id));
                }
                rh.t = if ray.tmax < t_max {
                    ray.tmax
                } else {
                    f32::INFINITY
                };
            }
            Tree::Wide(b) => {
                b.ray_traverse(ray, &mut rh, &f);
            }
            Tree::Binary(b) => {
                b.ray_traverse(ray, &mut rh, &f);
            }
        }
        rh.t
    }

    /// True when obvhs's any-hit traversal (Möller–Trumbore closure) finds a blocker in
    /// `[0, t_max]`.
    #[inline]
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> bool {
        let ray = obvhs::ray::Ray::new(origin, dir, 0.0, t_max);
        let tris = &self.mt;
        let f = |r: &obvhs::ray::Ray, id: usize| tris[id].intersect(r);
        match self.tree {
            Tree::Empty => false,
            Tree::Linear => (0..tris.len()).any(|id| f(&ray, id) < t_max),
            Tree::Wide(b) => !b.ray_traverse_miss(ray, f),
            Tree::Binary(b) => !b.ray_traverse_miss(ray, f),
        }
    }
}
