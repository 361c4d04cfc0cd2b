//! The tessellation grid of a parametric surface: vertices shared bit for bit between
//! neighbouring cells, the two triangles of each cell and their conservative bounds.

use super::{CELL_DILATION, Parametric, round_out};
use crate::shape::Triangle;
use glam::DVec3;
use illum_math::Vec3A;

impl Parametric {
    /// Grid vertex `(i, j)` rounded once to f32 (shared by all cells that touch it).
    #[inline]
    pub(super) fn vertex(&self, i: u32, j: u32) -> DVec3 {
        let (i, j) = (
            if self.surface.periodic()[0] {
                i % self.nu
            } else {
                i
            },
            if self.surface.periodic()[1] {
                j % self.nv
            } else {
                j
            },
        );
        self.surface
            .grid_point(i, j, self.nu, self.nv)
            .as_vec3a()
            .as_dvec3()
    }

    /// `(s0, s1, t0, t1)` of a cell.
    pub(super) fn cell_rect(&self, cell: u32) -> (f64, f64, f64, f64) {
        let (i, j) = (cell / self.nv, cell % self.nv);
        let (nu, nv) = (f64::from(self.nu), f64::from(self.nv));
        (
            f64::from(i) / nu,
            f64::from(i + 1) / nu,
            f64::from(j) / nv,
            f64::from(j + 1) / nv,
        )
    }

    /// Parameters of triangle `sub`'s corners, in the triangle's vertex order. Triangle 0 of a
    /// cell is `(00, 10, 11)`, triangle 1 is `(00, 11, 01)`: both wind like `∂p/∂u × ∂p/∂v`.
    pub(super) fn corner_params(&self, sub: u32) -> [(f64, f64); 3] {
        let (s0, s1, t0, t1) = self.cell_rect(sub / 2);
        if sub.is_multiple_of(2) {
            [(s0, t0), (s1, t0), (s1, t1)]
        } else {
            [(s0, t0), (s1, t1), (s0, t1)]
        }
    }

    pub(super) fn corner_indices(&self, sub: u32) -> [(u32, u32); 3] {
        let cell = sub / 2;
        let (i, j) = (cell / self.nv, cell % self.nv);
        if sub.is_multiple_of(2) {
            [(i, j), (i + 1, j), (i + 1, j + 1)]
        } else {
            [(i, j), (i + 1, j + 1), (i, j + 1)]
        }
    }

    /// Grid triangle `sub` (`0..triangle_slots()`), `None` when it has zero area (pole fans,
    /// collapsed patch edges).
    pub fn cell_triangle(&self, sub: u32) -> Option<Triangle> {
        let v = self
            .corner_indices(sub)
            .map(|(i, j)| self.vertex(i, j).as_vec3a());
        Triangle::new(v[0], v[1], v[2])
    }

    /// Conservative bounds of everything a hit on triangle `sub` can return: the triangle, and
    /// for exact surfaces the surface over the cell grown by [`CELL_DILATION`] cells.
    pub fn cell_bounds(&self, sub: u32, tri: &Triangle) -> (Vec3A, Vec3A) {
        let (tlo, thi) = tri.bounds();
        if !self.exact {
            return (tlo, thi);
        }
        let (s0, s1, t0, t1) = self.cell_rect(sub / 2);
        let ds = CELL_DILATION / f64::from(self.nu);
        let dt = CELL_DILATION / f64::from(self.nv);
        let [per_s, per_t] = self.surface.periodic();
        let grow = |a: f64, b: f64, d: f64, periodic: bool| {
            if periodic {
                (a - d, b + d)
            } else {
                ((a - d).max(0.0), (b + d).min(1.0))
            }
        };
        let (lo, hi) = self
            .surface
            .bounds_over(grow(s0, s1, ds, per_s), grow(t0, t1, dt, per_t));
        let (slo, shi) = round_out(lo, hi);
        (slo.min(tlo), shi.max(thi))
    }
}
