//! A whole frame: the frame is cut into small tiles that rayon's work stealing hands to the
//! threads; each tile owns its pixels and its statistics, so the hot loop takes no lock, and each
//! pixel's samples depend only on its coordinates and the seed, so the image is the same bits
//! whatever the thread count. Pixels come from `pixel` (fixed AA) or `adaptive`.

use crate::adaptive::render_tile_adaptive;
use crate::block::packet_tile;
use crate::camera::Camera;
use crate::film::{Film, PixelWindow};
use crate::integrator::Tracer;
use crate::pixel::fixed_pixel;
use crate::plan::EffectPlan;
use crate::settings::{AaMode, IntegratorKind, RenderSettings};
use crate::stats::RenderStats;
use crate::world::World;
use illum_math::Rgb;
use rayon::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Tile edge in pixels: small enough that the last tiles do not leave a core idle at the end of
/// a frame, large enough that scheduling costs nothing measurable.
pub const TILE_SIZE: u32 = 16;

/// Optional hooks into a running render.
#[derive(Default, Clone, Copy)]
pub struct Hooks<'a> {
    /// Called after each tile with (pixels done, pixels total).
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// When raised, the render returns early with the unfinished tiles black. Polled before
    /// each tile and, with fixed anti-aliasing, before each pixel (a render with many samples
    /// per pixel stops within a pixel's time); an adaptive tile is polled once, before it
    /// starts, since its pixels share one grid of corner samples.
    pub cancel: Option<&'a AtomicBool>,
}

/// The result of a render.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    pub film: Film,
    pub stats: RenderStats,
    pub plan: EffectPlan,
    /// Wall time of the render alone (not parsing, not writing, not waking the pool's
    /// threads): the effect plan (unless the caller made it: [`render_with_plan`]), the film's
    /// set-up and the tile loop.
    pub seconds: f64,
    pub threads: usize,
    /// Per pool thread (by rayon's thread index), what it did in the tile loop.
    pub thread_times: Vec<ThreadTime>,
    /// False when the render was cancelled: some tiles are black.
    pub complete: bool,
    /// Per tile, whether it was rendered (same order as [`tiles`]).
    pub tiles_done: Vec<bool>,
}

/// What one pool thread did during a render's tile loop: how much of the render it spent in
/// tiles, and when its first and last tiles started and ended, so a 2-thread speed-up below
/// 2× can be told apart as idle threads (scheduling: a late start, an early end) or busy
/// threads that ran slower (interference from the host). Times are seconds from the start of
/// [`RenderOutput::seconds`]; two clock reads per tile, against a tile's 20–60 µs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThreadTime {
    pub tiles: u32,
    pub busy_seconds: f64,
    pub first_tile_start_seconds: f64,
    pub last_tile_end_seconds: f64,
}

/// When one tile was rendered, and by which thread.
#[derive(Clone, Copy, Debug)]
struct TileTime {
    thread: usize,
    start: f64,
    end: f64,
}

