//! `illum compare`: local Phong and Blinn against Whitted, written into a directory.

use crate::args::{MeasureArgs, non_negative_u32, positive_u32, scene_default};
use crate::failure::Failure;
use crate::job::{Job, depth_cap_warning, progress_bar};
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
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true, help = scene_default(
        "Area lights: stratified samples per shading point (a light's own `samples` wins)",
        RenderSettings::default().light_samples))]
    pub light_samples: Option<u32>,
    /// Samples per pixel of the path-traced ground truth (local | Whitted | path, the errors
    /// against it and the fitted ambient); 0 skips it [default: 64]
    #[arg(long, default_value_t = 64, value_parser = non_negative_u32)]
    pub path_spp: u32,
}

pub fn run(a: &CompareArgs) -> Result<(), Failure> {
    let c = &a.common;
    let mut settings = c.overrides();
    settings.spp = a.spp;
    settings.max_depth = a.max_depth;
    settings.min_weight = a.min_weight;
    settings.light_samples = a.light_samples;
    // Anti-aliasing stays as the scene sets it (the study ladder sweeps it explicitly).
    let job = Job::for_measurement(c, settings)?;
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
    let truth = ground_truth(a, &job, &pool, &cmp)?;
    if let Some(w) = cmp.renders.iter().find(|r| r.name == "whitted")
        && let Some(line) = depth_cap_warning(&w.output.stats, w.settings.max_depth, "--max-depth")
    {
        eprintln!("warning: the Whitted render: {line}");
    }
    if !c.quiet {
        if let Some(g) = &truth {
            for (name, e) in &g.errors {
                eprintln!(
                    "{name:<12} vs path ({} spp): RMSE {}  FLIP {}",
                    g.settings.spp,
                    short(e.rmse),
                    short(e.flip)
                );
            }
            let (f, la) = (g.fit.fitted, g.scene_ambient);
            eprintln!(
                "fitted ambient La* = ({:.4}, {:.4}, {:.4}) against the scene's La = ({:.4}, {:.4}, {:.4}); wrote {}",
                f[0],
                f[1],
                f[2],
                la[0],
                la[1],
                la[2],
                c.output.join("ground_truth.md").display()
            );
        }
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

/// The path-traced ground truth (`--path-spp` samples): local (the Whitted render's model) |
/// Whitted | path | indirect, the errors against path and the fitted ambient.
fn ground_truth(
    a: &CompareArgs,
    job: &Job,
    pool: &rayon::ThreadPool,
    cmp: &illum_study::Comparison,
) -> Result<Option<illum_study::ground_truth::GroundTruth>, Failure> {
    if a.path_spp == 0 {
        return Ok(None);
    }
    let local = &cmp.renders[cmp.local_same_model];
    let Some(whitted) = cmp.renders.iter().find(|r| r.name == "whitted") else {
        return Ok(None);
    };
    let panels = [
        (local.name.as_str(), &local.output.film),
        (whitted.name.as_str(), &whitted.output.film),
    ];
    let g = illum_study::ground_truth::ground_truth(job.scene(), pool, a.path_spp, &panels);
    illum_study::ground_truth::write_ground_truth(&a.common.output, &a.common.scene, &g, &panels)
        .map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the ground truth: {e}",
            a.common.output.display()
        ))
    })?;
    Ok(Some(g))
}
