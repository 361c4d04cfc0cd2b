//! Parametric surfaces `p(u, v)` — the lecture's third way to a normal, `n = ∂p/∂u × ∂p/∂v` —
//! intersected by *tessellate, then refine*:
//!
//! 1. The domain is cut into a grid of cells, each split into two triangles whose corners are
//!    the surface evaluated (in f64, rounded once to f32) at the grid vertices. Neighbouring cells
//!    share those vertices bit for bit, so the grid is watertight under the watertight triangle
//!    test. The triangles go into the scene BVH like any mesh ([`crate::Accel`]).
//! 2. A ray that hits a grid triangle seeds Newton's method on `S(u, v) − o − t·d = 0` in
//!    `(u, v, t)` (Martin, Cohen, Fish, Shirley, "Practical ray tracing of trimmed NURBS
//!    surfaces", JGT 5(1), 2000, seed Newton the same way, from a bounding structure over a
//!    refined grid), in f64, at most [`MAX_NEWTON_STEPS`] steps, until
//!    `|F|∞ ≤ ulp_f32(max|p|)/16`. The hit is the converged point; its normal is the normalised
//!    `∂p/∂u × ∂p/∂v` there.
//! 3. Fallbacks, each reported through `SurfaceHit::refine_fallback`:
//!    - Newton does not converge, leaves the domain, or lands more than a quarter cell outside
//!      its seed cell (the cell's BVH box covers only that much): the sphere falls back to its
//!      implicit root (`Sphere::roots`), tori and patches to the grid triangle's hit, with the
//!      normal from the implicit gradient (torus) or the interpolated grid normals (patch);
//!    - the refined normal is degenerate (sphere poles, collapsed patch edges such as the
//!      teapot's lid and bottom): the implicit gradient (sphere, torus) or the derivative a
//!      little inside the domain (patch).
//!
//! With `exact = false` the grid triangles with interpolated grid normals *are* the surface.
//!
//! The known limit of the method: a ray that passes between the grid's silhouette and the true
//! silhouette of a convex region hits nothing (the grid lies inside). Finer tessellation shrinks
//! that band quadratically.

mod bezier;
mod eval;
mod grid;
mod interval;
mod sphere;
mod surface;
pub mod teapot;
mod torus;

pub use bezier::{BezierPatch, NewellError, parse_newell, teapot, teapot_newell_text};
pub use sphere::ParametricSphere;
pub use surface::ParametricSurface;
pub use torus::Torus;

use eval::Eval;

use super::Triangle;
use crate::hit::{HitGeometry, ShapeHit};
use crate::transform::{Transform, TransformError};
use glam::DVec3;
use illum_math::float::gamma;
use illum_math::{Ray, Vec2, Vec3A};

/// Newton's step cap. Started from a grid hit, a regular point converges in 2–4 steps.
pub const MAX_NEWTON_STEPS: u32 = 10;

/// The `tessellation` of [`Parametric::with_defaults`] (16 × 16 cells per patch, 16 × 32 per
/// sphere, 32 × 16 per torus).
pub const DEFAULT_TESSELLATION: u32 = 16;

/// Largest accepted `tessellation` (keeps triangle ids within u32).
pub const MAX_TESSELLATION: u32 = 4096;

/// How far (in cells) a refined point may land outside its seed cell; the cell's BVH box is the
/// surface's bounds over the cell grown by this much, so every accepted refined point lies in it.
const CELL_DILATION: f64 = 0.25;

/// Result of one Newton solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonResult {
    pub s: f64,
    pub t: f64,
    pub tau: f64,
    /// Steps taken (each one evaluation and one 3×3 solve); never more than [`MAX_NEWTON_STEPS`].
    pub steps: u32,
    pub converged: bool,
}

/// A parametric surface with its tessellation settings and the derived tolerances.
#[derive(Clone, Debug, PartialEq)]
pub struct Parametric {
    surface: ParametricSurface,
    tessellation: u32,
    exact: bool,
    nu: u32,
    nv: u32,
    /// `max|p|∞` over the surface's bounds: the scale the tolerances are relative to.
    scale: f64,
    /// Newton's convergence threshold on `|F|∞`, world units.
    tol: f64,
    /// Twice the largest measured distance between the grid and the surface (at cell centres
    /// and edge midpoints): added to the error bound of grid-triangle fallback hits.
    band: f64,
    /// Largest diagonal of a cell's BVH box: a refined hit is within this distance (along the
    /// ray) of the grid hit that seeded it.
    reach: f32,
    bounds: (Vec3A, Vec3A),
}

