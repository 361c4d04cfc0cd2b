//! Criteria of the parametric surfaces: hits on the true surface (torus quartic, patch
//! `S(u, v)`), analytic normals (sphere gradient, finite at the poles), Newton's cap, no NaN on
//! tangent, hole and axis rays (docs/robustness.md cases 24–25), and no self-hits of rays
//! spawned from refined points (case 1). Cases 24–25 themselves, on silhouettes and singular
//! points, are in `singular.rs`.

mod singular;

use super::*;
use crate::test_support::{Rng, Stream};
use crate::{Accel, Primitive, Shape, SurfaceHit};
use illum_math::spawn::spawn_ray;
use std::sync::Arc;

fn prim(surface: ParametricSurface, n: u32, exact: bool) -> Primitive {
    Primitive {
        shape: Shape::Parametric(Parametric::new(surface, n, exact).unwrap()),
        material: 0,
    }
}

fn teapot_prims(n: u32, exact: bool) -> Vec<Primitive> {
    teapot()
        .into_iter()
        .map(|p| prim(ParametricSurface::Bezier(Arc::new(p)), n, exact))
        .collect()
}

fn finite_hit(h: &SurfaceHit) -> bool {
    let unit = |n: Vec3A| n.is_finite() && (n.length() - 1.0).abs() < 1e-5;
    h.t.is_finite()
        && h.point.is_finite()
        && h.point_error.is_finite()
        && h.uv.is_finite()
        && unit(h.geom_normal)
        && unit(h.shading_normal)
}

/// Rays from random points around `center` (distance `d0..d1`) aimed at random points within
/// `spread` of it.
fn rays_at(center: Vec3A, spread: f32, d0: f32, d1: f32, count: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed);
    (0..count)
        .filter_map(|_| {
            let target = center + rng.unit() * rng.range(0.0, spread);
            let o = center + rng.unit() * rng.range(d0, d1);
            Ray::new(o, target - o)
        })
        .collect()
}

/// The refined hits of `rays` (each with its ray; every hit checked finite) and the number of
/// hits that fell back instead of refining.
fn refined_hits(accel: &Accel, rays: Vec<Ray>) -> (Vec<(Ray, SurfaceHit)>, usize) {
    let mut fallbacks = 0;
    let refined = rays
        .into_iter()
        .filter_map(|ray| {
            let h = accel.closest_hit(&ray, f32::INFINITY)?;
            assert!(finite_hit(&h), "finite hit {h:?}");
            fallbacks += usize::from(h.refine_fallback);
            (!h.refine_fallback).then_some((ray, h))
        })
        .collect();
    (refined, fallbacks)
}

fn torus() -> Torus {
    Torus::new(
        Vec3A::new(1.0, 2.0, -3.0),
        Vec3A::new(0.2, 1.0, -0.4),
        2.0,
        0.5,
    )
    .unwrap()
}

#[test]
fn torus_hits_satisfy_the_implicit_quartic() {
    let t = torus();
    let accel = Accel::build(&[prim(ParametricSurface::Torus(t), 12, true)]);
    let scale = Parametric::new(ParametricSurface::Torus(t), 12, true)
        .unwrap()
        .scale;
    let (refined, fallbacks) = refined_hits(&accel, rays_at(t.center, 2.5, 4.0, 10.0, 4000, 1));
    let (hits, mut worst) = (refined.len(), 0.0f64);
    for (ray, h) in &refined {
        // Algebraic distance |f|/|∇f| to the torus in its local frame, in f64 from the f32 point.
        let q = t.to_local(h.point.as_dvec3());
        let (big, small) = (f64::from(t.major_radius), f64::from(t.minor_radius));
        let k = q.length_squared() + big * big - small * small;
        let grad = 4.0 * k * q - 8.0 * big * big * DVec3::new(q.x, q.y, 0.0);
        let dist = t.implicit(q).abs() / grad.length();
        worst = worst.max(dist);
        let on_ray = (ray.at(h.t) - h.point).abs().max_element();
        assert!(
            on_ray <= 1e-5 * scale as f32,
            "hit point is on the ray: off by {on_ray}"
        );
    }
    let ulp = ulp_f32(scale);
    eprintln!(
        "torus: {hits} refined hits, {fallbacks} fallbacks, worst |f|/|∇f| = {worst:e} ({:.2} ulp)",
        worst / ulp
    );
    assert!(hits > 1500, "enough torus hits: {hits}");
    assert!(
        worst <= 2.0 * ulp,
        "refined torus hits within 2 f32 ulps of the quartic: {worst:e} vs ulp {ulp:e}"
    );
    assert!(
        fallbacks * 100 <= hits,
        "fallbacks are rare: {fallbacks}/{hits}"
    );
}

