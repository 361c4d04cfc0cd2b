use super::*;
use crate::plan::EffectPlan;
use crate::settings::{IntegratorKind, RenderSettings};
use crate::world::World;
use crate::{Camera, Projection};
use illum_geometry::{Plane, Primitive, Shape, Sphere};
use illum_shading::{Brdf, Light, Material, ReflectionModel};

fn sphere(center: Vec3A, radius: f32, material: u32) -> Primitive {
    Primitive {
        shape: Shape::Sphere(Sphere::new(center, radius).unwrap()),
        material,
    }
}

fn floor(material: u32) -> Primitive {
    Primitive {
        shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
        material,
    }
}

/// A white point light (Ld = Ls = 1) with no ambient term and the given falloff.
fn white_light(position: Vec3A, attenuation: [f32; 3]) -> Light {
    Light {
        kind: LightKind::Point { position },
        ambient: Rgb::ZERO,
        diffuse: Rgb::ONE,
        specular: Rgb::ONE,
        attenuation,
        cast_shadows: true,
    }
}

fn settings(integrator: IntegratorKind, max_depth: u32, model: ReflectionModel) -> RenderSettings {
    RenderSettings {
        width: 16,
        height: 16,
        integrator,
        model,
        max_depth,
        min_weight: 0.0,
        ..Default::default()
    }
}

fn camera(eye: Vec3A, at: Vec3A) -> Camera {
    Camera::new(
        eye,
        at,
        Vec3A::Y,
        Projection::Perspective { fov_y_deg: 50.0 },
    )
    .unwrap()
}

/// Path samples `0..spp` of every pixel of a 16×16 frame.
fn path_samples(w: &World, cam: &Camera, s: &RenderSettings, spp: u32) -> Vec<Vec<Rgb>> {
    let plan = EffectPlan::new(w, cam, s);
    let t = Tracer {
        world: w,
        settings: s,
        plan: &plan,
    };
    let mut stats = RenderStats::with_depth(s.max_depth);
    let mut out = Vec::new();
    for y in 0..s.height {
        for x in 0..s.width {
            let ray = cam
                .ray(x as f32 + 0.5, y as f32 + 0.5, s.width, s.height)
                .unwrap();
            let px = (0..spp)
                .map(|k| {
                    let mut stream = SampleStream::new(x, y, k, s.seed);
                    t.path_radiance(&ray, &mut stream, &mut stats)
                })
                .collect();
            out.push(px);
        }
    }
    assert_eq!(stats.nonfinite_samples, 0);
    out
}

fn mean_and_error(samples: &[Rgb]) -> (Rgb, Rgb) {
    let n = samples.len() as f32;
    let mean = samples.iter().copied().sum::<Rgb>() / n;
    let var = samples
        .iter()
        .map(|&x| (x - mean) * (x - mean))
        .sum::<Rgb>()
        / (n - 1.0);
    (mean, (var / n).max(Rgb::ZERO).powf(0.5))
}

/// A Lambertian sphere of kd = 0.5 under a white sky and no lights renders 0.5 in every
/// sample: cosine-weighted sampling makes each path's weight kd, and every bounce escapes a
/// convex object.
#[test]
fn white_furnace_is_exact_per_sample() {
    let m = Material::local(Rgb::ZERO, Rgb::splat(0.5), Rgb::ZERO, 1.0);
    let w = World::new(vec![sphere(Vec3A::ZERO, 1.0, 0)], vec![m], vec![], Rgb::ONE);
    let cam = camera(Vec3A::new(0.0, 0.0, 4.0), Vec3A::ZERO);
    let s = settings(IntegratorKind::Path, 5, ReflectionModel::Phong);
    let mut hits = 0;
    for px in path_samples(&w, &cam, &s, 4) {
        for c in px {
            assert!(
                (c - Rgb::splat(0.5)).abs().max_element() < 1e-6 || c == Rgb::ONE,
                "{c}"
            );
            hits += usize::from(c != Rgb::ONE);
        }
    }
    assert!(hits > 200, "the sphere fills part of the frame: {hits}");
}

