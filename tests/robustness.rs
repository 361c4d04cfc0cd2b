//! The hard cases of docs/robustness.md that need the whole renderer or a scene file: each
//! renders and asserts its pass criterion in the assertion message. The cases of single shapes,
//! meshes, the accelerator and the vector maths are unit tests beside their code (the table in
//! docs/robustness.md names each case's test).

use illum_geometry::{Accel, Plane, Primitive, Shape};
use illum_math::Vec3A;
use illum_render::{Camera, IntegratorKind, Projection, RenderSettings, World, render};
use illum_shading::{Light, LightKind, Material, ReflectionModel};

const SCALES: [f32; 4] = [1.0, 1e2, 1e4, 1e6];

#[test]
fn case_02_grazing_light_render_is_bit_identical_to_unshadowed() {
    for scale in SCALES {
        let base = Vec3A::new(scale, 0.0, -scale);
        let plane = Plane::from_normal_offset(Vec3A::Y, 0.0).unwrap();
        let prims = [Primitive {
            shape: Shape::Plane(plane),
            material: 0,
        }];
        let dir_to_light = Vec3A::new(85f32.to_radians().sin(), 85f32.to_radians().cos(), 0.0);
        let light = |cast_shadows| Light {
            kind: LightKind::Directional {
                direction: -dir_to_light,
            },
            ambient: Vec3A::ZERO,
            diffuse: Vec3A::ONE,
            specular: Vec3A::ONE,
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows,
        };
        let world = |cast| World {
            accel: Accel::build(&prims),
            primitives: prims.to_vec(),
            materials: vec![Material::local(
                Vec3A::ZERO,
                Vec3A::splat(0.8),
                Vec3A::splat(0.2),
                4.0,
            )],
            lights: vec![light(cast)],
            background: Vec3A::ZERO,
            textures: Default::default(),
        };
        let eye = base + Vec3A::new(0.0, 3.0 + scale * 1e-3, 4.0);
        let cam = Camera::new(
            eye,
            base,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 60.0 },
        )
        .unwrap();
        let s = RenderSettings {
            width: 48,
            height: 32,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Phong,
            max_depth: 0,
            spp: 1,
            min_weight: 0.0,
            seed: 0,
            window: None,
            ..Default::default()
        };
        let shadowed = render(&world(true), &cam, &s, Default::default());
        let unshadowed = render(&world(false), &cam, &s, Default::default());
        assert!(shadowed.stats.rays.shadow > 500, "shadow rays were traced");
        let lit = shadowed.film.pixels.iter().filter(|p| p.x > 0.0).count();
        assert!(lit > 500, "the plane fills the image at |p| = {scale:e}");
        assert!(
            shadowed.film.pixels == unshadowed.film.pixels,
            "case 2 (|p| = {scale:e}): image with plane self-shadowing must equal the image without it, bit for bit"
        );
    }
}

#[test]
fn case_21_parallel_mirrors_sum_to_the_depth_cap() {
    for rho in [0.9f32, 1.0] {
        for depth in [0u32, 1, 3, 5, 8] {
            // Two mirrors z = ±1 facing each other; each has ambient ka·La = L and reflect ρ.
            let mut m = Material::local(Vec3A::splat(0.25), Vec3A::ZERO, Vec3A::ZERO, 1.0);
            m.reflect = Vec3A::splat(rho);
            let prims = [
                Primitive {
                    shape: Shape::Plane(Plane::from_equation(0.0, 0.0, 1.0, 1.0).unwrap()),
                    material: 0,
                },
                Primitive {
                    shape: Shape::Plane(Plane::from_equation(0.0, 0.0, 1.0, -1.0).unwrap()),
                    material: 0,
                },
            ];
            let light = Light {
                kind: LightKind::Directional {
                    direction: -Vec3A::Y,
                },
                ambient: Vec3A::splat(0.5),
                diffuse: Vec3A::ZERO,
                specular: Vec3A::ZERO,
                attenuation: [1.0, 0.0, 0.0],
                cast_shadows: false,
            };
            let world = World {
                accel: Accel::build(&prims),
                primitives: prims.to_vec(),
                materials: vec![m],
                lights: vec![light],
                background: Vec3A::ZERO,
                textures: Default::default(),
            };
            let cam = Camera::new(
                Vec3A::ZERO,
                -Vec3A::Z,
                Vec3A::Y,
                Projection::Orthographic { view_height: 1.0 },
            )
            .unwrap();
            let s = RenderSettings {
                width: 4,
                height: 4,
                integrator: IntegratorKind::Whitted,
                model: ReflectionModel::Phong,
                max_depth: depth,
                spp: 1,
                min_weight: 0.0,
                seed: 0,
                window: None,
                ..Default::default()
            };
            let out = render(&world, &cam, &s, Default::default());
            let l = 0.125f64; // ka·La
            let want: f64 = (0..=depth).map(|k| f64::from(rho).powi(k as i32) * l).sum();
            for p in &out.film.pixels {
                let rel = (f64::from(p.x) - want).abs() / want;
                assert!(
                    rel <= 1e-5,
                    "case 21 (ρ = {rho}, D = {depth}): pixel {} vs Σ ρ^k·L = {want} (rel {rel:e} > 1e-5)",
                    p.x
                );
            }
            let rays = out.stats.rays.camera + out.stats.rays.reflection;
            assert!(
                rays <= 16 * u64::from(depth + 1),
                "case 21: at most D+1 rays per pixel, got {rays} for 16 pixels"
            );
            assert_eq!(
                out.stats.deepest_level, depth,
                "case 21: stops at the depth cap"
            );
        }
    }
}

