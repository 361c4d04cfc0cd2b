use super::*;
use crate::camera::Projection;
use crate::settings::IntegratorKind;
use illum_geometry::{Primitive, Shape, Sphere};
use illum_math::Vec3A;

/// A chrome sphere (material 0), a matte sphere (1) and an unused material (2), lit by one
/// attenuated point light; Whitted with 4 samples per pixel.
fn scene() -> (World, Camera, RenderSettings) {
    let sphere = |x: f32, material| Primitive {
        shape: Shape::Sphere(Sphere::new(Vec3A::new(x, 0.0, 0.0), 1.0).unwrap()),
        material,
    };
    let mut chrome = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::splat(0.5), 50.0);
    chrome.reflect = Rgb::splat(0.9);
    let matte = Material::local(Rgb::splat(0.1), Rgb::splat(0.5), Rgb::ZERO, 1.0);
    let light = Light {
        kind: LightKind::Point {
            position: Vec3A::new(0.0, 5.0, 5.0),
        },
        ambient: Rgb::splat(0.1),
        diffuse: Rgb::ONE,
        specular: Rgb::ONE,
        attenuation: [1.0, 0.1, 0.0],
        cast_shadows: true,
    };
    let world = World::new(
        vec![sphere(-1.5, 0), sphere(1.5, 1)],
        vec![chrome, matte, matte],
        vec![light],
        Rgb::ZERO,
    );
    let projection = Projection::Perspective { fov_y_deg: 60.0 };
    let camera = Camera::new(Vec3A::new(0.0, 0.0, 8.0), Vec3A::ZERO, Vec3A::Y, projection);
    let settings = RenderSettings {
        integrator: IntegratorKind::Whitted,
        spp: 4,
        ..RenderSettings::default()
    };
    (world, camera.unwrap(), settings)
}

#[test]
fn one_decision_per_effect_in_a_fixed_order() {
    let (world, camera, settings) = scene();
    let plan = EffectPlan::new(&world, &camera, &settings);
    let got: Vec<(&str, bool)> = plan
        .decisions
        .iter()
        .map(|d| (d.effect.as_str(), d.enabled))
        .collect();
    let want = [
        ("reflection rays", true),
        ("refraction rays", false),
        ("adaptive depth control", true),
        ("direct light, light 0", true),
        ("shadow rays, light 0", true),
        ("distance attenuation, light 0", true),
        ("shadows through transmissive surfaces", false),
        ("specular highlight, material #0", true),
        ("specular highlight, material #1", false),
        ("specular highlight, material #2", false),
        ("supersampling", true),
    ];
    assert_eq!(got, want);
    assert_eq!(
        (plan.reflection, plan.refraction, plan.transmitted_shadows),
        (true, false, false)
    );
    assert_eq!(
        (plan.direct, plan.shadow_rays, plan.attenuation),
        (vec![true], vec![true], vec![true])
    );
    assert!(plan.specular && plan.supersampling);
    assert_eq!(
        plan.decisions[9].reason, "no object uses this material",
        "material 2 is unused, not merely without ks"
    );
}

/// An area light: its sample count and grid, its decision's reason, no shadow rays with
/// `cast_shadows = false`, nothing planned when it is enclosed, and always an emitter.
#[test]
fn area_lights_plan_samples_and_shadow_rays() {
    use illum_shading::{AreaLight, AreaShape};
    let (world, camera, settings) = scene();
    let sphere_light = |center: Vec3A, r: f32, samples| Light {
        kind: LightKind::Area(AreaLight {
            shape: AreaShape::sphere(center, r).unwrap(),
            samples,
        }),
        ..world.lights[0]
    };
    let with = |light: Light| {
        let w = World::new(
            world.primitives.clone(),
            world.materials.clone(),
            vec![light],
            Rgb::ZERO,
        );
        EffectPlan::new(&w, &camera, &settings)
    };
    let p = with(sphere_light(Vec3A::new(0.0, 5.0, 0.0), 0.5, Some(6)));
    assert_eq!((p.light_samples, p.light_strata), (vec![6], vec![(2, 3)]));
    assert_eq!((p.emitters, p.attenuation), (vec![0], vec![false]));
    let d = p
        .decisions
        .iter()
        .find(|d| d.effect == "light samples, light 0");
    assert_eq!(
        d.unwrap().reason,
        "6 stratified samples per shading point (the light's samples)"
    );
    let mut unshadowed = sphere_light(Vec3A::new(0.0, 5.0, 0.0), 0.5, None);
    unshadowed.cast_shadows = false;
    let p = with(unshadowed);
    assert_eq!(
        (p.direct[0], p.shadow_rays[0], p.light_samples[0]),
        (true, false, 16)
    );
    // Inside the chrome sphere (opaque) with the camera outside: it lights nothing.
    let p = with(sphere_light(Vec3A::new(-1.5, 0.2, 0.0), 0.3, None));
    assert_eq!(
        (p.direct[0], p.shadow_rays[0], p.light_samples[0]),
        (false, false, 0)
    );
    assert_eq!(p.emitters, vec![0], "still seen by camera rays");
    assert!(
        EffectPlan::new(&world, &camera, &settings)
            .emitters
            .is_empty(),
        "point lights only: no emitter to intersect"
    );
}

#[test]
fn names_change_the_reasons_and_nothing_else() {
    let (world, camera, settings) = scene();
    let names = ["chrome", "matte", "spare"].map(String::from);
    let by_index = EffectPlan::new(&world, &camera, &settings);
    let named = EffectPlan::with_names(&world, &camera, &settings, &names);
    let decided = |p: &EffectPlan| -> Vec<bool> { p.decisions.iter().map(|d| d.enabled).collect() };
    assert_eq!(decided(&named), decided(&by_index));
    assert_eq!(
        EffectPlan {
            decisions: Vec::new(),
            ..named.clone()
        },
        EffectPlan {
            decisions: Vec::new(),
            ..by_index.clone()
        }
    );
    assert_eq!(by_index.decisions[0].reason, "reflect > 0 in #0");
    assert_eq!(named.decisions[0].reason, "reflect > 0 in \"chrome\"");
    assert_eq!(
        named.decisions[7].effect,
        "specular highlight, material \"chrome\""
    );
}