#[test]
fn teapot_hits_lie_on_their_patch() {
    let prims = teapot_prims(8, true);
    let patches = teapot();
    let accel = Accel::build(&prims);
    let max_p = patches
        .iter()
        .flat_map(|p| p.points)
        .map(|p| p.abs().max_element())
        .fold(0.0, f32::max) as f64;
    let rays = rays_at(Vec3A::new(0.0, 0.0, 1.5), 2.0, 5.0, 12.0, 4000, 2);
    let (refined, fallbacks) = refined_hits(&accel, rays);
    let (hits, mut worst) = (refined.len(), 0.0f64);
    for (_, h) in &refined {
        let s = patches[h.prim as usize]
            .eval(f64::from(h.uv.x), f64::from(h.uv.y))
            .p;
        worst = worst.max((s - h.point.as_dvec3()).abs().max_element() / max_p);
    }
    eprintln!(
        "teapot: {hits} refined hits, {fallbacks} fallbacks, worst |S(u,v) − hit|/max|p| = {worst:e}"
    );
    assert!(hits > 1500, "enough teapot hits: {hits}");
    assert!(worst <= 1e-5, "|S(u,v) − hit| / max|p| = {worst:e} > 1e-5");
    assert!(
        fallbacks * 50 <= hits,
        "fallbacks are rare: {fallbacks}/{hits}"
    );
}

#[test]
fn parametric_sphere_normals_are_the_gradient_and_finite_at_the_poles() {
    let (c, r) = (Vec3A::new(-1.0, 0.5, 2.0), 1.5);
    let s = ParametricSphere::new(c, r).unwrap();
    let accel = Accel::build(&[prim(ParametricSurface::Sphere(s), 16, true)]);
    let mut checked = 0;
    for ray in rays_at(c, r, 4.0, 9.0, 3000, 3) {
        let Some(h) = accel.closest_hit(&ray, f32::INFINITY) else {
            continue;
        };
        assert!(finite_hit(&h), "finite hit {h:?}");
        let gradient = (h.point - c) / r;
        if gradient.z.abs() < 0.999 {
            checked += 1;
            let err = (h.geom_normal - gradient).length();
            assert!(
                err <= 1e-5,
                "∂p/∂u × ∂p/∂v normal {} vs (p − c)/r {gradient}: {err:e}",
                h.geom_normal
            );
        }
    }
    assert!(checked > 1500, "enough hits away from the poles: {checked}");
    // Exactly at the poles, ∂p/∂v = 0: the fallback must still give ±z.
    for (o, dir, want) in [
        (c + Vec3A::Z * 5.0, -Vec3A::Z, Vec3A::Z),
        (c - Vec3A::Z * 5.0, Vec3A::Z, -Vec3A::Z),
    ] {
        let ray = Ray::new(o, dir).unwrap();
        let h = accel
            .closest_hit(&ray, f32::INFINITY)
            .expect("a ray down the z axis hits the pole");
        assert!(finite_hit(&h), "finite, unit normals at the pole: {h:?}");
        assert!(
            (h.geom_normal - want).length() < 1e-5,
            "pole normal {} = {want}",
            h.geom_normal
        );
        assert!((h.t - 3.5).abs() < 1e-5, "pole at t = 3.5, got {}", h.t);
    }
    // The analytic form itself: n(u, v) ∝ r·cos u·(p − c), zero at the poles.
    let p = Parametric::new(ParametricSurface::Sphere(s), 16, true).unwrap();
    for (sp, tp) in [(0.3, 0.1), (0.7, 0.8), (0.5, 0.25)] {
        let e = p.surface.eval(sp, tp);
        let (u, _) = ParametricSphere::angles(sp, tp);
        let expect = (e.p - c.as_dvec3()) * f64::from(r) * u.cos();
        let cross = e.ps.cross(e.pt) / (std::f64::consts::PI * std::f64::consts::TAU);
        assert!(
            (cross - expect).length() < 1e-12,
            "∂p/∂u × ∂p/∂v = r cos u (p − c)"
        );
    }
    let (n, fell_back) = p.normal_at_params(0.0, 0.3);
    assert!(
        fell_back && (n - DVec3::NEG_Z).length() < 1e-12,
        "south pole normal via the gradient: {n}"
    );
}