#[test]
fn case_23_light_on_a_surface_or_at_the_shading_point() {
    for (pos, att) in [
        (Vec3A::new(0.0, 0.0, 0.0), [0.0f32, 0.0, 1.0]),
        (Vec3A::new(0.3, 0.0, -0.2), [1.0, 0.0, 0.0]),
        (Vec3A::new(0.0, 1e-30, 0.0), [0.0, 0.0, 1.0]),
        (Vec3A::new(0.0, 1e-30, 0.0), [0.0, 1.0, 0.0]),
    ] {
        let prims = [Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
            material: 0,
        }];
        let light = Light {
            kind: LightKind::Point { position: pos },
            ambient: Vec3A::splat(0.1),
            diffuse: Vec3A::ONE,
            specular: Vec3A::ONE,
            attenuation: att,
            cast_shadows: true,
        };
        let world = World {
            accel: Accel::build(&prims),
            primitives: prims.to_vec(),
            materials: vec![Material::local(
                Vec3A::splat(0.5),
                Vec3A::splat(0.5),
                Vec3A::splat(0.5),
                8.0,
            )],
            lights: vec![light],
            background: Vec3A::ZERO,
            textures: Default::default(),
        };
        let cam = Camera::new(
            Vec3A::new(0.0, 2.0, 0.0),
            Vec3A::ZERO,
            Vec3A::Z,
            Projection::Orthographic { view_height: 2.0 },
        )
        .unwrap();
        let s = RenderSettings {
            width: 33,
            height: 33,
            integrator: IntegratorKind::Local,
            model: ReflectionModel::Blinn,
            max_depth: 0,
            spp: 1,
            min_weight: 0.0,
            seed: 0,
            window: None,
            ..Default::default()
        };
        let out = render(&world, &cam, &s, Default::default());
        assert_eq!(
            out.stats.nonfinite_samples, 0,
            "case 23: light at {pos} (att {att:?}): no NaN/Inf sample"
        );
        if pos.y == 0.0 {
            // In-plane light: n·l = 0 everywhere, so only the ambient term remains.
            assert!(
                out.film.pixels.iter().all(|p| (p.x - 0.05).abs() < 1e-6),
                "case 23: in-plane light gives zero diffuse"
            );
        }
    }
}

/// The renderer replaces a non-finite sample by black and counts it, so a finite image proves
/// nothing: the count must be 0.
#[test]
fn case_28_every_scene_renders_without_nonfinite_samples() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut scenes: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 5, "case 28: the scenes are there");
    for path in &scenes {
        let loaded = illum_scene::load_file(path)
            .unwrap_or_else(|e| panic!("case 28: {} loads: {e}", path.display()));
        let mut scene = loaded.scene;
        scene.settings.width = 64;
        scene.settings.height = 48;
        scene.settings.window = None;
        let out = render(
            &scene.world,
            &scene.camera,
            &scene.settings,
            Default::default(),
        );
        assert_eq!(
            out.stats.nonfinite_samples,
            0,
            "case 28 {}: 0 non-finite samples ({} pixels)",
            path.display(),
            out.film.pixels.len()
        );
    }
}
