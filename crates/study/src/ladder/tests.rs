use super::*;

#[test]
fn full_ladder_order_and_reference() {
    let l = Ladder::full(8);
    let labels: Vec<String> = l.steps.iter().map(|s| s.setting.label()).collect();
    let mut expect = vec!["local 1spp".to_string()];
    expect.extend((0..=8).map(|d| format!("whitted d{d} w0 1spp")));
    expect.extend(["1/1024", "1/255", "1/64", "1/16"].map(|w| format!("whitted d8 w{w} 1spp")));
    expect.extend([4, 16, 64].map(|n| format!("whitted d8 w0 {n}spp")));
    expect.extend(["0.2", "0.1", "0.05", "0.02"].map(|t| format!("whitted d8 w0 aa{t}")));
    assert_eq!(labels, expect);
    assert_eq!(l.steps[l.reference].setting.label(), "whitted d8 w0 64spp");
    let p = Ladder::for_scene(
        8,
        &LadderScene {
            parametric: true,
            aperture_radius: None,
            area_lights: false,
        },
    );
    let tess: Vec<String> = p
        .steps
        .iter()
        .filter(|s| s.sweep == Sweep::Tessellation)
        .map(|s| s.setting.label())
        .collect();
    let mut want: Vec<String> = [4, 8, 16, 32]
        .iter()
        .map(|n| format!("whitted d8 w0 1spp tess{n} grid"))
        .collect();
    want.extend(
        [4, 8, 16, 32]
            .iter()
            .map(|n| format!("whitted d8 w0 1spp tess{n} exact")),
    );
    assert_eq!(tess, want, "grid first, then exact, coarse to fine");
    assert_eq!(l.steps[l.reference].setting.spp, 64);
    // The counts the module docs give.
    assert_eq!((l.steps.len(), p.steps.len()), (21, 29));
    for top in [0, 1, 3, 12] {
        assert_eq!(
            Ladder::full(top).steps.len(),
            top as usize + 13,
            "top {top}"
        );
    }
}

#[test]
fn the_local_row_has_the_depth_and_weight_it_renders_with() {
    for l in [Ladder::full(8), Ladder::quick()] {
        let local = &l.steps[0].setting;
        assert_eq!(local.integrator, IntegratorKind::Local);
        assert_eq!((local.max_depth, local.min_weight), (0, 0.0));
        let knobs = local.knob_values();
        assert_eq!((knobs[1].as_str(), knobs[2].as_str()), ("0", "0"));
    }
}

#[test]
fn a_lens_scene_sweeps_the_aperture_instead_of_adaptive_aa() {
    let l = Ladder::for_scene(
        8,
        &LadderScene {
            parametric: false,
            aperture_radius: Some(0.2),
            area_lights: false,
        },
    );
    assert_eq!(l.steps.len(), 20, "21 − 4 adaptive rows + 3 aperture rows");
    assert!(l.steps.iter().all(|s| s.sweep != Sweep::AaThreshold));
    let rows: Vec<(String, Option<f32>)> = l
        .steps
        .iter()
        .filter(|s| s.sweep == Sweep::Aperture)
        .map(|s| (s.setting.label(), s.setting.aperture))
        .collect();
    assert_eq!(
        rows,
        [
            ("whitted d8 w0 16spp ap0".to_string(), Some(0.0)),
            ("whitted d8 w0 16spp ap0.05".to_string(), Some(0.05)),
            ("whitted d8 w0 16spp ap0.1".to_string(), Some(0.1)),
        ]
    );
    assert_eq!(l.steps[l.reference].setting.label(), "whitted d8 w0 64spp");
    // The rows' cameras: the pinhole, and the scene's lens narrowed at its focus.
    let base = Camera::new(
        illum_math::Vec3A::new(0.0, 0.0, 5.0),
        illum_math::Vec3A::ZERO,
        illum_math::Vec3A::Y,
        illum_render::Projection::Perspective { fov_y_deg: 40.0 },
    )
    .unwrap()
    .with_lens(0.2, Some(5.0))
    .unwrap();
    let cams: Vec<_> = l
        .steps
        .iter()
        .filter(|s| s.sweep == Sweep::Aperture)
        .map(|s| s.setting.camera(&base).lens())
        .collect();
    assert_eq!(cams[0], None);
    assert_eq!(
        cams[2].map(|l| (l.aperture_radius, l.focus_distance)),
        Some((0.1, 5.0))
    );
    assert_eq!(
        l.steps[0].setting.camera(&base),
        base,
        "other rows: the scene's"
    );
    assert_eq!(l.steps[0].setting.knob_values()[7], "scene");
}

