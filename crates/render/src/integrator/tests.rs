use super::*;
use crate::settings::IntegratorKind;
use illum_geometry::{Accel, Plane, Primitive, Shape, Sphere};
use illum_shading::{Light, ReflectionModel};

fn settings(integrator: IntegratorKind) -> RenderSettings {
    RenderSettings {
        width: 1,
        height: 1,
        integrator,
        model: ReflectionModel::Phong,
        max_depth: 5,
        spp: 1,
        min_weight: 0.0,
        seed: 0,
        window: None,
        ..Default::default()
    }
}

fn point_light(position: Vec3A, attenuation: [f32; 3]) -> Light {
    Light {
        kind: LightKind::Point { position },
        ambient: Rgb::new(0.1, 0.2, 0.3),
        diffuse: Rgb::new(1.0, 0.5, 0.25),
        specular: Rgb::ONE,
        attenuation,
        cast_shadows: true,
    }
}

/// Floor y = 0 (material 0) and a blocker sphere above x = 0 (material 1).
fn world(blocker: Material, light: Light) -> World {
    let floor = Material::local(Rgb::splat(0.5), Rgb::splat(0.8), Rgb::ZERO, 1.0);
    let prims = [
        Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
            material: 0,
        },
        Primitive {
            shape: Shape::Sphere(Sphere::new(Vec3A::new(0.0, 2.0, 0.0), 0.5).unwrap()),
            material: 1,
        },
    ];
    World {
        accel: Accel::build(&prims),
        primitives: prims.to_vec(),
        materials: vec![floor, blocker],
        lights: vec![light],
        background: Rgb::ZERO,
        textures: Default::default(),
    }
}

/// [`world`] with an opaque grey blocker.
fn opaque_blocker(light: Light) -> World {
    world(
        Material::local(Rgb::ZERO, Rgb::splat(0.5), Rgb::ZERO, 1.0),
        light,
    )
}

/// Radiance seen looking straight down at floor point (x, 0, 0).
fn look_down(w: &World, integrator: IntegratorKind, x: f32) -> (Rgb, RenderStats) {
    let s = settings(integrator);
    let cam = crate::Camera::new(
        Vec3A::new(0.0, 5.0, 5.0),
        Vec3A::ZERO,
        Vec3A::Y,
        crate::Projection::Perspective { fov_y_deg: 60.0 },
    )
    .unwrap();
    let plan = EffectPlan::new(w, &cam, &s);
    let t = Tracer {
        world: w,
        settings: &s,
        plan: &plan,
    };
    let mut stats = RenderStats::with_depth(5);
    let ray = Ray::new(Vec3A::new(x, 1.0, 0.0), -Vec3A::Y).unwrap();
    let mut deepest = 0;
    let mut stream = SampleStream::new(0, 0, 0, 0);
    (
        t.radiance(&ray, 0, Rgb::ONE, &mut stream, &mut stats, &mut deepest),
        stats,
    )
}

#[test]
fn shadowed_point_gets_only_the_ambient_term() {
    let w = opaque_blocker(point_light(Vec3A::new(0.0, 4.0, 0.0), [1.0, 0.0, 0.0]));
    // Directly below the blocker: ka·La only = 0.5·(0.1, 0.2, 0.3).
    let (c, stats) = look_down(&w, IntegratorKind::Local, 0.0);
    assert_eq!(c, Rgb::new(0.05, 0.1, 0.15), "shadowed: ambient only");
    assert_eq!(stats.rays.shadow, 1);
    // Far from it: ka·La + kd·Ld·(l·n) with l·n = 4/|(-3,4,0)| = 0.8.
    let (c, _) = look_down(&w, IntegratorKind::Local, 3.0);
    let expect = Rgb::new(0.05, 0.1, 0.15) + Rgb::splat(0.8) * Rgb::new(1.0, 0.5, 0.25) * 0.8;
    assert!(
        (c - expect).abs().max_element() < 1e-6,
        "lit: {c} vs {expect}"
    );
}

#[test]
fn attenuation_scales_diffuse_and_specular_not_ambient() {
    let w = opaque_blocker(point_light(Vec3A::new(3.0, 4.0, 0.0), [1.0, 0.25, 0.0625]));
    // Light straight above (3,0,0) at d = 4: att = 1/(1 + 1 + 1) = 1/3, l·n = 1.
    let (c, _) = look_down(&w, IntegratorKind::Local, 3.0);
    let expect = Rgb::new(0.05, 0.1, 0.15) + Rgb::splat(0.8) * Rgb::new(1.0, 0.5, 0.25) / 3.0;
    assert!((c - expect).abs().max_element() < 1e-6, "{c} vs {expect}");
}

#[test]
fn transmissive_blocker_filters_once_per_crossing_under_both_integrators() {
    let mut glass = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::ZERO, 1.0);
    glass.transmit = Rgb::new(0.5, 0.8, 1.0);
    let w = world(
        glass,
        point_light(Vec3A::new(0.0, 4.0, 0.0), [1.0, 0.0, 0.0]),
    );
    let direct = Rgb::splat(0.8) * Rgb::new(1.0, 0.5, 0.25);
    // The shadow ray crosses the sphere twice: T = kt².
    let expect = Rgb::new(0.05, 0.1, 0.15) + direct * Rgb::new(0.25, 0.64, 1.0);
    for integrator in [IntegratorKind::Local, IntegratorKind::Whitted] {
        let (c, stats) = look_down(&w, integrator, 0.0);
        assert!(
            (c - expect).abs().max_element() < 1e-6,
            "{integrator:?}: {c} vs {expect}"
        );
        assert_eq!(
            stats.rays.refraction + stats.rays.reflection,
            0,
            "floor neither reflects nor refracts"
        );
    }
}

#[test]
fn light_behind_the_surface_spawns_no_shadow_ray() {
    let w = opaque_blocker(point_light(Vec3A::new(3.0, -4.0, 0.0), [1.0, 0.0, 0.0]));
    let (c, stats) = look_down(&w, IntegratorKind::Local, 3.0);
    assert_eq!(c, Rgb::new(0.05, 0.1, 0.15), "l·n < 0: ambient only");
    assert_eq!(stats.rays.shadow, 0, "no ray that no light needs");
}

#[test]
fn no_shadow_rays_when_the_light_casts_none() {
    let mut light = point_light(Vec3A::new(0.0, 4.0, 0.0), [1.0, 0.0, 0.0]);
    light.cast_shadows = false;
    let w = opaque_blocker(light);
    let (c, stats) = look_down(&w, IntegratorKind::Local, 0.0);
    assert_eq!(stats.rays.shadow, 0);
    assert!(c.x > 0.5, "unshadowed although below the blocker: {c}");
}
