//! `illum compare`: local Phong and Blinn against Whitted, written into a directory.

use crate::Failure;
use crate::args::{ModelArg, SettingsArgs};
use crate::render::{apply_overrides, thread_pool};
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct CompareArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Output directory (created if missing)
    #[arg(short, long)]
    pub output: PathBuf,
    /// Reflection model of the Whitted render (both local models are always rendered)
    /// [scene default: phong]
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Image width in pixels [scene default: 800]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height in pixels [scene default: 600]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Samples per pixel [scene default: 1]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Ray-tree depth cap of the Whitted render [scene default: 5]
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Adaptive depth control threshold; 0 disables it [scene default: 1/255]
    #[arg(long)]
    pub min_weight: Option<f32>,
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

/// Creates the output directory (before any rendering, so a bad path fails fast with exit 2).
pub fn prepare_output_dir(dir: &Path) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::input(format!(
            "{}: exists and is not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot create the directory: {e}",
            dir.display()
        ))
    })
}

/// A progress bar on an interactive stderr, hidden otherwise.
pub fn progress_bar(quiet: bool, template: &str) -> indicatif::ProgressBar {
    let show = !quiet && std::io::stderr().is_terminal();
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(1),
        if show {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

pub fn run(a: &CompareArgs) -> Result<(), Failure> {
    prepare_output_dir(&a.output)?;
    let mut loaded = illum_scene::load_file(&a.scene)?;
    let overrides = SettingsArgs {
        integrator: None,
        model: a.model,
        width: a.width,
        height: a.height,
        spp: a.spp,
        max_depth: a.max_depth,
        min_weight: a.min_weight,
        seed: a.seed,
        threads: a.threads,
        // Anti-aliasing stays as the scene sets it (the study ladder sweeps it explicitly).
        aa: None,
        aa_threshold: None,
        aa_max_level: None,
    };
    apply_overrides(&mut loaded.scene, &overrides)?;
    let pool = thread_pool(a.threads)?;
    let bar = progress_bar(a.quiet, "{spinner} compare [{bar:30}] {pos}/{len} {msg}");
    let progress = |done: usize, total: usize, what: &str| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    };
    let c = illum_study::compare::run(&loaded.scene, &pool, &progress);
    bar.finish_and_clear();
    illum_study::write::comparison(&a.output, &a.scene, &c).map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the comparison: {e}",
            a.output.display()
        ))
    })?;
    if !a.quiet {
        for r in &c.renders {
            eprintln!(
                "{:<12} {:>8.3} s {:>10} rays  RMSE {}  FLIP {:.4}",
                r.name,
                r.output.seconds,
                r.output.stats.rays.total(),
                illum_study::metrics::format_value(r.error.rmse),
                r.error.flip
            );
        }
        eprintln!(
            "whitted changes {:.2}% of the pixels of the local render; wrote {}",
            100.0 * c.split.changed_vs_local,
            a.output.join("compare.md").display()
        );
    }
    Ok(())
}