/// Sums tile times into per-thread figures for a pool of `threads` threads.
fn thread_times<'a>(threads: usize, tiles: impl Iterator<Item = &'a TileTime>) -> Vec<ThreadTime> {
    let mut out = vec![ThreadTime::default(); threads.max(1)];
    for t in tiles {
        let i = t.thread.min(out.len() - 1);
        let th = &mut out[i];
        if th.tiles == 0 || t.start < th.first_tile_start_seconds {
            th.first_tile_start_seconds = t.start;
        }
        th.last_tile_end_seconds = th.last_tile_end_seconds.max(t.end);
        th.busy_seconds += t.end - t.start;
        th.tiles += 1;
    }
    out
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
/// The plan's reasons name materials by index; [`render_with_names`] names them.
pub fn render(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    hooks: Hooks<'_>,
) -> RenderOutput {
    render_with_names(world, camera, settings, &[], hooks)
}

/// [`render`], with the effect plan's reasons naming materials by `names` (indexed by material
/// id, as [`EffectPlan::with_names`]): the plan is computed once, timed with the render, and
/// returned in [`RenderOutput::plan`] for `--stats` and `illum check` to print.
pub fn render_with_names(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    names: &[String],
    hooks: Hooks<'_>,
) -> RenderOutput {
    let setup_start = Instant::now();
    let plan = EffectPlan::with_names(world, camera, settings, names);
    render_planned(world, camera, settings, plan, setup_start, hooks)
}

/// Renders with a given effect plan instead of the one [`EffectPlan::new`] computes: for
/// counterfactual renders that switch single effects off (`illum compare` attributes what the
/// Whitted render adds to reflection, refraction and transmitted shadows this way). A plan may
/// only switch effects off that [`EffectPlan::new`] switched on; the tracer then traces none of
/// their rays. A plan from [`EffectPlan::with_names`] serves as well: names change only the
/// reasons. The plan is the caller's: the time reported starts with the film's set-up, so it
/// leaves out the plan that [`render`] computes and times (microseconds for the scenes
/// `illum compare` renders, and the same for each of its renders).
pub fn render_with_plan(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    plan: EffectPlan,
    hooks: Hooks<'_>,
) -> RenderOutput {
    render_planned(world, camera, settings, plan, Instant::now(), hooks)
}

/// Wakes the current pool's other threads and keeps them awake until the tile loop starts.
///
/// A pool's idle threads sleep, and waking a halted vCPU of a virtual machine can take
/// milliseconds, a late start of the second thread on a frame of tens of milliseconds; a
/// blocking no-op on every thread does not help, since they fall asleep again before the tiles
/// are queued (docs/performance.md, "Scaling"). So every other thread runs a task that checks
/// in and spins until [`Awake::go`] (the first tile task calls it: the caller, a pool thread,
/// takes the first tile) or a 20 ms cap; this returns once all have checked in (or after a
/// 50 ms cap, should a thread be busy elsewhere). The wake-up is pool start-up, not rendering:
/// like POV-Ray's "Trace Time", [`RenderOutput::seconds`] leaves it out; the whole-process
/// figures in docs/performance.md include it.
fn wake_threads() -> Awake {
    let flag = Arc::new(AtomicBool::new(false));
    // Only from inside a pool (`ThreadPool::install`, as the CLI, `illum study` and the
    // benchmarks render): a caller outside any pool, such as concurrent tests on the global
    // pool, may find the workers busy with other renders, and its tiles are queued for
    // whichever threads are free.
    let Some(me) = rayon::current_thread_index() else {
        flag.store(true, Ordering::Release);
        return Awake { flag };
    };
    let others = rayon::current_num_threads() - 1;
    if others > 0 {
        let arrived = Arc::new(AtomicU64::new(0));
        let (go, count) = (flag.clone(), arrived.clone());
        rayon::spawn_broadcast(move |ctx| {
            if ctx.index() == me {
                return;
            }
            count.fetch_add(1, Ordering::AcqRel);
            let t = Instant::now();
            while !go.load(Ordering::Acquire) && t.elapsed() < Duration::from_millis(20) {
                std::hint::spin_loop();
            }
        });
        let t = Instant::now();
        while arrived.load(Ordering::Acquire) < others as u64
            && t.elapsed() < Duration::from_millis(50)
        {
            std::hint::spin_loop();
        }
    }
    Awake { flag }
}

/// The flag that releases the threads [`wake_threads`] keeps awake.
struct Awake {
    flag: Arc<AtomicBool>,
}

impl Awake {
    fn go(&self) {
        self.flag.store(true, Ordering::Release);
    }
}

impl Drop for Awake {
    /// Releases the threads on every way out of the render.
    fn drop(&mut self) {
        self.go();
    }
}

fn render_planned(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    plan: EffectPlan,
    setup_start: Instant,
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
    let mut pixels = zeroed_pixels(window.area());
    let fw = window.width() as usize;
    let bands = bands(fw, &tile_list, &mut pixels);
    // The clock: set-up, then the tile loop once every thread is awake.
    let setup = setup_start.elapsed();
    let awake = wake_threads();
    let loop_start = Instant::now();
    let elapsed = || (setup + loop_start.elapsed()).as_secs_f64();
    let render_one = |target: &mut TileTarget<'_, '_>| {
        if hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return None;
        }
        let tile = target.tile;
        let tile_start = elapsed();
        let stats = render_tile(&tracer, camera, target, hooks.cancel)?;
        let time = TileTime {
            thread: rayon::current_thread_index().unwrap_or(0),
            start: tile_start,
            end: elapsed(),
        };
        let n = done.fetch_add(tile.area() as u64, Ordering::Relaxed) + tile.area() as u64;
        if let Some(p) = hooks.progress {
            p(n, total);
        }
        Some((stats, time))
    };
    // Bands of tile rows, and in each band one tile per task (`with_max_len(1)`): rayon's
    // adaptive splitting otherwise ends in sequential runs of up to a quarter of the tiles
    // that an idle thread cannot steal (docs/performance.md, "Scaling"). A task costs well
    // under a microsecond against a tile's 20–60 µs. Each band cuts its own rows into tiles
    // (a few kB, freed and reused), so no frame-wide table of row segments takes its page
    // faults before the first tile.
    //
    // Each band merges its tiles' statistics itself, in parallel with the other bands, and
    // hands back only when each tile ran (`None`: cancelled), so no serial gathering of every
    // tile's statistics is left for after the loop.
    let per_band: Vec<(RenderStats, Vec<Option<TileTime>>)> = bands
        .into_par_iter()
        .inspect(|_| awake.go())
        .with_max_len(1)
        .map(|(band_tiles, band)| {
            let mut segments = band_segments(fw, band_tiles, band);
            let mut targets = tile_targets(band_tiles, &mut segments);
            let per_tile: Vec<Option<(RenderStats, TileTime)>> = targets
                .par_iter_mut()
                .with_max_len(1)
                .map(render_one)
                .collect();
            let mut band_stats = RenderStats::with_depth(settings.max_depth);
            let times = per_tile
                .into_iter()
                .map(|r| {
                    r.map(|(tile_stats, time)| {
                        band_stats.merge(&tile_stats);
                        time
                    })
                })
                .collect();
            (band_stats, times)
        })
        .collect();

    let mut stats = RenderStats::with_depth(settings.max_depth);
    for (band_stats, _) in &per_band {
        stats.merge(band_stats);
    }
    let tile_times: Vec<Option<TileTime>> = per_band.into_iter().flat_map(|(_, t)| t).collect();
    let tiles_done: Vec<bool> = tile_times.iter().map(Option::is_some).collect();
    let threads = rayon::current_num_threads();
    let thread_times = thread_times(threads, tile_times.iter().flatten());
    let complete = tiles_done.iter().all(|&d| d);
    RenderOutput {
        film: Film {
            full_width: settings.width,
            full_height: settings.height,
            window,
            pixels,
        },
        stats,
        plan,
        seconds: elapsed(),
        threads,
        thread_times,
        complete,
        tiles_done,
    }
}

