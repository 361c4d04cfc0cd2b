//! `illum check`: validate a scene, print its contents, its warnings and its effect plan.

use crate::args::{LimitArgs, SettingsArgs};
use crate::failure::Failure;
use crate::job::{Job, Request, Target, plural};
use clap::Args;
use illum_render::{AaMode, Hooks, Projection, RenderSettings, render_with_plan};
use std::path::PathBuf;

#[derive(Args)]
pub struct CheckArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    #[command(flatten)]
    pub settings: SettingsArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

fn projection_name(p: Projection) -> &'static str {
    match p {
        Projection::Perspective { .. } => "perspective",
        Projection::Orthographic { .. } => "orthographic",
    }
}

/// Long side of the probe render that estimates the depth cap's losses.
const PROBE_SIZE: u32 = 64;

pub fn run(a: &CheckArgs) -> Result<(), Failure> {
    let job = Job::build(Request {
        scene: &a.scene,
        settings: a.settings.clone(),
        limits: &a.limits,
        window: Default::default(),
        target: Target::Nothing,
    })?;
    let scene = job.scene();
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
    match scene.camera.lens() {
        Some(l) => println!(
            "  camera: {}, thin lens: aperture_radius {}, focus_distance {}",
            projection_name(scene.camera.projection),
            l.aperture_radius,
            l.focus_distance
        ),
        None => println!(
            "  camera: {}, pinhole",
            projection_name(scene.camera.projection)
        ),
    }
    println!(
        "  png: exposure {} EV, tonemap {}",
        s.exposure,
        s.tonemap.name()
    );
    let objects: Vec<String> = job
        .loaded
        .objects_by_kind
        .iter()
        .map(|(k, n)| plural(*n, k))
        .collect();
    println!(
        "  objects: {} ({})",
        if objects.is_empty() {
            "none".into()
        } else {
            objects.join(", ")
        },
        plural(scene.world.accel.len(), "primitive")
    );
    let names = &job.loaded.material_names;
    println!(
        "  materials: {}",
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    );
    let kinds: Vec<&str> = (scene.world.lights.iter())
        .map(|l| match &l.kind {
            illum_shading::LightKind::Point { .. } => "point",
            illum_shading::LightKind::Directional { .. } => "directional",
            illum_shading::LightKind::Area(a) => match a.shape {
                illum_shading::AreaShape::Sphere { .. } => "sphere",
                illum_shading::AreaShape::Quad { .. } => "quad",
            },
        })
        .collect();
    if kinds.is_empty() {
        println!("  lights: 0");
    } else {
        println!("  lights: {} ({})", kinds.len(), kinds.join(", "));
    }
    if job.warnings.is_empty() {
        println!("  warnings: none");
    } else {
        println!("  warnings: {}", job.warnings.len());
        for w in &job.warnings {
            println!("    {w}");
        }
    }
    println!("effect plan:");
    for d in &job.plan.decisions {
        println!(
            "  [{}] {}: {}",
            if d.enabled { "on " } else { "off" },
            d.effect,
            d.reason
        );
    }
    if job.plan.reflection || job.plan.refraction {
        println!("  depth cap: {}", depth_cap_probe(&job)?);
    }
    Ok(())
}

/// The depth cap's losses, measured on a small render of the same view: the plan knows which
/// rays a scene spawns, not how deep its chains of mirrors and glass run.
fn depth_cap_probe(job: &Job) -> Result<String, Failure> {
    let scene = job.scene();
    let s = &scene.settings;
    let scale = f64::from(PROBE_SIZE) / f64::from(s.width.max(s.height));
    let size = |n: u32| ((f64::from(n) * scale).round() as u32).max(1);
    let probe = RenderSettings {
        width: size(s.width),
        height: size(s.height),
        spp: 1,
        aa: AaMode::Fixed,
        window: None,
        ..*s
    };
    let pool = job.pool()?;
    let out = pool.install(|| {
        render_with_plan(
            &scene.world,
            &scene.camera,
            &probe,
            job.plan.clone(),
            Hooks::default(),
        )
    });
    let line = crate::job::depth_cap_warning(&out.stats, s.max_depth, "--max-depth");
    Ok(match line {
        Some(w) => format!("{w} (on a {}×{} probe render)", probe.width, probe.height),
        None => format!(
            "max_depth {} cuts rays in {} of {} camera samples of a {}×{} probe render (warned \
             above 1 %)",
            s.max_depth,
            out.stats.samples_cut_by_max_depth,
            out.stats.samples,
            probe.width,
            probe.height
        ),
    })
}
