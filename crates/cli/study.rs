//! `illum study`: sweep the ladder of accuracy settings, time and measure each one.

use crate::args::{MeasureArgs, non_negative_u32, positive_u32};
use crate::failure::Failure;
use crate::job::{Job, depth_cap_warning, progress_bar};
use clap::{Args, ValueEnum};
use illum_study::compare::short;
use illum_study::ladder::DEFAULT_TOP_DEPTH;
use illum_study::{Ladder, Metric, StudyOptions};
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
pub enum MetricArg {
    Rmse,
    Relmse,
    Flip,
}

/// The depth of the `--quick` ladder (its top).
const QUICK_TOP_DEPTH: u32 = 2;

#[derive(Args)]
pub struct StudyArgs {
    #[command(flatten)]
    pub common: MeasureArgs,
    /// Runs per setting; its time is their median
    #[arg(long, default_value_t = 3, value_parser = positive_u32, allow_negative_numbers = true)]
    pub repeat: u32,
    /// A small ladder (depth 0-2, one min_weight, spp 1 and 4) for smoke tests [default: off]
    #[arg(long)]
    pub quick: bool,
    /// Reference: a linear EXR of the same size, `ladder` for the ladder's most accurate
    /// setting, or `path` for the path tracer's render with --reference-spp samples (then also
    /// the path tracer's own spp ladder and its slope)
    /// [default: `path` when the scene's integrator is "path" or light can bounce between its
    /// diffuse surfaces (two that scatter, or a mesh or parametric surface), else the ladder's
    /// most accurate setting]
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of `--reference path`
    #[arg(long, default_value_t = 256, value_parser = positive_u32, allow_negative_numbers = true)]
    pub reference_spp: u32,
    /// Top of the max_depth sweep (full ladder)
    #[arg(long, conflicts_with = "quick", default_value_t = DEFAULT_TOP_DEPTH,
          value_parser = non_negative_u32, allow_negative_numbers = true)]
    pub max_depth: u32,
    /// Error metric of the plot and the Pareto front
    #[arg(long, value_enum, default_value = "relmse")]
    pub metric: MetricArg,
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
    let c = &a.common;
    let top = if a.quick {
        QUICK_TOP_DEPTH
    } else {
        a.max_depth
    };
    let mut settings = c.overrides();
    // The ladder replaces max_depth in every row: the job checks (and sizes the render
    // threads' stacks for) the deepest it will render, the sweep's top.
    settings.max_depth = Some(top);
    let job = Job::for_measurement(c, settings)?;
    let scene = job.scene();
    // The literals `path` and `ladder` name the path tracer and the ladder's most accurate
    // setting; files of those names are `./path`, `./ladder`.
    let ladder_reference = a
        .reference
        .as_ref()
        .is_some_and(|p| p.as_os_str() == "ladder");
    let path_reference = match &a.reference {
        Some(p) => p.as_os_str() == "path",
        None => {
            scene.settings.integrator == illum_render::IntegratorKind::Path
                || illum_render::reach::diffuse_interreflection(&scene.world)
        }
    };
    let reference = match &a.reference {
        None => None,
        Some(_) if path_reference || ladder_reference => None,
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
        let parametric = scene
            .world
            .primitives
            .iter()
            .any(|p| matches!(p.shape, illum_geometry::Shape::Parametric(_)));
        let ladder = Ladder::for_scene(top, parametric);
        let area = (scene.world.lights.iter())
            .any(|l| matches!(l.kind, illum_shading::LightKind::Area(_)));
        if area {
            ladder.with_light_samples()
        } else {
            ladder
        }
    };
    let options = StudyOptions {
        repeat: a.repeat as usize,
        metric: match a.metric {
            MetricArg::Rmse => Metric::Rmse,
            MetricArg::Relmse => Metric::Relmse,
            MetricArg::Flip => Metric::Flip,
        },
        reference,
        path_reference: path_reference.then_some(a.reference_spp),
    };
    let pool = job.pool()?;
    let (bar, _) = progress_bar(
        c.quiet,
        "{spinner} study [{bar:30}] {pos}/{len} runs, eta {eta} {msg}",
    );
    let progress = |done: usize, total: usize, what: &str| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    };
    let study = illum_study::study::run(&c.scene, scene, &ladder, &options, &pool, &progress);
    let machine = machine_description(study.threads);
    illum_study::write::study(&c.output, &study, &machine).map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the study: {e}",
            c.output.display()
        ))
    })?;
    if let Some(p) = study.reference_index().map(|i| &study.points[i])
        && let Some(line) = depth_cap_warning(&p.output.stats, p.settings.max_depth, "--max-depth")
    {
        eprintln!("warning: the reference setting: {line}");
    }
    let ladder = if let illum_study::study::Reference::Path { spp, film } = &study.reference {
        // The path tracer's own rungs, up to a sixteenth of the reference's samples (its own
        // noise then adds at most about 1/16 to a rung's relMSE).
        let top = (spp / 16).max(1);
        let l = illum_study::convergence::path_ladder(scene, &pool, film, top, &progress);
        illum_study::convergence::write_csv(&c.output.join("path_ladder.csv"), &l, *spp).map_err(
            |e| {
                Failure::render(format!(
                    "{}: cannot write the path ladder: {e}",
                    c.output.display()
                ))
            },
        )?;
        Some(l)
    } else {
        None
    };
    bar.finish_and_clear();
    if !c.quiet {
        if let Some(l) = &ladder {
            for r in &l.rungs {
                eprintln!("  path {:>5} spp  relMSE {}", r.spp, short(r.relmse));
            }
            eprintln!(
                "path tracer: relMSE against spp has slope {} on log-log axes (1/N gives -1); wrote {}",
                l.slope
                    .map_or_else(|| "n/a".to_string(), |s| format!("{s:.3}")),
                c.output.join("path_ladder.csv").display()
            );
        }
        for p in &study.points {
            eprintln!(
                "{}{:<26} {:>9.4} s  {} {}",
                if p.pareto { "*" } else { " " },
                p.step.setting.label(),
                p.seconds,
                study.metric.name(),
                short(study.metric.of(&p.error))
            );
        }
        eprintln!(
            "{} settings in {:.1} s (* = Pareto front); wrote {}",
            study.points.len(),
            study.total_seconds,
            c.output.join("report.html").display()
        );
    }
    Ok(())
}