/// Lambert + modified Phong with kd + ks = 1 reflects at most what arrives: under a white sky
/// no pixel's mean exceeds 1 by more than three standard errors.
#[test]
fn physical_sphere_never_exceeds_the_sky() {
    let mut m = Material::local(Rgb::ZERO, Rgb::splat(0.4), Rgb::splat(0.6), 8.0);
    m.brdf = Brdf::Physical;
    let w = World::new(vec![sphere(Vec3A::ZERO, 1.0, 0)], vec![m], vec![], Rgb::ONE);
    let cam = camera(Vec3A::new(0.0, 0.0, 4.0), Vec3A::ZERO);
    for model in [ReflectionModel::Phong, ReflectionModel::Blinn] {
        let s = settings(IntegratorKind::Path, 8, model);
        let mut all = Vec::new();
        for px in path_samples(&w, &cam, &s, 64) {
            let (mean, se) = mean_and_error(&px);
            assert!(
                mean.max_element() <= 1.0 + 3.0 * se.max_element() + 1e-6,
                "{model:?}: {mean} ± {se}"
            );
            if px.iter().any(|&c| c != Rgb::ONE) {
                all.extend(px);
            }
        }
        let (mean, _) = mean_and_error(&all);
        assert!(mean.x < 1.0 && mean.x > 0.7, "{model:?}: image mean {mean}");
    }
}

/// The lecture BRDF at max_depth = 0 with no ambient light is the local model: the same bits
/// for diffuse and specular materials, Phong and Blinn, point and directional lights, with
/// attenuation and shadows.
#[test]
fn first_bounce_of_the_lecture_brdf_is_the_local_model() {
    let floor_m = Material::local(
        Rgb::splat(0.3),
        Rgb::new(0.8, 0.6, 0.4),
        Rgb::splat(0.2),
        5.0,
    );
    let ball = Material::local(
        Rgb::splat(0.2),
        Rgb::new(0.2, 0.4, 0.9),
        Rgb::splat(0.7),
        40.0,
    );
    let lights = vec![
        Light {
            kind: LightKind::Point {
                position: Vec3A::new(2.0, 4.0, 3.0),
            },
            ambient: Rgb::ZERO,
            diffuse: Rgb::new(1.0, 0.9, 0.8),
            specular: Rgb::new(0.5, 0.5, 1.0),
            attenuation: [1.0, 0.1, 0.02],
            cast_shadows: true,
        },
        Light {
            kind: LightKind::Directional {
                direction: Vec3A::new(-0.3, -1.0, -0.2).normalize(),
            },
            ambient: Rgb::ZERO,
            diffuse: Rgb::splat(0.4),
            specular: Rgb::splat(0.6),
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows: true,
        },
    ];
    let w = World::new(
        vec![floor(0), sphere(Vec3A::new(0.0, 1.0, 0.0), 1.0, 1)],
        vec![floor_m, ball],
        lights,
        Rgb::ZERO,
    );
    let cam = camera(Vec3A::new(0.5, 2.5, 6.0), Vec3A::new(0.0, 0.8, 0.0));
    for model in [ReflectionModel::Phong, ReflectionModel::Blinn] {
        let local = settings(IntegratorKind::Local, 0, model);
        let plan = EffectPlan::new(&w, &cam, &local);
        let t = Tracer {
            world: &w,
            settings: &local,
            plan: &plan,
        };
        let mut stats = RenderStats::with_depth(0);
        let mut lit = 0;
        for y in 0..local.height {
            for x in 0..local.width {
                let ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5, 16, 16).unwrap();
                let mut deepest = 0;
                let mut stream = SampleStream::new(x, y, 0, 0);
                let want = t.radiance(&ray, 0, Rgb::ONE, &mut stream, &mut stats, &mut deepest);
                let got = t.path_radiance(&ray, &mut SampleStream::new(x, y, 0, 0), &mut stats);
                assert_eq!(got, want, "{model:?} pixel ({x}, {y})");
                lit += usize::from(want.max_element() > 0.0);
            }
        }
        assert!(lit > 150, "{model:?}: {lit} lit pixels");
    }
}

