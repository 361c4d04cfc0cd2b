//! `illum compare`: local Phong and Blinn against Whitted, written into a directory.

use crate::args::{MeasureArgs, non_negative_u32, positive_u32, scene_default};
use crate::failure::Failure;
use crate::job::{Job, Request, Target, depth_cap_warning, progress_bar};
use clap::Args;
use illum_render::RenderSettings;
use illum_study::compare::short;

#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub common: MeasureArgs,
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true,
          help = scene_default("Samples per pixel", RenderSettings::default().spp))]
    pub spp: Option<u32>,
    #[arg(long, value_parser = non_negative_u32, allow_negative_numbers = true,
          help = scene_default("Ray-tree depth cap of the Whitted render",
                               RenderSettings::default().max_depth))]
    pub max_depth: Option<u32>,
    #[arg(long, allow_negative_numbers = true, help = scene_default(
        "Adaptive depth control threshold; 0 disables it",
        illum_study::ladder::min_weight_label(RenderSettings::default().min_weight)))]
    pub min_weight: Option<f32>,
}

pub fn run(a: &CompareArgs) -> Result<(), Failure> {
    let c = &a.common;
    let mut settings = c.overrides();
    settings.spp = a.spp;
    settings.max_depth = a.max_depth;
    settings.min_weight = a.min_weight;
    // Anti-aliasing stays as the scene sets it (the study ladder sweeps it explicitly).
    let job = Job::build(Request {
        scene: &c.scene,
        settings,
        limits: &c.limits,
        window: Default::default(),
        target: Target::Dir(&c.output),
    })?;
    job.print_warnings();
    let pool = job.pool()?;
    let (bar, _) = progress_bar(c.quiet, "{spinner} compare [{bar:30}] {pos}/{len} {msg}");
    let progress = |done: usize, total: usize, what: &str| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    };
    let cmp = illum_study::compare::run(job.scene(), &pool, &progress);
    bar.finish_and_clear();
    illum_study::write::comparison(&c.output, &c.scene, &cmp).map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the comparison: {e}",
            c.output.display()
        ))
    })?;
    if let Some(w) = cmp.renders.iter().find(|r| r.name == "whitted")
        && let Some(line) = depth_cap_warning(&w.output.stats, w.settings.max_depth, "--max-depth")
    {
        eprintln!("warning: the Whitted render: {line}");
    }
    if !c.quiet {
        for r in &cmp.renders {
            eprintln!(
                "{:<12} {:>8.3} s {:>10} rays  RMSE {}  FLIP {}",
                r.name,
                r.output.seconds,
                r.output.stats.rays.total(),
                short(r.error.rmse),
                short(r.error.flip)
            );
        }
        eprintln!(
            "whitted changes {:.2}% of the pixels of the local render; wrote {}",
            100.0 * cmp.split.changed_vs_local,
            c.output.join("compare.md").display()
        );
    }
    Ok(())
}
