//! `illum render`.

use crate::args::{LimitArgs, SettingsArgs, WindowArgs};
use crate::failure::Failure;
use crate::interrupt::{Interrupt, signal_name};
use crate::job::{Job, Request, Target};
use clap::Args;
use illum_render::exr_header;
use illum_render::output::{ImageFormat, write_exr, write_png_toned};
use illum_render::{Film, RenderOutput, Tone};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB, after --exposure and --tonemap) or .exr (linear 32-bit
    /// float)
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub settings: SettingsArgs,
    /// Write render statistics as JSON to this file [default: none]
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar (it only shows when stderr is a terminal anyway) and no closing line
    /// [default: off]
    #[arg(short, long)]
    pub quiet: bool,
    /// Log the phases (load, BVH build, render, write) with their times [default: off]
    #[arg(short, long)]
    pub verbose: bool,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub window: WindowArgs,
    /// When interrupted (Ctrl-C, SIGTERM), write what was rendered to OUT.partial.png|exr
    /// (unrendered tiles black); OUT itself is never touched [default: off]
    #[arg(long)]
    pub partial: bool,
    /// Also store the wall-clock render time and thread count in the EXR header
    /// (illum:seconds, illum:threads); the file then differs from run to run [default: off]
    #[arg(long)]
    pub header_timings: bool,
}

/// `OUT.partial.EXT` beside `OUT`: where `--partial` keeps an interrupted render.
pub fn partial_path(output: &Path) -> PathBuf {
    let ext = output
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_extension(format!("partial.{ext}"))
}

fn write_image(
    path: &Path,
    format: ImageFormat,
    film: &Film,
    tone: &Tone,
    attributes: &[(String, String)],
) -> Result<(), Failure> {
    match format {
        ImageFormat::Png => write_png_toned(path, film, tone),
        ImageFormat::Exr => write_exr(path, film, attributes),
    }
    .map_err(|e| Failure::render(format!("{}: cannot write the image: {e}", path.display())))
}

pub fn run(a: &RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let interrupt = Interrupt::install()
        .map_err(|e| Failure::render(format!("cannot install the signal handlers: {e}")))?;
    let job = Job::build(Request {
        scene: &a.scene,
        settings: a.settings.clone(),
        limits: &a.limits,
        window: a.window.clone(),
        target: Target::Image(&a.output, a.stats.as_deref()),
    })?;
    let format = job.format.unwrap_or(ImageFormat::Png);
    job.print_warnings();
    let scene = job.scene();
    let pool = job.pool()?;
    let load_seconds = t0.elapsed().as_secs_f64();
    let w = scene.settings.window();
    if a.verbose {
        let accel = job.loaded.accel_seconds;
        eprintln!(
            "load: {load_seconds:.3} s (parse and validate {:.3} s, BVH build {accel:.3} s, {} primitives)",
            load_seconds - accel,
            scene.world.accel.len()
        );
        eprintln!(
            "render: started: pixels [{}, {}) × [{}, {}) of {}×{}, {} spp, {} threads",
            w.x0,
            w.x1,
            w.y0,
            w.y1,
            scene.settings.width,
            scene.settings.height,
            scene.settings.spp,
            pool.current_num_threads()
        );
    }
    let out = job.render(&pool, a.quiet, Some(interrupt.flag()));
    if a.verbose {
        eprintln!("render: {:.3} s on {} threads", out.seconds, out.threads);
    }
    let mut attributes = exr_header::attributes(&scene.settings, &out, &a.scene);
    attributes.push(exr_header::lens(scene.camera.lens()));
    if a.header_timings {
        attributes.extend(exr_header::timings(&out));
    }
    if !out.complete {
        let tone = scene.settings.tone();
        return Err(interrupted(a, &interrupt, format, &tone, &out, attributes));
    }
    let t_write = Instant::now();
    interrupt.writing();
    // On the render's pool, whose threads are awake: the PNG's sRGB conversion runs on the
    // current pool, and the global one may not exist yet (a small scene's load does not start
    // it) or may sleep on a halted vCPU.
    pool.install(|| {
        write_image(
            &a.output,
            format,
            &out.film,
            &scene.settings.tone(),
            &attributes,
        )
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
    if let Some(line) =
        crate::job::depth_cap_warning(&out.stats, scene.settings.max_depth, "--max-depth")
    {
        eprintln!("warning: {line}");
    }
    if !a.quiet {
        eprintln!(
            "wrote {} ({}×{} pixels) in {:.2} s: {} rays",
            a.output.display(),
            w.width(),
            w.height(),
            t0.elapsed().as_secs_f64(),
            out.stats.rays.total()
        );
    }
    if interrupt.raised() {
        let sig = interrupt.signal();
        return Err(Failure {
            code: (128 + sig) as u8,
            message: format!(
                "interrupted by {} after the render had finished; {} was written in full",
                signal_name(sig),
                a.output.display()
            ),
        });
    }
    Ok(())
}

/// An interrupted render: keep the rendered tiles as `OUT.partial.EXT` with `--partial`, never
/// touch `OUT`, and exit with 128 + the signal number.
fn interrupted(
    a: &RenderArgs,
    interrupt: &Interrupt,
    format: ImageFormat,
    tone: &Tone,
    out: &RenderOutput,
    mut attributes: Vec<(String, String)>,
) -> Failure {
    let sig = interrupt.signal();
    let done = out.tiles_done.iter().filter(|d| **d).count();
    let total = out.tiles_done.len();
    let name = signal_name(sig);
    let code = (128 + sig) as u8;
    let untouched = format!("{} was not touched", a.output.display());
    if !a.partial {
        return Failure {
            code,
            message: format!(
                "interrupted by {name} after {done} of {total} tiles: no image written, \
                 {untouched} (--partial keeps the rendered tiles)"
            ),
        };
    }
    let path = partial_path(&a.output);
    attributes.push(("illum:partial".into(), format!("{done} of {total} tiles")));
    interrupt.writing();
    match write_image(&path, format, &out.film, tone, &attributes) {
        Ok(()) => Failure {
            code,
            message: format!(
                "interrupted by {name} after {done} of {total} tiles: the rendered tiles are in \
                 {} (the others black); {untouched}",
                path.display()
            ),
        },
        Err(e) => Failure {
            code,
            message: format!("interrupted by {name}; {}; {untouched}", e.message),
        },
    }
}
