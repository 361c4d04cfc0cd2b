//! The render loop: the frame is cut into small tiles that rayon's work stealing hands to the
//! threads; each tile owns its pixels and its statistics, so the hot loop takes no lock, and each
//! pixel's samples depend only on its coordinates and the seed, so the image is the same bits
//! whatever the thread count.

use crate::camera::Camera;
use crate::film::{Film, PixelWindow};
use crate::integrator::Tracer;
use crate::plan::EffectPlan;
use crate::sampler::{PixelRng, sample_offset};
use crate::stats::RenderStats;
use crate::world::{AaMode, RenderSettings, World};
use illum_math::Rgb;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Tile edge in pixels: small enough that the last tiles do not leave a core idle at the end of
/// a frame, large enough that scheduling costs nothing measurable.
pub const TILE_SIZE: u32 = 16;

/// Optional hooks into a running render.
#[derive(Default, Clone, Copy)]
pub struct Hooks<'a> {
    /// Called after each tile with (pixels done, pixels total).
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// When set, tiles not yet started are skipped and the render returns early.
    pub cancel: Option<&'a AtomicBool>,
}

/// The result of a render.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    pub film: Film,
    pub stats: RenderStats,
    pub plan: EffectPlan,
    /// Wall time of the render loop alone (not parsing, not writing).
    pub seconds: f64,
    pub threads: usize,
    /// False when the render was cancelled: some tiles are black.
    pub complete: bool,
    /// Per tile, whether it was rendered (same order as [`tiles`]).
    pub tiles_done: Vec<bool>,
}

/// The tiles covering `window`, row-major.
pub fn tiles(window: PixelWindow) -> Vec<PixelWindow> {
    let mut out = Vec::new();
    let mut y0 = window.y0;
    while y0 < window.y1 {
        let y1 = (y0 + TILE_SIZE).min(window.y1);
        let mut x0 = window.x0;
        while x0 < window.x1 {
            let x1 = (x0 + TILE_SIZE).min(window.x1);
            out.push(PixelWindow { x0, y0, x1, y1 });
            x0 = x1;
        }
        y0 = y1;
    }
    out
}

/// Renders on the current rayon pool (wrap in `ThreadPool::install` to choose the thread count).
pub fn render(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    hooks: Hooks<'_>,
) -> RenderOutput {
    let start = Instant::now();
    let plan = EffectPlan::new(world, camera, settings);
    render_planned(world, camera, settings, plan, start, hooks)
}

/// Renders with a given effect plan instead of the one [`EffectPlan::new`] computes: for
/// counterfactual renders that switch single effects off (`illum compare` attributes what the
/// Whitted render adds to reflection, refraction and transmitted shadows this way). A plan may
/// only switch effects off that [`EffectPlan::new`] switched on; the tracer then traces none of
/// their rays. The time reported includes computing the plan, as in [`render`].
pub fn render_with_plan(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    plan: EffectPlan,
    hooks: Hooks<'_>,
) -> RenderOutput {
    render_planned(world, camera, settings, plan, Instant::now(), hooks)
}

fn render_planned(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    plan: EffectPlan,
    start: Instant,
    hooks: Hooks<'_>,
) -> RenderOutput {
    let tracer = Tracer {
        world,
        settings,
        plan: &plan,
    };
    let window = settings.window();
    let tile_list = tiles(window);
    let total = window.area() as u64;
    let done = AtomicU64::new(0);
    let results: Vec<Option<(Vec<Rgb>, RenderStats)>> = tile_list
        .par_iter()
        .map(|tile| {
            if hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return None;
            }
            let r = render_tile(&tracer, camera, *tile, hooks.cancel)?;
            let n = done.fetch_add(tile.area() as u64, Ordering::Relaxed) + tile.area() as u64;
            if let Some(p) = hooks.progress {
                p(n, total);
            }
            Some(r)
        })
        .collect();

    let mut stats = RenderStats::with_depth(settings.max_depth);
    let mut tiles_done = Vec::with_capacity(results.len());
    for result in &results {
        tiles_done.push(result.is_some());
        if let Some((_, tile_stats)) = result {
            stats.merge(tile_stats);
        }
    }
    let film = assemble_film(settings, window, &tile_list, &results);
    let complete = tiles_done.iter().all(|&d| d);
    RenderOutput {
        film,
        stats,
        plan,
        seconds: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
        complete,
        tiles_done,
    }
}

