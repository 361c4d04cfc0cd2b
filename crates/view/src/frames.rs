//! The render loop, on the state of [`crate::live`].
//!
//! While the camera moves, the local model renders at a resolution scaled down until a frame
//! takes under [`DRAG_FRAME_SECONDS`]; once it rests for [`STILL_AFTER`], the local model at
//! full resolution, then the chosen integrator in sample slices (`RenderSettings::sample_range`:
//! each sample depends only on pixel, index and seed, so slices weighted by their counts are
//! the full render) accumulated until the target sample count. Any change raises the render's
//! cancel flag and starts over; one thread renders, on one pool, for the whole session.

use crate::live::{Control, SWITCHES, Shared, ViewState, lock, planned, switch_off};
use crate::orbit::Orbit;
use crate::source::Source;
use illum_render::{
    AaMode, Camera, EffectPlan, Film, Hooks, IntegratorKind, RenderOutput, RenderSettings,
    render_with_plan,
};
use illum_study::metrics::{ImageRef, relmse};
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tungstenite::Bytes;

/// The camera counts as resting this long after its last move.
pub const STILL_AFTER: Duration = Duration::from_millis(150);
/// A frame while dragging should take at most this (render and encoding): 30 frames a second
/// with room for the page.
pub const DRAG_FRAME_SECONDS: f64 = 0.025;
/// Steps of the resolution while dragging: step k divides each side by 2^(k/2), so each step
/// halves the pixel count, down to an eighth of each side at the last.
const DRAG_STEPS: i32 = 6;
/// The path tracer accumulates up to this many samples per pixel (or the scene's `spp`, when
/// larger).
pub const PATH_TARGET_SPP: u32 = 256;
/// A slice of samples should take about this long, so a change is answered within it.
const SLICE_SECONDS: f64 = 0.25;

/// What the loop does next.
enum Step {
    Wait(Option<Duration>),
    Drag,
    Still,
}

/// A still view's accumulation so far.
struct Progress {
    generation: u64,
    preview_done: bool,
    sum: Vec<[f64; 3]>,
    done: u32,
    slice: u32,
    finished: bool,
}

/// The path render at its target, for the error of the other images of the same view.
struct Reference {
    key: String,
    film: Film,
    label: String,
}

/// A snapshot of what to render.
struct Job {
    generation: u64,
    home: Orbit,
    source: Arc<Source>,
    view: ViewState,
    scene_version: u64,
}

pub fn render_loop(shared: &Shared, pool: &rayon::ThreadPool) {
    let mut progress: Option<Progress> = None;
    let mut drag_generation = 0u64;
    let mut drag_step = 0i32;
    let mut reference: Option<Reference> = None;
    let mut frame_id = 0u64;
    let mut plan_cache: Option<PlanFigures> = None;
    loop {
        let (job, step) = {
            let mut c = lock(&shared.control);
            loop {
                if shared.stop.load(Ordering::SeqCst) {
                    return;
                }
                let step = next_step(&c, &progress, drag_generation);
                match step {
                    Step::Wait(t) => {
                        let t = t.unwrap_or(Duration::from_millis(200));
                        c = shared
                            .wake
                            .wait_timeout(c, t)
                            .map_or_else(|e| e.into_inner().0, |r| r.0);
                    }
                    step => {
                        shared.cancel.store(false, Ordering::SeqCst);
                        let job = Job {
                            generation: c.generation,
                            home: c.home,
                            source: c.source.clone(),
                            view: c.view.clone(),
                            scene_version: c.scene_version,
                        };
                        break (job, step);
                    }
                }
            }
        };
        let frame = match step {
            Step::Drag => {
                drag_generation = job.generation;
                let t = Instant::now();
                let side = |n: u32| {
                    ((f64::from(n) * 0.5f64.powf(f64::from(drag_step) / 2.0)).round() as u32).max(1)
                };
                let (w, h) = (side(shared.width), side(shared.height));
                let s = quick_settings(&job, w, h);
                let out = render(pool, &job, &s, None);
                let png = encode(&out.film);
                let seconds = t.elapsed().as_secs_f64();
                // Half the pixels when a frame is slow, twice when it is quick; a step changes
                // the time by about 2×, inside the 2.5× between the two thresholds, so the size
                // settles instead of flipping between two.
                if seconds > DRAG_FRAME_SECONDS && drag_step < DRAG_STEPS {
                    drag_step += 1;
                } else if seconds < 0.4 * DRAG_FRAME_SECONDS && drag_step > 0 {
                    drag_step -= 1;
                }
                Some((out, png, "moving", 1, 1, None))
            }
            Step::Still => still(shared, pool, &job, &mut progress, &mut reference),
            Step::Wait(_) => None,
        };
        let Some((out, png, stage, done, target, error)) = frame else {
            continue;
        };
        frame_id += 1;
        let plan = plan_figures(&job, shared, target, stage == "moving", &mut plan_cache);
        let meta = figures(
            frame_id, &job, &out, stage, done, target, error, plan, shared,
        );
        *lock(&shared.latest) = Some(crate::live::Frame {
            id: frame_id,
            meta,
            png: Bytes::from(png),
            camera: job.vectors(),
        });
    }
}

