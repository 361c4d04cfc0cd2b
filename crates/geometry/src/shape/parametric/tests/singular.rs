//! Hard cases 24 and 25 of docs/robustness.md: Newton on torus and patch silhouettes, and the
//! normals at a sphere's poles and the teapot's collapsed patch edges.

use crate::shape::Shape;
use crate::shape::parametric::{Parametric, ParametricSphere, ParametricSurface, Torus};
use crate::test_support::{SplitMix, Stream, d64};
use crate::{Accel, Primitive};
use glam::DVec3;
use illum_math::{Ray, Vec3A};
use std::sync::Arc;

/// Signed distance (f64) from `p` to the torus's tube: `√((ρ − R)² + z²) − r` in its frame.
fn torus_distance(t: &Torus, p: DVec3) -> f64 {
    let q = t.to_local(p);
    let rho = (q.x * q.x + q.y * q.y).sqrt();
    ((rho - f64::from(t.major_radius)).powi(2) + q.z * q.z).sqrt() - f64::from(t.minor_radius)
}

#[test]
fn case_24_newton_on_torus_and_patch_silhouettes() {
    use crate::shape::parametric::MAX_NEWTON_STEPS;
    let torus = Torus::new(
        Vec3A::new(0.5, -0.25, 1.0),
        Vec3A::new(0.3, 1.0, 0.2),
        2.0,
        0.6,
    )
    .unwrap();
    let patch = crate::shape::parametric::teapot()[6];
    let surfaces = [
        (
            Parametric::new(ParametricSurface::Torus(torus), TESS, true).unwrap(),
            true,
        ),
        (
            Parametric::new(ParametricSurface::Bezier(Arc::new(patch)), 8, true).unwrap(),
            false,
        ),
    ];
    // Grid–surface band of the torus: twice the sagitta of a 2π/TESS arc of the outer equator
    // (a cell's diagonal midpoint lies deeper than its edges' midpoints).
    const TESS: u32 = 24;
    let grid_band = 2.0 * 2.6 * (1.0 - (std::f64::consts::PI / f64::from(TESS)).cos());
    let mut rng = SplitMix(24);
    for (p, is_torus) in &surfaces {
        let mut deepest_band_miss = 0f64;
        let accel = Accel::build(&[Primitive {
            shape: Shape::Parametric(p.clone()),
            material: 0,
        }]);
        let (lo, hi) = p.bounds();
        let (centre, extent) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
        let scale = lo.abs().max(hi.abs()).max_element();
        let ulp = f64::from(scale) * f64::from(f32::EPSILON);
        let (mut hits, mut fallbacks, mut flips, mut banded, mut max_steps) = (0, 0, 0, 0, 0);
        let mut max_residual = 0f64;
        for k in 0..3000 {
            // Silhouette-tangent rays: aim at a random surface point, then shift the ray
            // sideways by up to 1 % of the extent so that it grazes the outline.
            let (s, t) = (f64::from(rng.f32()), f64::from(rng.f32()));
            let target = p.point_at(s, t).as_vec3a();
            let o = centre + rng.unit() * (3.0 * extent);
            let shift = rng.unit() * (0.01 * extent * (k % 4) as f32);
            let Some(ray) = Ray::new(o + shift, target - o) else {
                continue;
            };
            let h = accel.closest_hit(&ray, f32::INFINITY);
            if *is_torus {
                // f64 reference: the minimum signed tube distance along the ray (dense march).
                let (o64, d64_) = (d64(ray.origin), d64(ray.dir));
                let span = 8.0 * f64::from(extent);
                let min = (0..8000)
                    .map(|i| torus_distance(&torus, o64 + d64_ * (span * f64::from(i) / 8000.0)))
                    .fold(f64::INFINITY, f64::min);
                match (min < 0.0, h.is_some()) {
                    // A miss of a ray that dips less than the grid's sagitta into the tube is
                    // the documented limit of tessellate-then-refine (parametric/mod.rs): the
                    // grid lies inside the convex tube.
                    (true, false) if -min <= grid_band => {
                        banded += 1;
                        deepest_band_miss = deepest_band_miss.max(-min);
                    }
                    // A hit of a ray that clears the tube by less than 2e-3: tangency.
                    (false, true) if min <= 2e-3 => banded += 1,
                    (a, b) if a != b => {
                        flips += 1;
                        if flips < 4 {
                            eprintln!("flip: min {min:e} hit {h:?} ray {ray:?}");
                        }
                    }
                    _ => {}
                }
            }
            let Some(h) = h else { continue };
            hits += 1;
            assert!(
                h.t.is_finite() && h.point.is_finite() && h.geom_normal.is_finite(),
                "case 24: no NaN in a hit: {h:?}"
            );
            assert!(
                (0.0..=1.0).contains(&h.uv.x) && (0.0..=1.0).contains(&h.uv.y),
                "case 24: a hit has (u, v) in the domain: {:?}",
                h.uv
            );
            if h.refine_fallback {
                fallbacks += 1;
                continue;
            }
            let on_line = (d64(ray.origin) + d64(ray.dir) * f64::from(h.t) - d64(h.point)).length();
            let on_surface = if *is_torus {
                torus_distance(&torus, d64(h.point)).abs()
            } else {
                (p.point_at(f64::from(h.uv.x), f64::from(h.uv.y)) - d64(h.point)).length()
            };
            let residual = on_line.max(on_surface);
            max_residual = max_residual.max(residual / ulp);
            assert!(
                residual <= 64.0 * ulp,
                "case 24: residual |S(u,v) − o − t·d| ≤ 64 ulp(max|p|), got {:.1} ulp at {h:?}",
                residual / ulp
            );
            // Newton from perturbed and boundary start guesses: the cap is never exceeded and a
            // converged solve is finite.
            let (u, v) = (f64::from(h.uv.x), f64::from(h.uv.y));
            for (s0, t0) in [
                (u + 0.03, v - 0.03),
                (u - 0.05, v + 0.02),
                (0.0, v),
                (u, 1.0),
                (0.0, 0.0),
            ] {
                let n = p.newton(d64(ray.origin), d64(ray.dir), s0, t0, f64::from(h.t));
                max_steps = max_steps.max(n.steps);
                assert!(
                    n.steps <= MAX_NEWTON_STEPS,
                    "case 24: Newton's iteration cap {MAX_NEWTON_STEPS} exceeded: {n:?}"
                );
                assert!(
                    !n.converged || (n.s.is_finite() && n.t.is_finite() && n.tau.is_finite()),
                    "case 24: a converged Newton solve is finite: {n:?}"
                );
            }
        }
        eprintln!(
            "case 24 {}: {hits} hits, {fallbacks} fallbacks, {flips} hit/miss flips vs f64 ({banded} in the tangency band), max residual {max_residual:.1} ulp, max {max_steps} Newton steps; deepest grid-band miss {deepest_band_miss:.2e} (band {grid_band:.2e})",
            if *is_torus { "torus" } else { "teapot patch" }
        );
        assert!(hits > 500, "case 24: enough hits");
        assert_eq!(
            flips, 0,
            "case 24: hit/miss matches f64 outside the tangency band and the grid's silhouette band"
        );
    }
}