/// `n` black pixels from a zeroed allocation (`calloc`: fresh pages the kernel zeroes on first
/// touch), so the film's page faults — about 1,900 for an 800×600 film of 16-byte pixels —
/// happen where the tiles first write, spread over the threads and overlapped with rendering,
/// not in a serial zero fill before the first tile (docs/performance.md, "Scaling").
fn zeroed_pixels(n: usize) -> Vec<Rgb> {
    bytemuck::zeroed_vec(n)
}

/// Where one tile's pixels go: its rows of the film, as disjoint row segments.
struct TileTarget<'s, 'f> {
    tile: PixelWindow,
    rows: &'s mut [&'f mut [Rgb]],
}

/// Splits the row-major film `pixels` (`fw` pixels wide) into bands of tile rows, each with
/// its tiles ([`tiles`]'s row-major order: a band's tiles are consecutive and share their
/// rows).
fn bands<'t, 'f>(
    fw: usize,
    tiles: &'t [PixelWindow],
    pixels: &'f mut [Rgb],
) -> Vec<(&'t [PixelWindow], &'f mut [Rgb])> {
    let mut out = Vec::new();
    let mut rest_tiles = tiles;
    let mut rest_pixels = pixels;
    while let Some(first) = rest_tiles.first() {
        let in_band = rest_tiles.iter().take_while(|t| t.y0 == first.y0).count();
        let (band_tiles, later_tiles) = rest_tiles.split_at(in_band);
        let rows = first.height() as usize * fw;
        let (band, later_pixels) = std::mem::take(&mut rest_pixels).split_at_mut(rows);
        out.push((band_tiles, band));
        rest_tiles = later_tiles;
        rest_pixels = later_pixels;
    }
    out
}

/// Cuts one band of rows (`fw` pixels wide) into the row segments of its tiles, in tile order:
/// each tile's rows are consecutive. With them each tile writes its pixels in place: no
/// per-tile vector, no second frame-sized buffer and no copy into the film afterwards
/// (docs/performance.md, "Scaling").
fn band_segments<'f>(
    fw: usize,
    band_tiles: &[PixelWindow],
    band: &'f mut [Rgb],
) -> Vec<&'f mut [Rgb]> {
    let Some(first) = band_tiles.first() else {
        return Vec::new();
    };
    let band_h = first.height() as usize;
    let mut segments: Vec<&'f mut [Rgb]> = Vec::new();
    segments.resize_with(band_tiles.len() * band_h, Default::default);
    for (r, row) in band.chunks_mut(fw).enumerate() {
        let mut rest_row = row;
        for (j, t) in band_tiles.iter().enumerate() {
            let (seg, tail) = rest_row.split_at_mut(t.width() as usize);
            segments[j * band_h + r] = seg;
            rest_row = tail;
        }
    }
    segments
}

/// Pairs each tile with its rows among [`band_segments`]'s segments.
fn tile_targets<'s, 'f>(
    tiles: &[PixelWindow],
    segments: &'s mut [&'f mut [Rgb]],
) -> Vec<TileTarget<'s, 'f>> {
    let mut targets = Vec::with_capacity(tiles.len());
    let mut rest = segments;
    for &tile in tiles {
        let (rows, tail) = std::mem::take(&mut rest).split_at_mut(tile.height() as usize);
        targets.push(TileTarget { tile, rows });
        rest = tail;
    }
    targets
}

