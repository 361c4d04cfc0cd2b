//! One render job from (scene file, flags), the same for every command: the output check
//! before any work, the scene loaded within the limits, the flags' overrides, the crop or tile
//! window, the final limit check, the warnings, the effect plan (computed once, with the
//! scene's material names, and handed to the render and to the report), and the thread pool
//! whose stacks hold a ray tree `max_depth` levels deep.

use crate::args::{
    AaArg, FrameArgs, IntegratorArg, LimitArgs, MeasureArgs, ModelArg, SettingsArgs, WindowArgs,
};
use crate::failure::Failure;
use illum_render::camera::CameraError;
use illum_render::output::ImageFormat;
use illum_render::{
    AaMode, EffectPlan, Hooks, IntegratorKind, RenderOutput, RenderStats, Scene, render_with_plan,
};
use illum_scene::LoadedScene;
use illum_shading::ReflectionModel;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Where a command writes, checked before the scene is even loaded.
pub enum Target<'a> {
    /// Nothing (`check`).
    Nothing,
    /// One image file (`render`, `merge`), and optionally a statistics file.
    Image(&'a Path, Option<&'a Path>),
    /// A directory of outputs (`compare`, `study`), created if missing.
    Dir(&'a Path),
}

/// What a command asks for.
pub struct Request<'a> {
    pub scene: &'a Path,
    pub settings: SettingsArgs,
    pub limits: &'a LimitArgs,
    pub window: WindowArgs,
    pub target: Target<'a>,
}

/// A scene ready to render, with everything decided about it.
pub struct Job {
    pub loaded: LoadedScene,
    /// The effect plan of `loaded.scene`'s own settings, with material names in its reasons.
    pub plan: EffectPlan,
    /// The image format, for a [`Target::Image`].
    pub format: Option<ImageFormat>,
    /// What loading had to skip or assume and what the scene lacks, one line each.
    pub warnings: Vec<String>,
    threads: Option<u32>,
}

impl Job {
    /// The job of a command that writes a directory of measurements (`compare`, `study`):
    /// `settings` over its scene, the whole frame, its warnings printed.
    pub fn for_measurement(c: &MeasureArgs, settings: SettingsArgs) -> Result<Job, Failure> {
        let job = Job::build(Request {
            scene: &c.scene,
            settings,
            limits: &c.limits,
            window: Default::default(),
            target: Target::Dir(&c.output),
        })?;
        job.print_warnings();
        Ok(job)
    }

    pub fn build(req: Request<'_>) -> Result<Job, Failure> {
        let format = match req.target {
            Target::Nothing => None,
            Target::Image(path, stats) => {
                let format = crate::output::check_image(path)?;
                if let Some(stats) = stats {
                    crate::output::check_file(stats)?;
                }
                Some(format)
            }
            Target::Dir(dir) => {
                crate::output::prepare_dir(dir)?;
                None
            }
        };
        let limits = crate::limits::from_args(req.limits);
        let cropped = req.window.crop.is_some() || req.window.tile.is_some();
        let load_limits = crate::limits::for_loading(&limits, &req.settings, cropped);
        let mut loaded = illum_scene::load_file_with(req.scene, &load_limits)?;
        apply_overrides(&mut loaded.scene, &req.settings)?;
        {
            let s = &mut loaded.scene.settings;
            s.window = crate::tile::window(req.window.crop, req.window.tile, s.width, s.height)?;
            crate::samples::apply(req.window.spp_range, s)?;
        }
        crate::limits::check_final(&limits, &loaded.scene.settings, &req.settings)?;
        let scene = &loaded.scene;
        let plan = EffectPlan::with_names(
            &scene.world,
            &scene.camera,
            &scene.settings,
            &loaded.material_names,
        );
        let mut warnings = loaded.warnings.clone();
        warnings.extend(scene_warnings(req.scene, scene, &loaded.material_names));
        Ok(Job {
            plan,
            format,
            warnings,
            threads: req.settings.frame.threads,
            loaded,
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.loaded.scene
    }

    /// Prints each warning to stderr as `warning: …`.
    pub fn print_warnings(&self) {
        for w in &self.warnings {
            eprintln!("warning: {w}");
        }
    }

    /// A pool of the requested threads (all cores by default) whose stacks hold a Whitted ray
    /// tree `max_depth` levels deep (the tracer recurses once per level).
    pub fn pool(&self) -> Result<rayon::ThreadPool, Failure> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.unwrap_or(0) as usize)
            .stack_size(illum_scene::limits::stack_bytes(
                self.scene().settings.max_depth,
            ))
            .build()
            .map_err(|e| Failure::render(format!("cannot start render threads: {e}")))
    }

