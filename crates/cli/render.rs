//! `illum render`.

use crate::Failure;
use crate::args::{AaArg, IntegratorArg, ModelArg, RenderArgs, SettingsArgs};
use illum_render::output::{ImageFormat, write_exr, write_png};
use illum_render::{AaMode, EffectPlan, Hooks, IntegratorKind, RenderOutput, Scene};
use illum_shading::ReflectionModel;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// Applies command-line overrides to the scene's settings.
pub fn apply_overrides(scene: &mut Scene, a: &SettingsArgs) -> Result<(), Failure> {
    let s = &mut scene.settings;
    if let Some(i) = a.integrator {
        s.integrator = match i {
            IntegratorArg::Local => IntegratorKind::Local,
            IntegratorArg::Whitted => IntegratorKind::Whitted,
        };
    }
    if let Some(m) = a.model {
        s.model = match m {
            ModelArg::Phong => ReflectionModel::Phong,
            ModelArg::Blinn => ReflectionModel::Blinn,
        };
    }
    if let Some(w) = a.width {
        s.width = w;
    }
    if let Some(h) = a.height {
        s.height = h;
    }
    if let Some(n) = a.spp {
        s.spp = n;
    }
    if let Some(d) = a.max_depth {
        s.max_depth = d;
    }
    if let Some(w) = a.min_weight {
        if !(w >= 0.0 && w.is_finite()) {
            return Err(Failure::input(format!(
                "--min-weight must be a finite number ≥ 0, found {w}"
            )));
        }
        s.min_weight = w;
    }
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    if let Some(aa) = a.aa {
        s.aa = match aa {
            AaArg::Fixed => AaMode::Fixed,
            AaArg::Adaptive => AaMode::Adaptive,
        };
    }
    if let Some(t) = a.aa_threshold {
        if !(t >= 0.0 && t.is_finite()) {
            return Err(Failure::input(format!(
                "--aa-threshold must be a finite number ≥ 0, found {t}"
            )));
        }
        s.aa_threshold = t;
    }
    if let Some(l) = a.aa_max_level {
        s.aa_max_level = l;
    }
    Ok(())
}

/// A rayon pool with the requested thread count (all cores by default).
pub fn thread_pool(threads: Option<u32>) -> Result<rayon::ThreadPool, Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0) as usize)
        .build()
        .map_err(|e| Failure::render(format!("cannot start render threads: {e}")))
}

/// Renders with a progress bar on an interactive stderr.
pub fn render_with_progress(scene: &Scene, pool: &rayon::ThreadPool, quiet: bool) -> RenderOutput {
    let show = !quiet && std::io::stderr().is_terminal();
    let total = scene.settings.window().area() as u64;
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        if show {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {percent}% eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let progress = |done: u64, _total: u64| bar.set_position(done);
    let out = pool.install(|| {
        illum_render::render(
            &scene.world,
            &scene.camera,
            &scene.settings,
            Hooks {
                progress: Some(&progress),
                cancel: None,
            },
        )
    });
    bar.finish_and_clear();
    out
}

/// Checks the output path before any work: known extension, existing directory.
pub fn check_output(path: &Path) -> Result<ImageFormat, Failure> {
    let format = ImageFormat::from_path(path).ok_or_else(|| {
        Failure::input(format!(
            "{}: unknown image format; use a .png or .exr file name",
            path.display()
        ))
    })?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "{}: the directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Failure::input(format!(
            "{}: is a directory",
            path.display()
        )));
    }
    Ok(format)
}

/// Settings and statistics as EXR header attributes.
pub fn exr_attributes(scene: &Scene, out: &RenderOutput) -> Vec<(String, String)> {
    let s = &scene.settings;
    let r = &out.stats.rays;
    vec![
        ("illum:integrator".into(), s.integrator.name().into()),
        ("illum:model".into(), s.model.name().into()),
        ("illum:spp".into(), s.spp.to_string()),
        ("illum:aa".into(), s.aa.name().into()),
        ("illum:aa_threshold".into(), s.aa_threshold.to_string()),
        ("illum:aa_max_level".into(), s.aa_max_level.to_string()),
        ("illum:max_depth".into(), s.max_depth.to_string()),
        ("illum:min_weight".into(), s.min_weight.to_string()),
        ("illum:seed".into(), s.seed.to_string()),
        ("illum:seconds".into(), format!("{:.6}", out.seconds)),
        ("illum:threads".into(), out.threads.to_string()),
        (
            "illum:rays".into(),
            format!(
                "camera={} shadow={} reflection={} refraction={}",
                r.camera, r.shadow, r.reflection, r.refraction
            ),
        ),
    ]
}

pub fn run(a: &RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let format = check_output(&a.output)?;
    let mut loaded = illum_scene::load_file(&a.scene)?;
    apply_overrides(&mut loaded.scene, &a.settings)?;
    let scene = &loaded.scene;
    let pool = thread_pool(a.settings.threads)?;
    let load_seconds = t0.elapsed().as_secs_f64();
    if a.verbose {
        eprintln!(
            "load: {load_seconds:.3} s ({} primitives)",
            scene.world.accel.len()
        );
    }
    let mut out = render_with_progress(scene, &pool, a.quiet);
    // The same plan the render used, with the scene's material names in its reasons.
    out.plan = EffectPlan::with_names(
        &scene.world,
        &scene.camera,
        &scene.settings,
        &loaded.material_names,
    );
    if a.verbose {
        eprintln!("render: {:.3} s on {} threads", out.seconds, out.threads);
    }
    let t_write = Instant::now();
    let written = match format {
        ImageFormat::Png => write_png(&a.output, &out.film),
        ImageFormat::Exr => write_exr(&a.output, &out.film, &exr_attributes(scene, &out)),
    };
    written.map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the image: {e}",
            a.output.display()
        ))
    })?;
    let write_seconds = t_write.elapsed().as_secs_f64();
    if a.verbose {
        eprintln!("write: {write_seconds:.3} s -> {}", a.output.display());
    }
    if let Some(path) = &a.stats {
        let json = crate::stats_json::stats_json(scene, &out, load_seconds, write_seconds);
        let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
        illum_render::output::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))
            .map_err(|e| {
                Failure::render(format!("{}: cannot write statistics: {e}", path.display()))
            })?;
    }
    Ok(())
}
