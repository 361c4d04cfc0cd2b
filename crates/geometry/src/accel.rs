//! The accelerator: the one place that answers "what does this ray hit?" for a whole scene.
//!
//! Bounded primitives (spheres, triangles) and unbounded ones (planes) are kept apart: planes
//! are tested in a short list beside the bounded set. Queries:
//! - [`Accel::closest_hit`]: the nearest surface with `0 < t < t_max`;
//! - [`Accel::occluded`]: any surface on the segment (the shadow query; stops at the first);
//! - [`Accel::visit_crossings`]: every surface on the segment with its crossing count, for
//!   shadows through transmissive materials.

use crate::shape::Shape;
use crate::{MaterialId, SurfaceHit};
use illum_math::Ray;
use std::ops::ControlFlow;

/// A shape with its material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub material: MaterialId,
}

/// The scene's geometry, ready for queries. Immutable once built, so it is shared by all render
/// threads without locks.
#[derive(Clone, Debug, Default)]
pub struct Accel {
    /// Bounded primitives, in input order.
    bounded: Vec<Primitive>,
    /// Input index of each bounded primitive.
    bounded_ids: Vec<u32>,
    /// Unbounded primitives (planes), with their input indices.
    unbounded: Vec<(Primitive, u32)>,
}

impl Accel {
    /// Builds the accelerator over `prims`; [`SurfaceHit::prim`] indexes into this slice.
    pub fn build(prims: &[Primitive]) -> Accel {
        let mut accel = Accel::default();
        for (i, p) in prims.iter().enumerate() {
            let id = i as u32;
            if p.shape.bounds().is_some() {
                accel.bounded.push(*p);
                accel.bounded_ids.push(id);
            } else {
                accel.unbounded.push((*p, id));
            }
        }
        accel
    }

    /// Number of primitives, bounded and unbounded.
    pub fn len(&self) -> usize {
        self.bounded.len() + self.unbounded.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `used[m]` is true when some primitive carries material `m` (of `material_count`).
    pub fn used_materials(&self, material_count: usize) -> Vec<bool> {
        let mut used = vec![false; material_count];
        let all = self
            .unbounded
            .iter()
            .map(|(p, _)| p)
            .chain(self.bounded.iter());
        for p in all {
            if let Some(u) = used.get_mut(p.material as usize) {
                *u = true;
            }
        }
        used
    }

    /// The nearest hit with `0 < t < t_max`.
    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let mut best: Option<(crate::shape::ShapeHit, &Primitive, u32)> = None;
        let mut t_best = t_max;
        for (p, &id) in self.bounded.iter().zip(&self.bounded_ids) {
            if let Some(h) = p.shape.intersect(ray, t_best) {
                t_best = h.t;
                best = Some((h, p, id));
            }
        }
        for (p, id) in &self.unbounded {
            if let Some(h) = p.shape.intersect(ray, t_best) {
                t_best = h.t;
                best = Some((h, p, *id));
            }
        }
        let (h, p, id) = best?;
        let g = p.shape.surface(ray, h);
        Some(SurfaceHit {
            t: h.t,
            point: g.point,
            point_error: g.point_error,
            geom_normal: g.geom_normal,
            shading_normal: g.shading_normal,
            uv: g.uv,
            front_face: g.front_face,
            prim: id,
            material: p.material,
        })
    }

    /// True when any surface lies on the segment `0 < t < t_max`.
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.unbounded
            .iter()
            .any(|(p, _)| p.shape.intersect(ray, t_max).is_some())
            || self
                .bounded
                .iter()
                .any(|p| p.shape.intersect(ray, t_max).is_some())
    }

    /// Calls `visit(material, crossings)` for every primitive the segment `0 < t < t_max`
    /// crosses (in no particular order); stops as soon as `visit` breaks. Returns `true` when
    /// the walk completed.
    pub fn visit_crossings(
        &self,
        ray: &Ray,
        t_max: f32,
        mut visit: impl FnMut(MaterialId, u32) -> ControlFlow<()>,
    ) -> bool {
        let all = self
            .unbounded
            .iter()
            .map(|(p, _)| p)
            .chain(self.bounded.iter());
        for p in all {
            let n = p.shape.crossings(ray, t_max);
            if n > 0 && visit(p.material, n).is_break() {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{Plane, Sphere};
    use illum_math::Vec3A;

    fn scene() -> Vec<Primitive> {
        vec![
            Primitive {
                shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
                material: 0,
            },
            Primitive {
                shape: Shape::Sphere(Sphere::new(Vec3A::new(0.0, 1.0, 0.0), 1.0).unwrap()),
                material: 1,
            },
        ]
    }

    #[test]
    fn closest_hit_picks_the_nearest_and_reports_input_index() {
        let accel = Accel::build(&scene());
        let down = Ray::new(Vec3A::new(0.0, 5.0, 0.0), -Vec3A::Y).unwrap();
        let hit = accel.closest_hit(&down, f32::INFINITY).unwrap();
        assert_eq!((hit.prim, hit.material), (1, 1));
        assert!((hit.t - 3.0).abs() < 1e-6);
        let beside = Ray::new(Vec3A::new(3.0, 5.0, 0.0), -Vec3A::Y).unwrap();
        let hit = accel.closest_hit(&beside, f32::INFINITY).unwrap();
        assert_eq!((hit.prim, hit.t), (0, 5.0));
        assert!(accel.closest_hit(&beside, 4.0).is_none(), "t_max honoured");
    }

    #[test]
    fn occlusion_and_crossings() {
        let accel = Accel::build(&scene());
        let r = Ray::new(Vec3A::new(0.0, 5.0, 0.0), -Vec3A::Y).unwrap();
        assert!(accel.occluded(&r, 10.0));
        assert!(!accel.occluded(&r, 2.5));
        let mut seen = Vec::new();
        accel.visit_crossings(&r, 10.0, |m, n| {
            seen.push((m, n));
            ControlFlow::Continue(())
        });
        seen.sort();
        assert_eq!(seen, vec![(0, 1), (1, 2)], "plane once, sphere twice");
    }
}