/// Camera inside a closed Lambertian sphere of radius R and reflectance ρ, a point light of
/// Ld = 1 with 1/d² falloff at its centre: every wall point receives ρ·Ld/R² directly and
/// ρ·Ld/R²/(1 − ρ) in all (each wall point sees the whole sphere). Russian roulette ends the
/// paths; the estimate stays within 1 % (and three standard errors).
#[test]
fn inside_a_closed_sphere_the_light_sums_to_the_geometric_series() {
    for (rho, samples) in [(0.5f32, 4000u32), (0.8, 30000)] {
        let m = Material::local(Rgb::ZERO, Rgb::splat(rho), Rgb::ZERO, 1.0);
        let light = white_light(Vec3A::ZERO, [0.0, 0.0, 1.0]);
        let w = World::new(
            vec![sphere(Vec3A::ZERO, 2.0, 0)],
            vec![m],
            vec![light],
            Rgb::ZERO,
        );
        let cam = camera(Vec3A::new(0.5, 0.2, 0.0), Vec3A::new(3.0, 0.0, 1.0));
        let s = settings(IntegratorKind::Path, 1000, ReflectionModel::Phong);
        let plan = EffectPlan::new(&w, &cam, &s);
        let t = Tracer {
            world: &w,
            settings: &s,
            plan: &plan,
        };
        let mut stats = RenderStats::with_depth(s.max_depth);
        let ray = cam.ray(5.5, 9.5, 16, 16).unwrap();
        let px: Vec<Rgb> = (0..samples)
            .map(|k| t.path_radiance(&ray, &mut SampleStream::new(3, 4, k, 9), &mut stats))
            .collect();
        let (mean, se) = mean_and_error(&px);
        let direct = rho / 4.0;
        let want = direct / (1.0 - rho);
        let err = (mean.x - want).abs();
        assert!(
            err < 0.01 * want && err < 3.0 * se.x,
            "ρ = {rho}: {mean} ± {se}, closed form {want}"
        );
        // At ρ = 0.5 a path passes 1/16 of the first roulette and half of each later one:
        // about 8 of 4000 reach depth 9 (none with probability e^-8).
        assert!(
            stats.deepest_level >= 9,
            "roulette lets some paths run long"
        );
        assert!(
            stats.deepest_level < 1000,
            "and ends every path before max_depth"
        );
    }
}

/// Shadow rays stop at glass: the floor under a clear sphere gets no direct light, where the
/// local model lets it through filtered by kt twice.
#[test]
fn transmissive_surfaces_block_shadow_rays() {
    let floor_m = Material::local(Rgb::ZERO, Rgb::splat(0.8), Rgb::ZERO, 1.0);
    let mut glass = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::ZERO, 1.0);
    glass.transmit = Rgb::ONE;
    let light = white_light(Vec3A::new(0.0, 4.0, 0.0), [1.0, 0.0, 0.0]);
    let w = World::new(
        vec![floor(0), sphere(Vec3A::new(0.0, 2.0, 0.0), 0.5, 1)],
        vec![floor_m, glass],
        vec![light],
        Rgb::ZERO,
    );
    let s = settings(IntegratorKind::Whitted, 0, ReflectionModel::Phong);
    let cam = camera(Vec3A::new(0.0, 5.0, 5.0), Vec3A::ZERO);
    let plan = EffectPlan::new(&w, &cam, &s);
    let t = Tracer {
        world: &w,
        settings: &s,
        plan: &plan,
    };
    let mut stats = RenderStats::with_depth(0);
    let down = |x: f32| Ray::new(Vec3A::new(x, 1.0, 0.0), -Vec3A::Y).unwrap();
    let mut deepest = 0;
    let mut stream = SampleStream::new(0, 0, 0, 0);
    let local = t.radiance(
        &down(0.0),
        0,
        Rgb::ONE,
        &mut stream,
        &mut stats,
        &mut deepest,
    );
    assert!(
        (local - Rgb::splat(0.8)).abs().max_element() < 1e-6,
        "local: {local}"
    );
    let mut stream = SampleStream::new(0, 0, 0, 0);
    assert_eq!(
        t.path_radiance(&down(0.0), &mut stream, &mut stats),
        Rgb::ZERO
    );
    let beside = t.path_radiance(&down(3.0), &mut stream, &mut stats);
    assert!(
        (beside - Rgb::splat(0.8 * 0.8)).abs().max_element() < 1e-6,
        "{beside}"
    );
}