#[inline]
fn ulp_f32(x: f64) -> f64 {
    let x = (x as f32).abs().max(f32::MIN_POSITIVE);
    f64::from(x.next_up() - x)
}

fn round_out(lo: DVec3, hi: DVec3) -> (Vec3A, Vec3A) {
    let lo32 = lo.as_vec3a();
    let hi32 = hi.as_vec3a();
    let down = |v: f32| v.next_down();
    let up = |v: f32| v.next_up();
    (
        Vec3A::new(down(lo32.x), down(lo32.y), down(lo32.z)),
        Vec3A::new(up(hi32.x), up(hi32.y), up(hi32.z)),
    )
}

impl Parametric {
    /// `None` when `tessellation` is outside `2..=MAX_TESSELLATION`.
    pub fn new(surface: ParametricSurface, tessellation: u32, exact: bool) -> Option<Parametric> {
        if !(2..=MAX_TESSELLATION).contains(&tessellation) {
            return None;
        }
        let (nu, nv) = surface.grid_dims(tessellation);
        let (lo, hi) = surface.bounds_over((0.0, 1.0), (0.0, 1.0));
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let scale = lo
            .abs()
            .max(hi.abs())
            .max_element()
            .max(f64::from(f32::MIN_POSITIVE));
        let tol = ulp_f32(scale) / 16.0;
        let mut p = Parametric {
            surface,
            tessellation,
            exact,
            nu,
            nv,
            scale,
            tol,
            band: 0.0,
            reach: 0.0,
            bounds: round_out(lo, hi),
        };
        let mut dev = 0.0f64;
        let mut reach = 0.0f32;
        for i in 0..nu {
            for j in 0..nv {
                let c = [
                    p.vertex(i, j),
                    p.vertex(i + 1, j),
                    p.vertex(i, j + 1),
                    p.vertex(i + 1, j + 1),
                ];
                let (s0, s1, t0, t1) = p.cell_rect(i * nv + j);
                let mid = |a: DVec3, b: DVec3| 0.5 * (a + b);
                let probes = [
                    (
                        0.5 * (s0 + s1),
                        0.5 * (t0 + t1),
                        0.25 * (c[0] + c[1] + c[2] + c[3]),
                    ),
                    (0.5 * (s0 + s1), t0, mid(c[0], c[1])),
                    (s0, 0.5 * (t0 + t1), mid(c[0], c[2])),
                ];
                for (s, t, chord) in probes {
                    dev = dev.max((p.surface.eval(s, t).p - chord).abs().max_element());
                }
                for half in 0..2 {
                    let sub = 2 * (i * nv + j) + half;
                    if let Some(tri) = p.cell_triangle(sub) {
                        let (lo, hi) = p.cell_bounds(sub, &tri);
                        reach = reach.max((hi - lo).length().next_up());
                    }
                }
            }
        }
        p.band = 2.0 * dev + 4.0 * tol;
        p.reach = reach;
        Some(p)
    }

    /// [`DEFAULT_TESSELLATION`], exact refinement on: the scene loader's defaults.
    pub fn with_defaults(surface: ParametricSurface) -> Option<Parametric> {
        Parametric::new(surface, DEFAULT_TESSELLATION, true)
    }

    pub fn surface(&self) -> &ParametricSurface {
        &self.surface
    }

    pub fn tessellation(&self) -> u32 {
        self.tessellation
    }

    /// `true`: grid hits are refined onto the true surface; `false`: the grid is the surface.
    pub fn exact(&self) -> bool {
        self.exact
    }

    /// Grid triangles (some may be degenerate and skipped): `2·nu·nv`.
    pub fn triangle_slots(&self) -> u32 {
        2 * self.nu * self.nv
    }