    /// Renders the scene with the job's plan on `pool`, with a progress bar on an interactive
    /// stderr (never with `quiet`), stopping early when `cancel` rises.
    pub fn render(
        &self,
        pool: &rayon::ThreadPool,
        quiet: bool,
        cancel: Option<&AtomicBool>,
    ) -> RenderOutput {
        let scene = self.scene();
        let total = scene.settings.window().area() as u64;
        let (bar, shown) =
            progress_bar(quiet, "{spinner} rendering [{bar:40}] {percent}% eta {eta}");
        bar.set_length(total);
        let progress = |done: u64, _total: u64| bar.set_position(done);
        let out = pool.install(|| {
            render_with_plan(
                &scene.world,
                &scene.camera,
                &scene.settings,
                self.plan.clone(),
                Hooks {
                    // A hidden bar gets no per-tile calls: each is a shared atomic and a clock
                    // read for nothing.
                    progress: shown.then_some(&progress as &(dyn Fn(u64, u64) + Sync)),
                    cancel,
                },
            )
        });
        bar.finish_and_clear();
        out
    }
}

/// What a scene lacks that a user would not guess from a black image.
fn scene_warnings(path: &Path, scene: &Scene, names: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    if scene.world.lights.is_empty() {
        out.push(format!(
            "{}: the scene has no [[light]]: everything but the background renders black (the \
             ambient term is per light)",
            path.display()
        ));
    }
    if scene.settings.integrator == IntegratorKind::Path {
        out.extend(energy_warnings(scene, names));
    }
    let b = scene.world.accel.stats();
    if b.duplicates_dropped > 0 {
        out.push(format!(
            "{} duplicate primitive(s) dropped (bit-identical copies of another; they still \
             filter shadows)",
            b.duplicates_dropped
        ));
    }
    out
}

/// One line per material that can reflect more than it receives in some channel (its albedo
/// under its BRDF plus `kr` and `kt`): under the path tracer its light grows with every bounce.
fn energy_warnings(scene: &Scene, names: &[String]) -> Vec<String> {
    let model = scene.settings.model;
    let mut out = Vec::new();
    for (i, m) in scene.world.materials.iter().enumerate() {
        let bound = illum_shading::brdf::reflectance_bound(model, m);
        if bound.max_element() > 1.0 {
            let name = names
                .get(i)
                .map_or_else(|| format!("#{i}"), |n| format!("\"{n}\""));
            out.push(format!(
                "material {name} can reflect more than it receives: its albedo under the {} BRDF \
                 ({}) plus reflect and transmit is {:?}, above 1 in a channel, so the path tracer \
                 creates energy there",
                m.brdf.name(),
                model.name(),
                bound.to_array()
            ));
        }
    }
    out
}

/// Share of camera samples above which the depth cap's losses are worth a warning.
pub const DEPTH_CAP_WARN_SHARE: f64 = 0.01;

/// The line that says a render's depth cap blackened more than 1 % of its camera samples.
pub fn depth_cap_warning(stats: &RenderStats, max_depth: u32, flag: &str) -> Option<String> {
    if stats.samples == 0 {
        return None;
    }
    let share = stats.samples_cut_by_max_depth as f64 / stats.samples as f64;
    (share > DEPTH_CAP_WARN_SHARE).then(|| {
        format!(
            "{:.1} % of the camera samples lost a ray to the depth cap (max_depth {max_depth}; a \
             cut ray is black, so glass and mirrors look dark): raise it with {flag}",
            100.0 * share
        )
    })
}

