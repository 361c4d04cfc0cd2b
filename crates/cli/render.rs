//! `illum render`.

use crate::Failure;
use crate::args::{AaArg, IntegratorArg, ModelArg, RenderArgs, SettingsArgs};
use illum_render::output::{ImageFormat, write_exr, write_png};
use illum_render::{AaMode, EffectPlan, Hooks, IntegratorKind, RenderOutput, Scene};
use illum_shading::ReflectionModel;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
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

/// A rayon pool whose threads' stacks hold a Whitted ray tree `max_depth` levels deep.
pub fn thread_pool_with_stack(
    threads: Option<u32>,
    max_depth: u32,
) -> Result<rayon::ThreadPool, Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0) as usize)
        .stack_size(illum_scene::limits::stack_bytes(max_depth))
        .build()
        .map_err(|e| Failure::render(format!("cannot start render threads: {e}")))
}

/// A rayon pool with the requested thread count (all cores by default).
#[allow(dead_code, reason = "API for the commands that render several scenes")]
pub fn thread_pool(threads: Option<u32>) -> Result<rayon::ThreadPool, Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0) as usize)
        .build()
        .map_err(|e| Failure::render(format!("cannot start render threads: {e}")))
}

/// Renders with a progress bar on an interactive stderr.
#[allow(dead_code, reason = "API for the commands that render several scenes")]
pub fn render_with_progress(scene: &Scene, pool: &rayon::ThreadPool, quiet: bool) -> RenderOutput {
    render_with_hooks(scene, pool, quiet, None)
}

/// Renders with a progress bar on an interactive stderr, stopping early when `cancel` rises.
pub fn render_with_hooks(
    scene: &Scene,
    pool: &rayon::ThreadPool,
    quiet: bool,
    cancel: Option<&AtomicBool>,
) -> RenderOutput {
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
                // A hidden bar gets no per-tile calls: each is a shared atomic and a clock
                // read for nothing.
                progress: show.then_some(&progress as &(dyn Fn(u64, u64) + Sync)),
                cancel,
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
    // Renaming over a device or a FIFO (say /dev/null) would replace it, not write into it.
    if let Ok(meta) = std::fs::symlink_metadata(path)
        && !meta.is_file()
        && !meta.file_type().is_symlink()
    {
        return Err(Failure::input(format!(
            "{}: exists and is not a regular file; illum only replaces regular files",
            path.display()
        )));
    }
    Ok(format)
}

/// Settings and statistics as EXR header attributes: deterministic (no times), so the same
/// scene and flags give the same file bytes (see `crate::header`).
pub fn exr_attributes(
    scene: &Scene,
    out: &RenderOutput,
    scene_file: &Path,
) -> Vec<(String, String)> {
    crate::header::attributes(scene, out, scene_file)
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
    film: &illum_render::Film,
    attributes: &[(String, String)],
) -> Result<(), Failure> {
    match format {
        ImageFormat::Png => write_png(path, film),
        ImageFormat::Exr => write_exr(path, film, attributes),
    }
    .map_err(|e| Failure::render(format!("{}: cannot write the image: {e}", path.display())))
}

/// Geometry the accelerator dropped is said, with counts, never silently (issue: bad meshes are
/// skipped with a warning that counts what was dropped).
pub fn warn_dropped(scene: &Scene) {
    let b = scene.world.accel.stats();
    if b.duplicates_dropped > 0 {
        eprintln!(
            "warning: {} duplicate primitive(s) dropped (bit-identical copies of another; they still filter shadows)",
            b.duplicates_dropped
        );
    }
    if b.mesh_degenerate_skipped > 0 {
        eprintln!(
            "warning: {} zero-area mesh triangle(s) skipped",
            b.mesh_degenerate_skipped
        );
    }
}

pub fn run(a: &RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let format = check_output(&a.output)?;
    let interrupt = crate::interrupt::Interrupt::install()
        .map_err(|e| Failure::render(format!("cannot install the signal handlers: {e}")))?;
    let limits = crate::limits::from_args(&a.limits);
    let cropped = a.job.crop.is_some() || a.job.tile.is_some();
    let load_limits = crate::limits::for_loading(&limits, &a.settings, cropped);
    let mut loaded = illum_scene::load_file_with(&a.scene, &load_limits)?;
    apply_overrides(&mut loaded.scene, &a.settings)?;
    {
        let s = &mut loaded.scene.settings;
        s.window = crate::tile::window(a.job.crop, a.job.tile, s.width, s.height)?;
    }
    crate::limits::check_final(&limits, &loaded.scene.settings, &a.settings)?;
    let scene = &loaded.scene;
    warn_dropped(scene);
    let pool = thread_pool_with_stack(a.settings.threads, scene.settings.max_depth)?;
    let load_seconds = t0.elapsed().as_secs_f64();
    let w = scene.settings.window();
    if a.verbose {
        eprintln!(
            "load: {load_seconds:.3} s (parse and validate {:.3} s, BVH build {:.3} s, {} primitives)",
            load_seconds - loaded.accel_seconds,
            loaded.accel_seconds,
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
    let mut out = render_with_hooks(scene, &pool, a.quiet, Some(interrupt.flag()));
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
    let mut attributes = exr_attributes(scene, &out, &a.scene);
    if a.job.header_timings {
        attributes.extend(crate::header::timings(&out));
    }
    if !out.complete {
        return Err(interrupted(a, &interrupt, format, &out, attributes));
    }
    let t_write = Instant::now();
    interrupt.writing();
    write_image(&a.output, format, &out.film, &attributes)?;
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
    if interrupt.raised() {
        let sig = interrupt.signal();
        return Err(Failure {
            code: (128 + sig) as u8,
            message: format!(
                "interrupted by {} after the render had finished; {} was written in full",
                crate::interrupt::signal_name(sig),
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
    interrupt: &crate::interrupt::Interrupt,
    format: ImageFormat,
    out: &RenderOutput,
    mut attributes: Vec<(String, String)>,
) -> Failure {
    let sig = interrupt.signal();
    let done = out.tiles_done.iter().filter(|d| **d).count();
    let total = out.tiles_done.len();
    let name = crate::interrupt::signal_name(sig);
    let code = (128 + sig) as u8;
    let untouched = format!("{} was not touched", a.output.display());
    if !a.job.partial {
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
    match write_image(&path, format, &out.film, &attributes) {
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