    /// Newton's convergence threshold, world units.
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// World bounds of the whole surface, rounded outward.
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        self.bounds
    }

    /// The same surface under an affine map (see [`ParametricSurface::transformed`] for what is allowed).
    pub fn transformed(&self, tr: &Transform) -> Result<Parametric, TransformError> {
        let surface = self.surface.transformed(tr)?;
        Parametric::new(surface, self.tessellation, self.exact).ok_or(TransformError::Degenerate)
    }

    /// Newton's method on `S(s, t) − o − τ·d = 0` from `(s, t, τ)`: `J·Δ = −F` with
    /// `J = [∂S/∂s, ∂S/∂t, −d]`, solved by Cramer's rule in f64.
    pub fn newton(&self, o: DVec3, d: DVec3, mut s: f64, mut t: f64, mut tau: f64) -> NewtonResult {
        let [per_s, per_t] = self.surface.periodic();
        let mut steps = 0;
        loop {
            let e = self.surface.eval(s, t);
            let f = e.p - o - tau * d;
            let done = |converged| NewtonResult {
                s,
                t,
                tau,
                steps,
                converged,
            };
            if !f.is_finite() {
                return done(false);
            }
            if f.abs().max_element() <= self.tol {
                return done(true);
            }
            if steps == MAX_NEWTON_STEPS {
                return done(false);
            }
            let m = -d;
            let pt_m = e.pt.cross(m);
            let det = e.ps.dot(pt_m);
            if !(det.abs() > 1e-14 * e.ps.length() * e.pt.length()) {
                return done(false);
            }
            let r = -f;
            s += r.dot(pt_m) / det;
            t += e.ps.dot(r.cross(m)) / det;
            tau += e.ps.dot(e.pt.cross(r)) / det;
            steps += 1;
            let out = |x: f64| !(-0.5..=1.5).contains(&x);
            if per_s {
                s = s.rem_euclid(1.0);
            } else if out(s) {
                return NewtonResult {
                    s,
                    t,
                    tau,
                    steps,
                    converged: false,
                };
            }
            if per_t {
                t = t.rem_euclid(1.0);
            } else if out(t) {
                return NewtonResult {
                    s,
                    t,
                    tau,
                    steps,
                    converged: false,
                };
            }
        }
    }

    /// Whether a converged `(s, t)` is inside the domain and within [`CELL_DILATION`] cells of
    /// cell `cell`; returns the parameters clamped onto the domain.
    fn accept_params(&self, cell: u32, s: f64, t: f64) -> Option<(f64, f64)> {
        let (s0, s1, t0, t1) = self.cell_rect(cell);
        let [per_s, per_t] = self.surface.periodic();
        let check = |x: f64, a: f64, b: f64, n: u32, periodic: bool| -> Option<f64> {
            let w = 1.0 / f64::from(n);
            if periodic {
                let c = 0.5 * (a + b);
                let dist = ((x - c + 0.5).rem_euclid(1.0) - 0.5).abs();
                (dist <= (0.5 + CELL_DILATION) * w).then_some(x)
            } else {
                let slack = 1e-12;
                let inside = x >= -slack
                    && x <= 1.0 + slack
                    && x >= a - CELL_DILATION * w
                    && x <= b + CELL_DILATION * w;
                inside.then(|| x.clamp(0.0, 1.0))
            }
        };
        Some((
            check(s, s0, s1, self.nu, per_s)?,
            check(t, t0, t1, self.nv, per_t)?,
        ))
    }

    /// Unit `∂p/∂s × ∂p/∂t` (same direction as `∂p/∂u × ∂p/∂v`), or a fallback and `true`
    /// when a tangent vanishes or the two are parallel: the implicit gradient if the surface has
    /// one, else the cross product a little inside the domain, else `+z`.
    fn normal_at(&self, s: f64, t: f64) -> (DVec3, bool) {
        let tiny = 1e-9 * self.scale;
        let regular = |e: &Eval| {
            let n = e.ps.cross(e.pt);
            let (a, b) = (e.ps.length(), e.pt.length());
            (a > tiny && b > tiny && n.length() > 1e-9 * a * b).then(|| n / n.length())
        };
        let e = self.surface.eval(s, t);
        if let Some(n) = regular(&e) {
            return (n, false);
        }
        if let Some(n) = self.surface.implicit_normal(e.p) {
            return (n, true);
        }
        let [per_s, per_t] = self.surface.periodic();
        for k in [1e-6, 1e-4, 1e-2] {
            let s2 = if per_s { s } else { s + k * (0.5 - s).signum() };
            let t2 = if per_t { t } else { t + k * (0.5 - t).signum() };
            if let Some(n) = regular(&self.surface.eval(s2, t2)) {
                return (n, true);
            }
        }
        (DVec3::Z, true)
    }

    /// Parameters of a point given by barycentrics `(b1, b2)` on triangle `sub`.
    fn params_at(&self, sub: u32, b1: f64, b2: f64) -> (f64, f64) {
        let q = self.corner_params(sub);
        let b0 = 1.0 - b1 - b2;
        (
            b0 * q[0].0 + b1 * q[1].0 + b2 * q[2].0,
            b0 * q[0].1 + b1 * q[1].1 + b2 * q[2].1,
        )
    }

    /// Interpolated grid normals at barycentrics `(b1, b2)` of triangle `sub`, faced to `geom`.
    fn interpolated_normal(&self, sub: u32, b1: f32, b2: f32, geom: Vec3A) -> Vec3A {
        let q = self.corner_params(sub);
        let n = q.map(|(s, t)| self.normal_at(s, t).0.as_vec3a());
        let b0 = 1.0 - b1 - b2;
        let ns = illum_math::vector::normalize_or(b0 * n[0] + b1 * n[1] + b2 * n[2], geom);
        if ns.dot(geom) < 0.0 { geom } else { ns }
    }

    /// The hit of `ray` with grid triangle `sub` (geometry `tri`), refined onto the surface when
    /// `exact`; `0 < t < t_max`.
    #[inline]
    pub fn intersect_cell(
        &self,
        sub: u32,
        tri: &Triangle,
        ray: &Ray,
        t_max: f32,
    ) -> Option<ShapeHit> {
        if !self.exact {
            let h = tri.intersect(ray, t_max)?;
            return Some(ShapeHit { sub, ..h });
        }
        // The refined point lies in the cell's box, as does the grid hit: along the ray they are
        // at most `reach` apart, so a grid hit beyond t_max + reach cannot refine below t_max.
        let h = tri.intersect(ray, t_max + self.reach)?;
        let (s, t) = self.params_at(sub, f64::from(h.uv.x), f64::from(h.uv.y));
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let n = self.newton(o, d, s, t, f64::from(h.t));
        if n.converged
            && let Some((s, t)) = self.accept_params(sub / 2, n.s, n.t)
        {
            let t32 = n.tau as f32;
            // A root at or behind the origin (a spawned ray's own surface) is a miss, not a
            // fallback: falling back to the grid there would re-hit the surface just left.
            let valid = n.tau > 4.0 * self.tol && t32 > 0.0 && t32 < t_max;
            return valid.then_some(ShapeHit {
                t: t32,
                uv: Vec2::new(s as f32, t as f32),
                sub,
                fallback: false,
            });
        }
        self.fallback_hit(sub, tri, h, ray, t_max)
    }

    #[cold]
    fn fallback_hit(
        &self,
        sub: u32,
        tri: &Triangle,
        h: ShapeHit,
        ray: &Ray,
        t_max: f32,
    ) -> Option<ShapeHit> {
        match &self.surface {
            ParametricSurface::Sphere(x) => {
                let sphere = super::Sphere {
                    center: x.center,
                    radius: x.radius,
                };
                let (t0, t1) = sphere.roots(ray)?;
                let near = |t: f32| t > 0.0 && t < t_max && (t - h.t).abs() <= self.reach;
                let t = match (near(t0), near(t1)) {
                    (true, true) => {
                        if (t0 - h.t).abs() <= (t1 - h.t).abs() {
                            t0
                        } else {
                            t1
                        }
                    }
                    (true, false) => t0,
                    (false, true) => t1,
                    (false, false) => return None,
                };
                Some(ShapeHit {
                    t,
                    uv: Vec2::ZERO,
                    sub,
                    fallback: true,
                })
            }
            ParametricSurface::Torus(_) | ParametricSurface::Bezier(_) => {
                // The grid hit, unless the ray starts within the grid–surface band of this
                // triangle (then the grid would be hit by a ray leaving the true surface).
                let clear = h.t * ray.dir.dot(tri.geometric_normal()).abs() > self.band as f32;
                (h.t < t_max && clear).then_some(ShapeHit {
                    sub,
                    fallback: true,
                    ..h
                })
            }
        }
    }

    /// Full geometry for a hit returned by [`Parametric::intersect_cell`] on the same ray.
    pub fn cell_surface(&self, ray: &Ray, hit: ShapeHit) -> HitGeometry {
        let sub = hit.sub;
        if !self.exact || (hit.fallback && !matches!(self.surface, ParametricSurface::Sphere(_))) {
            return self.grid_surface(hit);
        }
        if hit.fallback {
            let ParametricSurface::Sphere(x) = &self.surface else {
                unreachable!("only the sphere falls back analytically")
            };
            let sphere = super::Sphere {
                center: x.center,
                radius: x.radius,
            };
            let mut g = sphere.surface(ray, hit);
            let n = g.geom_normal;
            // Lecture parameters of the point: u = asin z (latitude), v = atan2(x, y).
            let s = f64::from(n.z.clamp(-1.0, 1.0)).asin() / std::f64::consts::PI + 0.5;
            let t = (f64::from(n.x).atan2(f64::from(n.y)) / std::f64::consts::TAU).rem_euclid(1.0);
            g.uv = Vec2::new(s as f32, t as f32);
            g.refine_fallback = true;
            return g;
        }
        // Re-solve from the stored (f32) solution: one step restores full f64 accuracy.
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let n = self.newton(
            o,
            d,
            f64::from(hit.uv.x),
            f64::from(hit.uv.y),
            f64::from(hit.t),
        );
        let (s, t) = if n.converged {
            self.accept_params(sub / 2, n.s, n.t)
                .unwrap_or((f64::from(hit.uv.x), f64::from(hit.uv.y)))
        } else {
            (f64::from(hit.uv.x), f64::from(hit.uv.y))
        };
        let p64 = self.surface.eval(s, t).p;
        let point = p64.as_vec3a();
        // Rounding of the point to f32, Newton's residual, and γ₂|p| for the spawn offset's own
        // arithmetic, doubled: spawned rays must start beyond the true surface
        // (docs/robustness.md case 1).
        let rounding = (point.as_dvec3() - p64).abs() + DVec3::splat(self.tol + self.scale * 1e-15);
        let point_error = 2.0 * (rounding.as_vec3a() + gamma(2) * point.abs());
        let (nrm, degenerate) = self.normal_at(s, t);
        let nrm = illum_math::vector::normalize_or(nrm.as_vec3a(), Vec3A::Z);
        HitGeometry {
            point,
            point_error,
            geom_normal: nrm,
            shading_normal: nrm,
            uv: Vec2::new(s as f32, t as f32),
            refine_fallback: degenerate,
        }
    }

    /// The grid triangle as the surface: barycentric point, triangle normal as the geometric
    /// normal, interpolated grid normals (or the torus's implicit gradient) for shading.
    fn grid_surface(&self, hit: ShapeHit) -> HitGeometry {
        let tri = self
            .cell_triangle(hit.sub)
            .expect("a hit grid triangle is non-degenerate");
        let mut g = tri.surface(hit);
        let (b1, b2) = (hit.uv.x, hit.uv.y);
        let (s, t) = self.params_at(hit.sub, f64::from(b1), f64::from(b2));
        g.uv = Vec2::new(s as f32, t as f32);
        g.shading_normal = match (&self.surface, hit.fallback) {
            (ParametricSurface::Torus(_), true) => {
                let n = self
                    .surface
                    .implicit_normal(g.point.as_dvec3())
                    .map_or(g.geom_normal, |n| n.as_vec3a());
                if n.dot(g.geom_normal) < 0.0 {
                    g.geom_normal
                } else {
                    n
                }
            }
            _ => self.interpolated_normal(hit.sub, b1, b2, g.geom_normal),
        };
        if hit.fallback {
            // The reported point is on the grid, up to `band` from the true surface.
            g.point_error += Vec3A::splat(self.band as f32);
            g.refine_fallback = true;
        }
        g
    }

    /// Closest hit over the whole grid (`O(cells)`: the reference path of [`crate::Shape`];
    /// the accelerator tests one grid triangle at a time). Ties go to the lower triangle id.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let mut best: Option<ShapeHit> = None;
        let mut t_best = t_max;
        for sub in 0..self.triangle_slots() {
            if let Some(tri) = self.cell_triangle(sub)
                && let Some(h) = self.intersect_cell(sub, &tri, ray, t_best)
            {
                t_best = h.t;
                best = Some(h);
            }
        }
        best
    }

    /// Grid triangles whose (refined) hit lies on the segment.
    pub fn crossings(&self, ray: &Ray, t_max: f32) -> u32 {
        (0..self.triangle_slots())
            .filter(|&sub| {
                self.cell_triangle(sub)
                    .is_some_and(|tri| self.intersect_cell(sub, &tri, ray, t_max).is_some())
            })
            .count() as u32
    }

    /// Evaluates the surface in f64 at normalised parameters (for tests and tools).
    pub fn point_at(&self, s: f64, t: f64) -> DVec3 {
        self.surface.eval(s, t).p
    }

    /// Unit normal at normalised parameters and whether it needed a fallback.
    pub fn normal_at_params(&self, s: f64, t: f64) -> (DVec3, bool) {
        self.normal_at(s, t)
    }
}

#[cfg(test)]
mod tests;
