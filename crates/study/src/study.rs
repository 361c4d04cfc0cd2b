//! `illum study`: sweep the ladder, time every setting (median of `repeat` runs), measure its
//! error against the reference, find the Pareto front, and format `study.csv` (the files are
//! written by [`crate::write::study`]).

use crate::ladder::{KNOBS, Ladder, Step};
use crate::metrics::{ErrorMetrics, ImageRef, format_value, measure};
use illum_math::Rgb;
use illum_render::{Film, Hooks, PixelWindow, RenderOutput, RenderSettings, Scene};
use std::io;
use std::path::{Path, PathBuf};

/// The error metric on the plot's vertical axis and the one the Pareto front minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    Rmse,
    Relmse,
    Flip,
}

impl Metric {
    pub fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "RMSE",
            Metric::Relmse => "relMSE",
            Metric::Flip => "FLIP",
        }
    }
    pub fn of(self, e: &ErrorMetrics) -> f64 {
        match self {
            Metric::Rmse => e.rmse,
            Metric::Relmse => e.relmse,
            Metric::Flip => e.flip,
        }
    }
}

/// Where the reference image comes from. Another source (a render by another integrator, say)
/// is one more variant here and in [`Reference::film`]; [`run`] picks it from the options.
#[derive(Clone, Debug)]
pub enum Reference {
    /// The ladder's most accurate setting (its index).
    Ladder(usize),
    /// A linear EXR image given by the user.
    File { path: PathBuf, film: Film },
    /// The path tracer's render with `spp` samples per pixel (and its own seed, so that no
    /// path-traced setting shares its samples).
    Path { spp: u32, film: Film },
}

impl Reference {
    /// The reference image, given the study's measured points.
    pub fn film<'a>(&'a self, points: &'a [Point]) -> &'a Film {
        match self {
            Reference::Ladder(i) => &points[*i].output.film,
            Reference::File { film, .. } | Reference::Path { film, .. } => film,
        }
    }
}

pub struct StudyOptions {
    /// Runs per setting; the time is their median.
    pub repeat: usize,
    pub metric: Metric,
    /// `--reference FILE.exr`, already read (see [`read_reference`]).
    pub reference: Option<(PathBuf, Film)>,
    /// `--reference path`: render the reference with the path tracer at this many samples
    /// per pixel (when no file is given).
    pub path_reference: Option<u32>,
}

/// One measured setting.
pub struct Point {
    pub step: Step,
    pub settings: RenderSettings,
    /// Median of `runs`.
    pub seconds: f64,
    pub runs: Vec<f64>,
    /// The first run (renders are deterministic: every run gives the same image and counts).
    pub output: RenderOutput,
    pub error: ErrorMetrics,
    pub flip_map: Vec<f32>,
    pub pareto: bool,
}

impl Point {
    /// Mean ray-tree depth over camera samples (Hall & Greenberg 1983 report about 1.7 with
    /// adaptive depth control at depth 15 on their scenes).
    pub fn mean_tree_depth(&self) -> f64 {
        let h = &self.output.stats.depth_histogram;
        let n: u64 = h.iter().sum();
        if n == 0 {
            return 0.0;
        }
        h.iter()
            .enumerate()
            .map(|(d, &c)| d as f64 * c as f64)
            .sum::<f64>()
            / n as f64
    }
}

pub struct Study {
    pub scene_path: PathBuf,
    pub base: RenderSettings,
    pub points: Vec<Point>,
    pub reference: Reference,
    pub metric: Metric,
    pub repeat: usize,
    pub threads: usize,
    /// Total wall time of the sweep (every run, error measurement included).
    pub total_seconds: f64,
}

impl Study {
    pub fn reference_index(&self) -> Option<usize> {
        match self.reference {
            Reference::Ladder(i) => Some(i),
            Reference::File { .. } | Reference::Path { .. } => None,
        }
    }
}

/// The median of a non-empty list.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Marks the points no other point beats in both time and error (ties in both: both stay).
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(t, e)| {
            !points
                .iter()
                .any(|&(t2, e2)| t2 <= t && e2 <= e && (t2 < t || e2 < e))
        })
        .collect()
}

/// Reads a linear RGB EXR (the first layer with R, G, B channels) as a film.
pub fn read_reference(path: &Path) -> Result<Film, String> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                vec![Rgb::ZERO; res.width() * res.height()],
                res.height(),
            )
        },
        |(w, px, _), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = Rgb::new(r, g, b)
        },
    )
    .map_err(|e| format!("{}: cannot read the reference EXR: {e}", path.display()))?;
    let (w, pixels, h) = image.layer_data.channel_data.pixels;
    if pixels.iter().any(|p| !p.is_finite()) {
        return Err(format!(
            "{}: the reference image has NaN or infinite pixels",
            path.display()
        ));
    }
    let (w, h) = (w as u32, h as u32);
    let mut film = Film::new(w, h, PixelWindow::full(w, h));
    film.pixels = pixels;
    Ok(film)
}

