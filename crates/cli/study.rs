//! `illum study`: sweep the ladder of accuracy settings, time and measure each one.

use crate::Failure;
use crate::args::{ModelArg, SettingsArgs};
use crate::compare::{prepare_output_dir, progress_bar};
use crate::render::{apply_overrides, thread_pool};
use clap::{Args, ValueEnum};
use illum_study::{Ladder, Metric, StudyOptions};
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
pub enum MetricArg {
    Rmse,
    Relmse,
    Flip,
}

#[derive(Args)]
pub struct StudyArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Output directory (created if missing)
    #[arg(short, long)]
    pub output: PathBuf,
    /// Runs per setting; its time is their median
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// A small ladder (depth 0-2, one min_weight, spp 1 and 4) for smoke tests
    #[arg(long)]
    pub quick: bool,
    /// Reference image (linear EXR of the same size) instead of the ladder's most accurate setting
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Top of the max_depth sweep (full ladder) [default: 8]
    #[arg(long, conflicts_with = "quick")]
    pub max_depth: Option<u32>,
    /// Error metric of the plot and the Pareto front
    #[arg(long, value_enum, default_value = "relmse")]
    pub metric: MetricArg,
    /// Reflection model [scene default: phong]
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Image width in pixels [scene default: 800]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height in pixels [scene default: 600]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Sampling seed [scene default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Render threads [default: all cores]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// No progress bar and no summary
    #[arg(short, long)]
    pub quiet: bool,
}

/// "CPU model, N cores" from /proc/cpuinfo where it exists.
pub fn machine_description(threads: usize) -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores, {threads} render threads")
}

pub fn run(a: &StudyArgs) -> Result<(), Failure> {
    prepare_output_dir(&a.output)?;
    let mut loaded = illum_scene::load_file(&a.scene)?;
    let overrides = SettingsArgs {
        integrator: None,
        model: a.model,
        width: a.width,
        height: a.height,
        spp: None,
        max_depth: None,
        min_weight: None,
        seed: a.seed,
        threads: a.threads,
        // Anti-aliasing stays as the scene sets it (the study ladder sweeps it explicitly).
        aa: None,
        aa_threshold: None,
        aa_max_level: None,
    };
    apply_overrides(&mut loaded.scene, &overrides)?;
    let scene = &loaded.scene;
    let reference = match &a.reference {
        None => None,
        Some(path) => {
            let film = illum_study::study::read_reference(path).map_err(Failure::input)?;
            let (w, h) = (scene.settings.width, scene.settings.height);
            if (film.width(), film.height()) != (w, h) {
                return Err(Failure::input(format!(
                    "{}: the reference is {}x{} pixels, the study renders {w}x{h} (set --width/--height)",
                    path.display(),
                    film.width(),
                    film.height()
                )));
            }
            Some((path.clone(), film))
        }
    };
    let ladder = if a.quick {
        Ladder::quick()
    } else {
        let parametric = loaded
            .scene
            .world
            .primitives
            .iter()
            .any(|p| matches!(p.shape, illum_geometry::Shape::Parametric(_)));
        Ladder::for_scene(
            a.max_depth
                .unwrap_or(illum_study::ladder::DEFAULT_TOP_DEPTH),
            parametric,
        )
    };
    let options = StudyOptions {
        repeat: a.repeat as usize,
        metric: match a.metric {
            MetricArg::Rmse => Metric::Rmse,
            MetricArg::Relmse => Metric::Relmse,
            MetricArg::Flip => Metric::Flip,
        },
        reference,
    };
    let pool = thread_pool(a.threads)?;
    let bar = progress_bar(
        a.quiet,
        "{spinner} study [{bar:30}] {pos}/{len} runs, eta {eta} {msg}",
    );
    let progress = |done: usize, total: usize, what: &str| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    };
    let study = illum_study::study::run(&a.scene, scene, &ladder, &options, &pool, &progress);
    bar.finish_and_clear();
    let machine = machine_description(study.threads);
    illum_study::write::study(&a.output, &study, &machine).map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the study: {e}",
            a.output.display()
        ))
    })?;
    if !a.quiet {
        for p in &study.points {
            eprintln!(
                "{}{:<26} {:>9.4} s  {} {}",
                if p.pareto { "*" } else { " " },
                p.step.setting.label(),
                p.seconds,
                study.metric.name(),
                illum_study::metrics::format_value(study.metric.of(&p.error))
            );
        }
        eprintln!(
            "{} settings in {:.1} s (* = Pareto front); wrote {}",
            study.points.len(),
            study.total_seconds,
            a.output.join("report.html").display()
        );
    }
    Ok(())
}