#[test]
fn newton_never_exceeds_its_cap_and_converges_on_regular_hits() {
    let t = torus();
    let surfaces = [
        Parametric::new(ParametricSurface::Torus(t), 8, true).unwrap(),
        Parametric::new(ParametricSurface::Bezier(Arc::new(teapot()[6])), 6, true).unwrap(),
        Parametric::new(
            ParametricSurface::Sphere(ParametricSphere::new(Vec3A::ZERO, 1.0).unwrap()),
            8,
            true,
        )
        .unwrap(),
    ];
    for p in &surfaces {
        let (lo, hi) = p.bounds();
        let centre = 0.5 * (lo + hi);
        let (mut seeds, mut converged, mut max_steps, mut regular) = (0, 0, 0, 0);
        for ray in rays_at(centre, 0.5 * (hi - lo).length(), 6.0, 12.0, 600, 4) {
            for sub in 0..p.triangle_slots() {
                let Some(tri) = p.cell_triangle(sub) else {
                    continue;
                };
                let Some(h) = tri.intersect(&ray, f32::INFINITY) else {
                    continue;
                };
                let (s, tt) = p.params_at(sub, f64::from(h.uv.x), f64::from(h.uv.y));
                let n = p.newton(
                    ray.origin.as_dvec3(),
                    ray.dir.as_dvec3(),
                    s,
                    tt,
                    f64::from(h.t),
                );
                seeds += 1;
                max_steps = max_steps.max(n.steps);
                assert!(
                    n.s.is_finite() || !n.converged,
                    "no NaN parameters in a converged solve"
                );
                // Away from grazing incidence and singular points Newton must converge.
                let cos = ray.dir.dot(tri.geometric_normal()).abs();
                let e = p.surface.eval(s, tt);
                if cos > 0.3 && e.ps.cross(e.pt).length() > 1e-3 * e.ps.length() * e.pt.length() {
                    regular += 1;
                    converged += u32::from(n.converged);
                }
            }
        }
        eprintln!(
            "newton: {seeds} seeds, {converged}/{regular} regular converged, max {max_steps} steps"
        );
        assert!(
            max_steps <= MAX_NEWTON_STEPS,
            "cap {MAX_NEWTON_STEPS} exceeded: {max_steps}"
        );
        assert!(regular > 200, "enough regular seeds: {regular}");
        assert!(
            converged * 1000 >= regular * 995,
            "regular seeds converge: {converged}/{regular}"
        );
    }
}