impl Job {
    /// (eye, look_at, up) of [`Job::camera`], as the scene file writes them.
    fn vectors(&self) -> (illum_math::Vec3A, illum_math::Vec3A, illum_math::Vec3A) {
        let o = &self.view.orbit;
        if *o == self.home {
            let s = &self.source;
            (s.loaded.scene.camera.eye, s.look_at, s.up)
        } else {
            (o.eye(), o.target, o.up)
        }
    }

    /// The scene file's own camera until the view moves (the orbit's round trip through angles
    /// is exact only to rounding), so the unmoved view renders what `illum render` renders.
    fn camera(&self) -> Camera {
        let base = self.source.loaded.scene.camera;
        if self.view.orbit == self.home {
            base
        } else {
            self.view.orbit.camera(&base)
        }
    }
}

fn next_step(c: &Control, progress: &Option<Progress>, drag_generation: u64) -> Step {
    if let Some(t) = c.last_move {
        let since = t.elapsed();
        if since < STILL_AFTER {
            if drag_generation == c.generation {
                return Step::Wait(Some(STILL_AFTER - since));
            }
            return Step::Drag;
        }
    }
    match progress {
        Some(p) if p.generation == c.generation && p.finished => Step::Wait(None),
        _ => Step::Still,
    }
}

/// The render settings of `job` at `w × h`.
fn settings(
    job: &Job,
    w: u32,
    h: u32,
    integrator: IntegratorKind,
    spp: u32,
    range: Option<(u32, u32)>,
) -> RenderSettings {
    let mut s = job.source.loaded.scene.settings;
    s.width = w;
    s.height = h;
    s.window = None;
    s.integrator = integrator;
    s.model = job.view.model;
    s.spp = spp;
    s.sample_range = range;
    s
}

/// The local model at one sample per pixel (the pixel centre), fixed anti-aliasing: the
/// frames while the camera moves and the full-resolution preview.
fn quick_settings(job: &Job, w: u32, h: u32) -> RenderSettings {
    let mut s = settings(job, w, h, IntegratorKind::Local, 1, None);
    s.aa = AaMode::Fixed;
    s
}

fn plan_of(job: &Job, camera: &Camera, s: &RenderSettings) -> EffectPlan {
    let scene = &job.source.loaded.scene;
    let mut plan =
        EffectPlan::with_names(&scene.world, camera, s, &job.source.loaded.material_names);
    for name in &job.view.off {
        switch_off(&mut plan, name);
    }
    plan
}