/// Renders one tile into its rows of the film; `None` when `cancel` was raised before the
/// tile was finished, and then the tile's pixels are black again (see [`Hooks::cancel`] for
/// how often it is polled).
fn render_tile(
    tracer: &Tracer<'_>,
    camera: &Camera,
    target: &mut TileTarget<'_, '_>,
    cancel: Option<&AtomicBool>,
) -> Option<RenderStats> {
    let s = tracer.settings;
    let tile = target.tile;
    let tw = tile.width() as usize;
    let mut stats = RenderStats::with_depth(s.max_depth);
    // The path tracer and a lens take fixed samples only (the plan says why).
    if tracer.plan.supersampling
        && s.aa == AaMode::Adaptive
        && s.integrator != IntegratorKind::Path
        && camera.lens().is_none()
    {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return None;
        }
        // The corner grid is the tile's: it renders into its own buffer, copied once.
        let pixels = render_tile_adaptive(tracer, camera, tile, &mut stats);
        for (row, src) in target.rows.iter_mut().zip(pixels.chunks_exact(tw)) {
            row.copy_from_slice(src);
        }
        return Some(stats);
    }
    // The plan keeps one sample per pixel when more cannot change the image.
    let (spp, range) = if tracer.plan.supersampling {
        (s.spp.max(1), s.samples())
    } else {
        (1, 0..1)
    };
    // Packets only pay where the accelerator traces them (a few spheres are tested in a row).
    if spp == 1
        && range == (0..1)
        && camera.lens().is_none()
        && s.integrator != IntegratorKind::Path
        && tracer.world.accel.traces_packets()
    {
        return packet_tile(tracer, camera, (tile, target.rows), cancel, stats);
    }
    for (j, y) in (tile.y0..tile.y1).enumerate() {
        for (i, x) in (tile.x0..tile.x1).enumerate() {
            // One relaxed load per pixel, nothing next to the samples.
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                // A cancelled tile stays black, as if never started.
                for row in &mut target.rows[..=j] {
                    row.fill(Rgb::ZERO);
                }
                return None;
            }
            target.rows[j][i] = fixed_pixel(tracer, camera, (x, y), spp, range.clone(), &mut stats);
        }
    }
    Some(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pixel value naming its frame coordinates.
    fn mark(x: u32, y: u32) -> Rgb {
        Rgb::new(x as f32, y as f32, 1.0)
    }

    #[test]
    fn tiles_write_their_pixels_in_place_at_the_right_film_positions() {
        // A crop window whose edges are not multiples of the tile size.
        let window = PixelWindow {
            x0: 3,
            y0: 5,
            x1: 50,
            y1: 41,
        };
        let tile_list = tiles(window);
        let fw = window.width() as usize;
        let mut pixels = zeroed_pixels(window.area());
        let mut written = 0;
        for (band_tiles, band) in bands(fw, &tile_list, &mut pixels) {
            let mut segments = band_segments(fw, band_tiles, band);
            for target in tile_targets(band_tiles, &mut segments) {
                let t = target.tile;
                assert_eq!(target.rows.len(), t.height() as usize);
                for (j, row) in target.rows.iter_mut().enumerate() {
                    assert_eq!(row.len(), t.width() as usize);
                    for (i, p) in row.iter_mut().enumerate() {
                        assert_eq!(*p, Rgb::ZERO, "written twice");
                        *p = mark(t.x0 + i as u32, t.y0 + j as u32);
                        written += 1;
                    }
                }
            }
        }
        assert_eq!(written, window.area());
        for y in window.y0..window.y1 {
            for x in window.x0..window.x1 {
                let k = (y - window.y0) as usize * fw + (x - window.x0) as usize;
                assert_eq!(pixels[k], mark(x, y), "pixel ({x},{y})");
            }
        }
    }

    #[test]
    fn thread_times_add_up_per_thread() {
        let t = |thread, start, end| TileTime { thread, start, end };
        let times = [
            t(1, 0.5, 1.0),
            t(0, 0.25, 0.5),
            t(1, 0.125, 0.25),
            t(0, 1.0, 2.0),
        ];
        let got = thread_times(2, times.iter());
        assert_eq!(
            got,
            vec![
                ThreadTime {
                    tiles: 2,
                    busy_seconds: 1.25,
                    first_tile_start_seconds: 0.25,
                    last_tile_end_seconds: 2.0,
                },
                ThreadTime {
                    tiles: 2,
                    busy_seconds: 0.625,
                    first_tile_start_seconds: 0.125,
                    last_tile_end_seconds: 1.0,
                },
            ]
        );
        // A thread that rendered no tile reports zeros.
        assert_eq!(thread_times(3, times[..1].iter())[2], ThreadTime::default());
    }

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