#[test]
fn tangent_hole_and_axis_rays_give_no_nan() {
    let t = torus();
    let sphere = ParametricSphere::new(Vec3A::new(10.0, 0.0, 0.0), 1.0).unwrap();
    let mut prims = vec![
        prim(ParametricSurface::Torus(t), 12, true),
        prim(ParametricSurface::Sphere(sphere), 12, true),
    ];
    prims.extend(teapot_prims(6, true).into_iter().map(|mut p| {
        if let Shape::Parametric(q) = &p.shape {
            p.shape = Shape::Parametric(
                q.transformed(&crate::Transform::translation(Vec3A::new(0.0, 0.0, -20.0)))
                    .unwrap(),
            );
        }
        p
    }));
    let accel = Accel::build(&prims);
    let (e1, e2, a) = t.frame();
    let (e1, e2, a) = (e1.as_vec3a(), e2.as_vec3a(), a.as_vec3a());
    let (big, small) = (t.major_radius, t.minor_radius);
    let mut rays = Vec::new();
    // Along the axis, through the hole: a ring torus has nothing there.
    rays.push((Ray::new(t.center + a * 5.0, -a).unwrap(), false));
    rays.push((Ray::new(t.center - a * 5.0, a).unwrap(), false));
    for k in 0..64 {
        let phi = k as f32 / 64.0 * std::f32::consts::TAU;
        let radial = e1 * phi.cos() + e2 * phi.sin();
        let along = e2 * phi.cos() - e1 * phi.sin();
        // Through the hole, parallel to the axis, at radii inside R − r.
        rays.push((
            Ray::new(t.center + radial * (big - small) * 0.9 + a * 4.0, -a).unwrap(),
            false,
        ));
        // Tangent to the outer equator and to the tube's top circle; grazing at the sphere.
        for f in [0.999f32, 1.0, 1.001] {
            rays.push((
                Ray::new(t.center + radial * (big + small) * f - along * 6.0, along).unwrap(),
                true,
            ));
            rays.push((
                Ray::new(t.center + radial * big + a * small * f - along * 6.0, along).unwrap(),
                true,
            ));
            rays.push((
                Ray::new(
                    sphere.center + Vec3A::new(0.0, f, 0.0) + radial * 0.0 - Vec3A::X * 5.0,
                    Vec3A::X,
                )
                .unwrap(),
                true,
            ));
        }
        // Teapot silhouettes: rays in the plane z = const grazing the body at radius 2.
        rays.push((
            Ray::new(Vec3A::new(2.0 * phi.cos(), -6.0, -20.0 + 1.35), Vec3A::Y).unwrap(),
            true,
        ));
    }
    let mut hits = 0;
    for (ray, may_hit) in &rays {
        if let Some(h) = accel.closest_hit(ray, f32::INFINITY) {
            assert!(
                *may_hit,
                "ray {ray:?} through the hole or along the axis hit {h:?}"
            );
            assert!(
                finite_hit(&h),
                "tangent ray {ray:?} gave a non-finite hit {h:?}"
            );
            hits += 1;
        }
        let _ = accel.occluded(ray, f32::INFINITY);
    }
    assert!(hits > 50, "the tangent set includes hits: {hits}");
}

#[test]
fn grid_mode_is_the_tessellation() {
    let t = torus();
    let exact = Accel::build(&[prim(ParametricSurface::Torus(t), 6, true)]);
    let grid = Accel::build(&[prim(ParametricSurface::Torus(t), 6, false)]);
    let (mut d_exact, mut d_grid, mut n) = (0.0f64, 0.0f64, 0);
    for ray in rays_at(t.center, 2.5, 4.0, 10.0, 1500, 5) {
        let (Some(a), Some(b)) = (
            exact.closest_hit(&ray, f32::INFINITY),
            grid.closest_hit(&ray, f32::INFINITY),
        ) else {
            continue;
        };
        assert!(
            !b.refine_fallback && finite_hit(&b),
            "grid hits are plain: {b:?}"
        );
        if a.refine_fallback {
            continue;
        }
        assert!(
            b.shading_normal.dot(b.geom_normal) >= 0.0,
            "interpolated normal on the triangle's side"
        );
        // Algebraic distance |f|/|∇f| in the torus's frame.
        let dist = |p: Vec3A| {
            let q = t.to_local(p.as_dvec3());
            let (big, small) = (f64::from(t.major_radius), f64::from(t.minor_radius));
            let k = q.length_squared() + big * big - small * small;
            t.implicit(q).abs()
                / (4.0 * k * q - 8.0 * big * big * DVec3::new(q.x, q.y, 0.0)).length()
        };
        d_exact += dist(a.point);
        d_grid += dist(b.point);
        n += 1;
    }
    assert!(n > 500, "enough common hits: {n}");
    eprintln!(
        "mean distance to the torus: refined {:e}, grid {:e}",
        d_exact / n as f64,
        d_grid / n as f64
    );
    assert!(
        d_exact * 1e3 < d_grid,
        "refined points are on the torus, grid points are not: {d_exact:e} vs {d_grid:e}"
    );
}