fn render(
    pool: &rayon::ThreadPool,
    job: &Job,
    s: &RenderSettings,
    cancel: Option<&AtomicBool>,
) -> RenderOutput {
    let scene = &job.source.loaded.scene;
    let camera = job.camera();
    let plan = plan_of(job, &camera, s);
    pool.install(|| {
        render_with_plan(
            &scene.world,
            &camera,
            s,
            plan,
            Hooks {
                progress: None,
                cancel,
            },
        )
    })
}

/// PNG with fast compression and the Sub filter: a 640×360 frame encodes in milliseconds.
pub fn encode(film: &Film) -> Vec<u8> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let bytes = illum_render::output::film_to_srgb8(film);
    let mut out = Vec::with_capacity(bytes.len() / 4);
    let enc = PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub);
    // Writing into a Vec fails only on a size mismatch, which film_to_srgb8 rules out.
    let _ = enc.write_image(
        &bytes,
        film.width(),
        film.height(),
        image::ExtendedColorType::Rgb8,
    );
    out
}

type Rendered = (
    RenderOutput,
    Vec<u8>,
    &'static str,
    u32,
    u32,
    Option<(f64, String)>,
);

/// One step of a still view: the local preview, then the next slice of the chosen integrator.
fn still(
    shared: &Shared,
    pool: &rayon::ThreadPool,
    job: &Job,
    progress: &mut Option<Progress>,
    reference: &mut Option<Reference>,
) -> Option<Rendered> {
    let (w, h) = (shared.width, shared.height);
    let scene_settings = job.source.loaded.scene.settings;
    let kind = job.view.integrator;
    let p = match progress {
        Some(p) if p.generation == job.generation => p,
        _ => progress.insert(Progress {
            generation: job.generation,
            preview_done: kind == IntegratorKind::Local,
            sum: vec![[0.0; 3]; (w * h) as usize],
            done: 0,
            slice: 1,
            finished: false,
        }),
    };
    let cancel = Some(&shared.cancel);
    if !p.preview_done {
        let s = quick_settings(job, w, h);
        let out = render(pool, job, &s, cancel);
        if !out.complete {
            return None;
        }
        p.preview_done = true;
        let png = encode(&out.film);
        return Some((out, png, "preview", 1, 1, None));
    }
    let adaptive = scene_settings.aa == AaMode::Adaptive && kind != IntegratorKind::Path;
    let target = match kind {
        IntegratorKind::Path => scene_settings.spp.max(PATH_TARGET_SPP),
        _ => scene_settings.spp.max(1),
    };
    let t = Instant::now();
    let (out, n) = if adaptive {
        let s = settings(job, w, h, kind, target, None);
        (render(pool, job, &s, cancel), target)
    } else {
        let n = p.slice.min(target - p.done);
        let s = settings(job, w, h, kind, target, Some((p.done, p.done + n)));
        (render(pool, job, &s, cancel), n)
    };
    if !out.complete {
        return None;
    }
    if t.elapsed().as_secs_f64() < SLICE_SECONDS / 2.0 {
        p.slice = (p.slice * 2).min(1024);
    }
    let weight = f64::from(n);
    for (s, px) in p.sum.iter_mut().zip(&out.film.pixels) {
        s[0] += weight * f64::from(px.x);
        s[1] += weight * f64::from(px.y);
        s[2] += weight * f64::from(px.z);
    }
    p.done += n;
    p.finished = p.done >= target || adaptive;
    let total = f64::from(p.done);
    let mut film = out.film.clone();
    for (px, s) in film.pixels.iter_mut().zip(&p.sum) {
        *px = illum_math::Rgb::new(
            (s[0] / total) as f32,
            (s[1] / total) as f32,
            (s[2] / total) as f32,
        );
    }
    let key = reference_key(job);
    if kind == IntegratorKind::Path && p.finished {
        *reference = Some(Reference {
            key: key.clone(),
            film: film.clone(),
            label: format!("path, {} spp", p.done),
        });
    }
    let error = reference.as_ref().filter(|r| r.key == key).map(|r| {
        let e = relmse(&ImageRef::of_film(&film), &ImageRef::of_film(&r.film));
        (e, r.label.clone())
    });
    let png = encode(&film);
    let stage = if p.finished { "done" } else { "refining" };
    let (done, out) = (p.done, RenderOutput { film, ..out });
    Some((out, png, stage, done, target, error))
}