#[test]
fn case_25_poles_and_collapsed_edges() {
    let (c, r) = (Vec3A::new(-1.0, 0.5, 2.0), 1.5f32);
    let sphere = Parametric::new(
        ParametricSurface::Sphere(ParametricSphere::new(c, r).unwrap()),
        16,
        true,
    )
    .unwrap();
    let accel = Accel::build(&[Primitive {
        shape: Shape::Parametric(sphere),
        material: 0,
    }]);
    let unit = |n: Vec3A| n.is_finite() && (n.length() - 1.0).abs() < 1e-6;
    // Exactly at the poles and within 1e-3 of them.
    let mut rng = SplitMix(25);
    let mut worst = 0f64;
    for k in 0..2000 {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let jitter = if k < 2 {
            Vec3A::ZERO
        } else {
            Vec3A::new(rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3), 0.0)
        };
        let ray = Ray::new(c + jitter + Vec3A::Z * (5.0 * side), -Vec3A::Z * side).unwrap();
        let h = accel
            .closest_hit(&ray, f32::INFINITY)
            .expect("case 25: a ray down the axis hits the pole");
        let expect = (d64(h.point) - d64(c)) / f64::from(r);
        let err = (d64(h.geom_normal) - expect.normalize()).length();
        worst = worst.max(err);
        assert!(
            unit(h.geom_normal) && unit(h.shading_normal) && err <= 1e-6,
            "case 25: pole normal finite, unit, = (p − c)/r within 1e-6: {h:?}, error {err:e}"
        );
    }
    eprintln!("case 25: sphere poles, max |n − (p − c)/r| = {worst:e}");
    // The teapot's collapsed edges: the lid knob's top and the bottom's centre are patch edges
    // collapsed to a point on the z axis.
    let teapot: Vec<Primitive> = crate::shape::parametric::teapot()
        .into_iter()
        .map(|b| Primitive {
            shape: Shape::Parametric(
                Parametric::new(ParametricSurface::Bezier(Arc::new(b)), 8, true).unwrap(),
            ),
            material: 0,
        })
        .collect();
    let accel = Accel::build(&teapot);
    // Newell's data orients the lid and bottom patches inward (∂p/∂u × ∂p/∂v is −z at the lid's
    // top, +z at the bottom, at every regular point nearby too); the collapsed point must carry
    // the same normal as its neighbourhood, along the axis.
    for (o, d) in [
        (Vec3A::new(0.0, 0.0, 10.0), -Vec3A::Z),
        (Vec3A::new(0.0, 0.0, -10.0), Vec3A::Z),
    ] {
        let near = accel
            .closest_hit(
                &Ray::new(o + Vec3A::new(1e-3, 5e-4, 0.0), d).unwrap(),
                f32::INFINITY,
            )
            .expect("case 25: a ray beside the teapot's axis hits it");
        for k in 0..200 {
            let jitter = if k == 0 {
                Vec3A::ZERO
            } else {
                Vec3A::new(rng.range(-1e-4, 1e-4), rng.range(-1e-4, 1e-4), 0.0)
            };
            let ray = Ray::new(o + jitter, d).unwrap();
            let h = accel
                .closest_hit(&ray, f32::INFINITY)
                .expect("case 25: a ray along the teapot's axis hits it");
            assert!(
                unit(h.geom_normal) && unit(h.shading_normal) && h.point.is_finite(),
                "case 25: at a collapsed patch edge the normal is finite and unit: {h:?}"
            );
            assert!(
                h.geom_normal.z.abs() > 1.0 - 1e-4 && h.geom_normal.dot(near.geom_normal) > 0.999,
                "case 25: the collapsed edge's normal lies along the axis, continuous with its neighbourhood ({}): {h:?}",
                near.geom_normal
            );
        }
    }
}