#[test]
fn rays_spawned_from_refined_hits_do_not_rehit_their_surface() {
    let s = ParametricSphere::new(Vec3A::new(0.5, -0.25, 1.0), 1.0).unwrap();
    let t = torus();
    for (name, prims, centre, convex) in [
        (
            "sphere",
            vec![prim(ParametricSurface::Sphere(s), 12, true)],
            s.center,
            true,
        ),
        (
            "torus",
            vec![prim(ParametricSurface::Torus(t), 12, true)],
            t.center,
            false,
        ),
        (
            "teapot",
            teapot_prims(8, true),
            Vec3A::new(0.0, 0.0, 1.5),
            false,
        ),
    ] {
        let accel = Accel::build(&prims);
        let mut rng = Rng::new(6);
        let (mut spawned, mut self_hits) = (0, 0);
        for ray in rays_at(centre, 2.0, 5.0, 10.0, 1500, 7) {
            let Some(h) = accel.closest_hit(&ray, f32::INFINITY) else {
                continue;
            };
            for _ in 0..8 {
                let dir = rng.unit();
                let Some(r2) = spawn_ray(h.point, h.point_error, h.geom_normal, dir) else {
                    continue;
                };
                spawned += 1;
                let outward = dir.dot(h.geom_normal) > 0.0;
                if let Some(h2) = accel.closest_hit(&r2, f32::INFINITY) {
                    // A hit within 1e-3 of the origin on the same surface is the surface just left.
                    let same_place = h2.prim == h.prim && h2.t < 1e-3;
                    let impossible = convex && outward;
                    if same_place || impossible {
                        self_hits += 1;
                    }
                }
            }
        }
        assert!(spawned > 3000, "{name}: enough spawned rays: {spawned}");
        assert_eq!(
            self_hits, 0,
            "{name}: {self_hits} of {spawned} spawned rays re-hit their own surface"
        );
    }
}

#[test]
fn transforms_map_patches_spheres_and_tori() {
    use crate::{Transform, TransformError};
    let patch = teapot()[2];
    let m = illum_math::Mat3A::from_cols(
        Vec3A::new(2.0, 0.3, 0.0),
        Vec3A::new(0.0, 1.0, 0.5),
        Vec3A::new(0.1, 0.0, -1.5),
    );
    let tr = Transform::new(m, Vec3A::new(1.0, -2.0, 3.0)).unwrap();
    let p = Parametric::new(ParametricSurface::Bezier(Arc::new(patch)), 4, true).unwrap();
    let q = p.transformed(&tr).unwrap();
    assert!(tr.determinant() < 0.0, "this map mirrors");
    for (u, v) in [(0.2, 0.3), (0.9, 0.1)] {
        // Mirroring transposes the grid: q(v, u) = T(p(u, v)).
        let want = tr.point(p.point_at(u, v).as_vec3a()).as_dvec3();
        let got = q.point_at(v, u);
        assert!(
            (want - got).length() < 1e-5,
            "affine invariance of Bézier patches: {want} vs {got}"
        );
        // The normal keeps its side: compare with M⁻ᵀ n.
        let n = tr.normal(p.normal_at_params(u, v).0.as_vec3a());
        assert!(
            n.dot(q.normal_at_params(v, u).0.as_vec3a()) > 0.0,
            "mirrored patch normal keeps its side"
        );
    }
    let sphere = Parametric::new(
        ParametricSurface::Sphere(ParametricSphere::new(Vec3A::ZERO, 1.0).unwrap()),
        8,
        true,
    )
    .unwrap();
    assert_eq!(
        sphere.transformed(&tr),
        Err(TransformError::NotSimilarity),
        "an ellipsoid is not a sphere"
    );
    let sim = Transform::new(
        illum_math::Mat3A::from_rotation_z(0.4) * 2.0,
        Vec3A::new(0.0, 5.0, 0.0),
    )
    .unwrap();
    let ParametricSurface::Sphere(moved) = sphere.transformed(&sim).unwrap().surface().clone()
    else {
        unreachable!()
    };
    assert!(
        (moved.radius - 2.0).abs() < 1e-5
            && (moved.center - Vec3A::new(0.0, 5.0, 0.0)).length() < 1e-6
    );
    let tor = Parametric::new(ParametricSurface::Torus(torus()), 8, true)
        .unwrap()
        .transformed(&sim)
        .unwrap();
    let ParametricSurface::Torus(tt) = tor.surface() else {
        unreachable!()
    };
    assert!((tt.major_radius - 4.0).abs() < 1e-5 && (tt.minor_radius - 1.0).abs() < 1e-5);
    assert!(
        (tt.axis - sim.vector(torus().axis).normalize()).length() < 1e-6,
        "axis rotated"
    );
}