/// A mirror (kd = ks = 0, kr < 1) under the sky shows the sky times kr: the delta branch
/// carries kr exactly. At max_depth = 0 too: the last vertex's sampled direction is its direct
/// light from the environment (as in Mitsuba at max_depth = 2), and a mirror's is the mirror
/// direction.
#[test]
fn mirror_bounce_is_the_delta_branch() {
    let mut mirror = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::ZERO, 1.0);
    mirror.reflect = Rgb::new(0.9, 0.5, 0.1);
    let w = World::new(
        vec![floor(0)],
        vec![mirror],
        vec![],
        Rgb::new(1.0, 2.0, 4.0),
    );
    let cam = camera(Vec3A::new(0.0, 2.0, 4.0), Vec3A::ZERO);
    let ray = Ray::new(
        Vec3A::new(0.0, 1.0, 1.0),
        Vec3A::new(0.0, -1.0, -1.0).normalize(),
    )
    .unwrap();
    for (depth, want) in [(0, Rgb::new(0.9, 1.0, 0.4)), (1, Rgb::new(0.9, 1.0, 0.4))] {
        let s = settings(IntegratorKind::Path, depth, ReflectionModel::Phong);
        let plan = EffectPlan::new(&w, &cam, &s);
        let t = Tracer {
            world: &w,
            settings: &s,
            plan: &plan,
        };
        let mut stats = RenderStats::with_depth(depth);
        let got = t.path_radiance(&ray, &mut SampleStream::new(0, 0, 0, 0), &mut stats);
        assert!(
            (got - want).abs().max_element() < 1e-6,
            "depth {depth}: {got}"
        );
    }
}

/// Samples `A..B` of every pixel are the numbers a full render uses: slices weighted by their
/// sample counts add up to the full render (within float rounding), and a slice is the same
/// bits however the frame is cut into threads.
#[test]
fn sample_slices_merge_to_the_full_render() {
    let m = Material::local(Rgb::ZERO, Rgb::new(0.7, 0.5, 0.3), Rgb::splat(0.2), 10.0);
    let light = white_light(Vec3A::new(1.0, 3.0, 2.0), [1.0, 0.0, 0.0]);
    let w = World::new(
        vec![floor(0), sphere(Vec3A::new(0.0, 1.0, 0.0), 1.0, 0)],
        vec![m],
        vec![light],
        Rgb::new(0.2, 0.3, 0.4),
    );
    let cam = camera(Vec3A::new(0.0, 2.0, 5.0), Vec3A::new(0.0, 0.8, 0.0));
    let full = RenderSettings {
        spp: 8,
        ..settings(IntegratorKind::Path, 4, ReflectionModel::Phong)
    };
    let render = |s: &RenderSettings| crate::frame::render(&w, &cam, s, Default::default());
    let whole = render(&full);
    let slices = [(0u32, 3u32), (3, 4), (4, 8)].map(|r| {
        render(&RenderSettings {
            sample_range: Some(r),
            ..full
        })
    });
    let mut worst = 0.0f32;
    for (i, want) in whole.film.pixels.iter().enumerate() {
        let got = slices
            .iter()
            .zip([3.0f32, 1.0, 4.0])
            .map(|(o, n)| o.film.pixels[i] * n)
            .sum::<Rgb>()
            / 8.0;
        worst = worst.max(((got - *want).abs() / want.max(Rgb::splat(1e-3))).max_element());
    }
    assert!(worst < 1e-5, "largest relative difference {worst}");
    assert_eq!(
        slices.iter().map(|o| o.stats.samples).sum::<u64>(),
        whole.stats.samples
    );
    assert!(whole.stats.rays.reflection > 0, "paths bounce");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let again = pool.install(|| render(&full));
        assert_eq!(again.film.pixels, whole.film.pixels, "{threads} threads");
    }
}