/// Applies command-line overrides to the scene's settings.
pub fn apply_overrides(scene: &mut Scene, a: &SettingsArgs) -> Result<(), Failure> {
    let s = &mut scene.settings;
    if let Some(i) = a.integrator {
        s.integrator = match i {
            IntegratorArg::Local => IntegratorKind::Local,
            IntegratorArg::Whitted => IntegratorKind::Whitted,
            IntegratorArg::Path => IntegratorKind::Path,
        };
    }
    if let Some(m) = a.frame.model {
        s.model = match m {
            ModelArg::Phong => ReflectionModel::Phong,
            ModelArg::Blinn => ReflectionModel::Blinn,
        };
    }
    if let Some(w) = a.frame.width {
        s.width = w;
    }
    if let Some(h) = a.frame.height {
        s.height = h;
    }
    if let Some(n) = a.spp {
        s.spp = n;
    }
    if let Some(d) = a.max_depth {
        s.max_depth = d;
    }
    if let Some(n) = a.light_samples {
        s.light_samples = n;
    }
    if let Some(w) = a.min_weight {
        if !(w >= 0.0 && w.is_finite()) {
            return Err(Failure::input(format!(
                "--min-weight must be a finite number ≥ 0, found {w}"
            )));
        }
        s.min_weight = w;
    }
    if let Some(seed) = a.frame.seed {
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
    if let Some(ev) = a.tone.exposure {
        s.exposure = ev;
    }
    if let Some(t) = a.tone.tonemap {
        s.tonemap = t.curve();
    }
    apply_lens(scene, &a.frame)
}

/// `--aperture-radius` and `--focus-distance` over the scene camera's lens.
fn apply_lens(scene: &mut Scene, a: &FrameArgs) -> Result<(), Failure> {
    if a.aperture_radius.is_none() && a.focus_distance.is_none() {
        return Ok(());
    }
    if let Some(f) = a.focus_distance
        && !(f > 0.0 && f.is_finite())
    {
        return Err(Failure::input(format!(
            "--focus-distance must be a finite number > 0, found {f}"
        )));
    }
    let lens = scene.camera.lens();
    let aperture = a
        .aperture_radius
        .unwrap_or(lens.map_or(0.0, |l| l.aperture_radius));
    let focus = a.focus_distance.or(lens.map(|l| l.focus_distance));
    scene.camera = scene
        .camera
        .with_lens(aperture, focus)
        .map_err(|e| match e {
            CameraError::BadAperture => Failure::input(format!(
                "--aperture-radius must be a finite number ≥ 0, found {aperture}"
            )),
            _ => Failure::input(format!(
                "--aperture-radius {aperture} needs a focus distance: pass --focus-distance \
                 or set `focus_distance` in [camera]"
            )),
        })?;
    Ok(())
}

/// A progress bar on an interactive stderr (hidden otherwise, and with `quiet`), and whether
/// it shows.
pub fn progress_bar(quiet: bool, template: &str) -> (indicatif::ProgressBar, bool) {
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
    (bar, show)
}

/// `n` and `word`, pluralised in English when `n` is not 1 ("1 primitive", "2 meshes").
pub fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        return format!("1 {word}");
    }
    let many = if word.ends_with("sh") || word.ends_with("ch") || word.ends_with('s') {
        format!("{word}es")
    } else {
        format!("{word}s")
    };
    format!("{n} {many}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plurals() {
        assert_eq!(plural(1, "primitive"), "1 primitive");
        assert_eq!(plural(0, "primitive"), "0 primitives");
        assert_eq!(plural(2, "mesh"), "2 meshes");
        assert_eq!(plural(3, "bezier_patch"), "3 bezier_patches");
        assert_eq!(plural(2, "torus"), "2 toruses");
    }

    #[test]
    fn the_depth_cap_warning_starts_above_one_percent() {
        let mut s = RenderStats::default();
        s.samples = 1000;
        s.samples_cut_by_max_depth = 10;
        assert_eq!(depth_cap_warning(&s, 8, "--max-depth"), None);
        s.samples_cut_by_max_depth = 11;
        let w = depth_cap_warning(&s, 8, "--max-depth").unwrap_or_default();
        assert!(
            w.starts_with("1.1 % of the camera samples") && w.contains("--max-depth"),
            "{w}"
        );
    }
}