/// Sweeps `ladder` on `pool`. `progress(done, total, label)` is called before each run.
pub fn run(
    scene_path: &Path,
    scene: &Scene,
    ladder: &Ladder,
    options: &StudyOptions,
    pool: &rayon::ThreadPool,
    progress: &dyn Fn(usize, usize, &str),
) -> Study {
    let start = std::time::Instant::now();
    let repeat = options.repeat.max(1);
    let total = ladder.steps.len() * repeat;
    let mut points = Vec::with_capacity(ladder.steps.len());
    // One untimed warm-up render of the first (cheapest) setting: the first render of a process
    // also pays for starting the pool's threads and faulting in the scene, which would make the
    // first row look slower than it is.
    if let Some(first) = ladder.steps.first() {
        progress(0, total, "warm-up");
        let settings = first.setting.apply(&scene.settings);
        pool.install(|| {
            illum_render::render(&scene.world, &scene.camera, &settings, Hooks::default())
        });
    }
    for (i, step) in ladder.steps.iter().enumerate() {
        let settings = step.setting.apply(&scene.settings);
        let regridded = step.setting.world(&scene.world);
        let world = regridded.as_ref().unwrap_or(&scene.world);
        let camera = step.setting.camera(&scene.camera);
        let label = step.setting.label();
        let mut runs = Vec::with_capacity(repeat);
        let mut first = None;
        for r in 0..repeat {
            progress(i * repeat + r, total, &label);
            let out =
                pool.install(|| illum_render::render(world, &camera, &settings, Hooks::default()));
            runs.push(out.seconds);
            if first.is_none() {
                first = Some(out);
            }
        }
        points.push(Point {
            step: *step,
            settings,
            seconds: median(&runs),
            runs,
            output: first.expect("at least one run"),
            error: ErrorMetrics::ZERO,
            flip_map: Vec::new(),
            pareto: false,
        });
    }
    progress(total, total, "measuring errors");
    let reference = match (&options.reference, options.path_reference) {
        (Some((path, film)), _) => Reference::File {
            path: path.clone(),
            film: film.clone(),
        },
        (None, Some(spp)) => {
            let settings = crate::convergence::path_settings(&scene.settings, spp, true);
            let out = pool.install(|| {
                illum_render::render(&scene.world, &scene.camera, &settings, Hooks::default())
            });
            Reference::Path {
                spp,
                film: out.film,
            }
        }
        (None, None) => Reference::Ladder(ladder.reference),
    };
    let ref_film = reference.film(&points).clone();
    for p in &mut points {
        let (error, map) = measure(
            &ImageRef::of_film(&p.output.film),
            &ImageRef::of_film(&ref_film),
        );
        p.error = error;
        p.flip_map = map;
    }
    let coords: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.seconds, options.metric.of(&p.error)))
        .collect();
    for (p, on) in points.iter_mut().zip(pareto_front(&coords)) {
        p.pareto = on;
    }
    Study {
        scene_path: scene_path.to_path_buf(),
        base: scene.settings,
        points,
        reference,
        metric: options.metric,
        repeat,
        threads: pool.current_num_threads(),
        total_seconds: start.elapsed().as_secs_f64(),
    }
}

/// The header of `study.csv`.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = ["index", "sweep", "label"].map(String::from).to_vec();
    h.extend(KNOBS.iter().map(|k| k.to_string()));
    h.extend(
        [
            "model",
            "width",
            "height",
            "threads",
            "repeat",
            "seconds",
            "seconds_min",
            "seconds_max",
            "rays_camera",
            "rays_shadow",
            "rays_reflection",
            "rays_refraction",
            "rays_total",
            "rays_saved_by_adc",
            "rays_cut_by_max_depth",
            "deepest_level",
            "mean_tree_depth",
            "rmse",
            "relmse",
            "psnr",
            "flip",
            "reference",
            "pareto",
        ]
        .map(String::from),
    );
    h
}

/// `study.csv` as text: one row per setting, in ladder order.
pub fn csv_text(study: &Study) -> io::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(csv_header())?;
    let reference = study.reference_index();
    for (i, p) in study.points.iter().enumerate() {
        let r = &p.output.stats.rays;
        let mut row: Vec<String> = vec![
            i.to_string(),
            p.step.sweep.name().to_string(),
            p.step.setting.label(),
        ];
        row.extend(p.step.setting.knob_values());
        let min = p.runs.iter().copied().fold(f64::INFINITY, f64::min);
        let max = p.runs.iter().copied().fold(0.0, f64::max);
        row.extend([
            p.settings.model.name().to_string(),
            p.settings.width.to_string(),
            p.settings.height.to_string(),
            study.threads.to_string(),
            p.runs.len().to_string(),
            format!("{:.6}", p.seconds),
            format!("{min:.6}"),
            format!("{max:.6}"),
            r.camera.to_string(),
            r.shadow.to_string(),
            r.reflection.to_string(),
            r.refraction.to_string(),
            r.total().to_string(),
            p.output.stats.rays_saved_by_adc.to_string(),
            p.output.stats.rays_cut_by_max_depth.to_string(),
            p.output.stats.deepest_level.to_string(),
            format!("{:.4}", p.mean_tree_depth()),
            format_value(p.error.rmse),
            format_value(p.error.relmse),
            format_value(p.error.psnr),
            format_value(p.error.flip),
            (reference == Some(i)).to_string(),
            p.pareto.to_string(),
        ]);
        w.write_record(&row)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| io::Error::other(e.to_string()))?;
    String::from_utf8(bytes).map_err(io::Error::other)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
    }

    #[test]
    fn pareto_front_keeps_the_undominated() {
        // (time, error)
        let pts = [
            (1.0, 10.0),
            (2.0, 5.0),
            (3.0, 6.0),
            (4.0, 0.0),
            (2.0, 5.0),
            (0.5, 20.0),
        ];
        assert_eq!(
            pareto_front(&pts),
            [true, true, false, true, true, true],
            "(3, 6) is beaten by (2, 5); equal points both stay"
        );
    }
}