/// What makes two views the same image up to the integrator: camera, model, switches, scene.
fn reference_key(job: &Job) -> String {
    let o = &job.view.orbit;
    format!(
        "{:?} {:?} {:?} {:?} {:?} {}",
        o.eye(),
        o.target,
        job.view.model,
        job.view.off,
        Arc::as_ptr(&job.source),
        job.scene_version
    )
}

/// The plan of the chosen integrator on the full frame as the page lists it: the switches
/// (effects it turned on, and whether the page turned them off) and every decision.
struct PlanFigures {
    key: String,
    switches: Value,
    decisions: Value,
}

/// The plan's figures for `job`; while the camera moves, those of the last frame with the same
/// integrator, model, switches and scene (the plan's proofs can take milliseconds on a large
/// mesh, a frame's budget).
fn plan_figures<'a>(
    job: &Job,
    shared: &Shared,
    target: u32,
    moving: bool,
    cache: &'a mut Option<PlanFigures>,
) -> &'a PlanFigures {
    let key = format!(
        "{:?} {:?} {:?} {:?} {}",
        job.view.integrator,
        job.view.model,
        job.view.off,
        Arc::as_ptr(&job.source),
        job.scene_version
    );
    if !(moving && cache.as_ref().is_some_and(|c| c.key == key)) {
        *cache = None;
    }
    cache.get_or_insert_with(|| {
        let full = settings(
            job,
            shared.width,
            shared.height,
            job.view.integrator,
            target,
            None,
        );
        let plan = EffectPlan::with_names(
            &job.source.loaded.scene.world,
            &job.camera(),
            &full,
            &job.source.loaded.material_names,
        );
        let switches: Vec<Value> = SWITCHES
            .iter()
            .filter(|n| planned(&plan, n))
            .map(|n| json!({"name": n, "on": !job.view.off.iter().any(|o| o == n)}))
            .collect();
        let decisions: Vec<Value> = plan
            .decisions
            .iter()
            .map(|d| json!({"effect": d.effect, "enabled": d.enabled, "reason": d.reason}))
            .collect();
        PlanFigures {
            key,
            switches: Value::from(switches),
            decisions: Value::from(decisions),
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn figures(
    id: u64,
    job: &Job,
    out: &RenderOutput,
    stage: &str,
    done: u32,
    target: u32,
    error: Option<(f64, String)>,
    plan: &PlanFigures,
    shared: &Shared,
) -> String {
    let rays = out.stats.rays.total();
    let seconds = out.seconds.max(1e-9);
    let (eye, look_at, up) = job.vectors();
    let v3 = |v: illum_math::Vec3A| [v.x, v.y, v.z];
    json!({
        "type": "frame",
        "id": id,
        "width": out.film.width(),
        "height": out.film.height(),
        "full_width": shared.width,
        "full_height": shared.height,
        "stage": stage,
        "integrator": if stage == "moving" || stage == "preview" { "local" } else { job.view.integrator.name() },
        "chosen_integrator": job.view.integrator.name(),
        "model": job.view.model.name(),
        "spp": done,
        "target_spp": target,
        "render_ms": out.seconds * 1e3,
        "rays": rays,
        "rays_per_second": rays as f64 / seconds,
        "error": error.as_ref().map(|e| json!({"relmse": e.0, "against": e.1})),
        "scene_version": job.scene_version,
        "camera": {"eye": v3(eye), "look_at": v3(look_at), "up": v3(up)},
        "switches": plan.switches,
        "decisions": plan.decisions,
    })
    .to_string()
}