#[test]
fn an_area_light_scene_sweeps_light_samples_over_the_lights_own() {
    let l = Ladder::for_scene(
        8,
        &LadderScene {
            area_lights: true,
            ..LadderScene::default()
        },
    );
    assert_eq!(l.steps.len(), 25);
    let rows: Vec<String> = l
        .steps
        .iter()
        .filter(|s| s.sweep == Sweep::LightSamples)
        .map(|s| s.setting.label())
        .collect();
    assert_eq!(
        rows,
        [1, 4, 16, 64].map(|n| format!("whitted d8 w0 1spp ls{n}"))
    );
    let scene = illum_scene::load_str(
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
         [[light]]\nkind = \"sphere\"\ncenter = [0, 2, 0]\nradius = 0.5\n\
         radiance = [1, 1, 1]\nsamples = 3\n",
        std::path::Path::new("t.toml"),
    )
    .expect("valid scene")
    .scene;
    let row = l.steps.last().unwrap().setting;
    assert_eq!(row.apply(&scene.settings).light_samples, 64);
    let world = row
        .world(&scene.world)
        .expect("the light's own samples cleared");
    assert!(matches!(world.lights[0].kind, LightKind::Area(a) if a.samples.is_none()));
    assert!(LadderScene::of(&scene.world, &scene.camera).area_lights);
    assert!(l.steps[0].setting.world(&scene.world).is_none());
}

#[test]
fn quick_ladder() {
    let l = Ladder::quick();
    let labels: Vec<String> = l.steps.iter().map(|s| s.setting.label()).collect();
    assert_eq!(
        labels,
        [
            "local 1spp",
            "whitted d0 w0 1spp",
            "whitted d1 w0 1spp",
            "whitted d2 w0 1spp",
            "whitted d2 w1/255 1spp",
            "whitted d2 w0 4spp"
        ]
    );
    assert_eq!(l.reference, 5);
}

#[test]
fn apply_replaces_every_knob_and_keeps_the_rest() {
    // From a scene file, so the test does not spell out every field of RenderSettings.
    let scene = illum_scene::load_str(
        "[render]\nwidth = 7\nheight = 5\nmodel = \"blinn\"\nspp = 9\nmin_weight = 0.5\nseed = 42\n\
         [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n",
        std::path::Path::new("t.toml"),
    )
    .expect("valid scene");
    let base = scene.scene.settings;
    let s = Setting {
        integrator: IntegratorKind::Whitted,
        max_depth: 3,
        min_weight: 1.0 / 64.0,
        spp: 16,
        aa_threshold: None,
        tessellation: None,
        aperture: None,
        light_samples: Some(5),
    }
    .apply(&base);
    assert_eq!(
        (s.integrator, s.max_depth, s.min_weight, s.spp),
        (IntegratorKind::Whitted, 3, 1.0 / 64.0, 16)
    );
    assert_eq!((s.width, s.height, s.seed, s.model), (7, 5, 42, base.model));
    assert_eq!(s.light_samples, 5);
    assert_eq!(min_weight_label(1.0 / 255.0), "1/255");
    assert_eq!(min_weight_label(0.3), "0.3");
}
