//! `illum check`: validate a scene, print its contents and its effect plan.

use crate::Failure;
use crate::args::CheckArgs;
use illum_render::EffectPlan;

pub fn run(a: &CheckArgs) -> Result<(), Failure> {
    let limits = crate::limits::from_args(&a.limits);
    let load_limits = crate::limits::for_loading(&limits, &a.settings, false);
    let mut loaded = illum_scene::load_file_with(&a.scene, &load_limits)?;
    crate::render::apply_overrides(&mut loaded.scene, &a.settings)?;
    crate::limits::check_final(&limits, &loaded.scene.settings, &a.settings)?;
    let scene = &loaded.scene;
    let s = &scene.settings;
    println!("{}: ok", a.scene.display());
    println!(
        "  render: {}x{}, integrator {}, model {}, aa {}, spp {}, aa_threshold {}, aa_max_level {}, max_depth {}, min_weight {}",
        s.width,
        s.height,
        s.integrator.name(),
        s.model.name(),
        s.aa.name(),
        s.spp,
        s.aa_threshold,
        s.aa_max_level,
        s.max_depth,
        s.min_weight
    );
    let objects: Vec<String> = loaded
        .objects_by_kind
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect();
    println!(
        "  objects: {} ({} primitives)",
        if objects.is_empty() {
            "none".into()
        } else {
            objects.join(", ")
        },
        scene.world.accel.len()
    );
    println!(
        "  materials: {}",
        if loaded.material_names.is_empty() {
            "none".into()
        } else {
            loaded.material_names.join(", ")
        }
    );
    println!("  lights: {}", scene.world.lights.len());
    println!("effect plan:");
    for d in
        EffectPlan::with_names(&scene.world, &scene.camera, s, &loaded.material_names).decisions
    {
        println!(
            "  [{}] {}: {}",
            if d.enabled { "on " } else { "off" },
            d.effect,
            d.reason
        );
    }
    Ok(())
}