/// Copies the tiles into a film, in parallel by rows of tiles: the copy (and the first touch
/// of the film's pages) is memory-bound work a single thread would do after the parallel part,
/// about 2 ms of a 25 ms 800×600 render — enough on its own to cap a 2-thread speed-up below
/// 1.9×. `tiles` is [`tiles`]'s row-major order, so row of tiles `b` is
/// `tiles[b·nx..(b+1)·nx]`; cancelled tiles stay black.
fn assemble_film(
    settings: &RenderSettings,
    window: PixelWindow,
    tiles: &[PixelWindow],
    results: &[Option<(Vec<Rgb>, RenderStats)>],
) -> Film {
    let fw = window.width() as usize;
    let nx = (window.width()).div_ceil(TILE_SIZE) as usize;
    let band = fw * TILE_SIZE as usize;
    let mut pixels = Vec::with_capacity(window.area());
    (0..window.area())
        .into_par_iter()
        .with_min_len(band)
        .map(|_| Rgb::ZERO)
        .collect_into_vec(&mut pixels);
    pixels
        .par_chunks_mut(band)
        .enumerate()
        .for_each(|(b, dst)| {
            for k in b * nx..((b + 1) * nx).min(tiles.len()) {
                let (tile, Some((src, _))) = (tiles[k], &results[k]) else {
                    continue;
                };
                let tw = tile.width() as usize;
                let x = (tile.x0 - window.x0) as usize;
                for (row, chunk) in src.chunks_exact(tw).enumerate() {
                    dst[row * fw + x..row * fw + x + tw].copy_from_slice(chunk);
                }
            }
        });
    Film {
        full_width: settings.width,
        full_height: settings.height,
        window,
        pixels,
    }
}

/// Renders one tile; `None` when `cancel` was raised before the tile was finished. The flag is
/// polled once per pixel (one relaxed load, nothing next to the samples), so a render with many
/// samples per pixel still stops within a pixel's time of Ctrl-C, not a tile's.
fn render_tile(
    tracer: &Tracer<'_>,
    camera: &Camera,
    tile: PixelWindow,
    cancel: Option<&AtomicBool>,
) -> Option<(Vec<Rgb>, RenderStats)> {
    let s = tracer.settings;
    let mut stats = RenderStats::with_depth(s.max_depth);
    if tracer.plan.supersampling && s.aa == AaMode::Adaptive {
        // Adaptive tiles are checked for cancellation once, before they start.
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return None;
        }
        let pixels = crate::adaptive::render_tile_adaptive(tracer, camera, tile, &mut stats);
        return Some((pixels, stats));
    }
    let mut pixels = Vec::with_capacity(tile.area());
    // The plan keeps one sample per pixel when more cannot change the image.
    let spp = if tracer.plan.supersampling {
        s.spp.max(1)
    } else {
        1
    };
    let inv_spp = 1.0 / spp as f32;
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return None;
            }
            let mut rng = PixelRng::new(x, y, s.seed);
            let mut sum = Rgb::ZERO;
            for i in 0..spp {
                let (dx, dy) = sample_offset(i, spp, &mut rng);
                sum += sample(tracer, camera, x as f32 + dx, y as f32 + dy, &mut stats);
            }
            pixels.push(sum * inv_spp);
        }
    }
    Some((pixels, stats))
}

/// One camera sample at film position `(fx, fy)`: never NaN or infinite.
#[inline]
pub(crate) fn sample(
    tracer: &Tracer<'_>,
    camera: &Camera,
    fx: f32,
    fy: f32,
    stats: &mut RenderStats,
) -> Rgb {
    let s = tracer.settings;
    stats.samples += 1;
    let Some(ray) = camera.ray(fx, fy, s.width, s.height) else {
        stats.nonfinite_samples += 1;
        return Rgb::ZERO;
    };
    stats.rays.camera += 1;
    let mut deepest = 0;
    let value = tracer.radiance(&ray, 0, Rgb::ONE, stats, &mut deepest);
    stats.record_tree_depth(deepest);
    // Last line of defence (pbrt-v4 does the same per camera sample): count and replace.
    if value.is_finite() {
        value
    } else {
        stats.nonfinite_samples += 1;
        Rgb::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_window_exactly_once() {
        let w = PixelWindow {
            x0: 3,
            y0: 5,
            x1: 50,
            y1: 41,
        };
        let mut count = vec![0u8; 64 * 64];
        for t in tiles(w) {
            assert!(t.width() <= TILE_SIZE && t.height() <= TILE_SIZE);
            for y in t.y0..t.y1 {
                for x in t.x0..t.x1 {
                    count[(y * 64 + x) as usize] += 1;
                }
            }
        }
        for y in 0..64 {
            for x in 0..64 {
                let inside = (3..50).contains(&x) && (5..41).contains(&y);
                assert_eq!(count[y * 64 + x], u8::from(inside), "pixel ({x},{y})");
            }
        }
    }
}
