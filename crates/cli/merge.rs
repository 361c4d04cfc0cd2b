//! `illum merge TILES… -o OUT`: assemble tile EXRs into the frame.
//!
//! Before a pixel is copied, the tiles must prove they belong together: the same display window
//! (frame size), the same `illum:*` settings (scene name and hash, integrator, model, spp, depth,
//! seed, …; see `illum_render::exr_header`), and data windows that cover the frame exactly once — no gap,
//! no overlap. The merged header carries the shared settings and the tiles' statistics combined,
//! which are exactly the statistics of a full render: every count is per pixel.

use crate::args::ToneArgs;
use crate::failure::Failure;
use clap::Args;
use illum_render::exr_header::{PER_FILE, combine, combine_rule};
use illum_render::output::{ExrImage, ImageFormat, read_exr, write_exr, write_png_toned};
use illum_render::{Film, PixelWindow, Tone, ToneCurve};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct MergeArgs {
    /// Tile EXRs written by `illum render --tile I/N` or `--crop` (any order)
    #[arg(required = true, num_args = 1..)]
    pub tiles: Vec<PathBuf>,
    /// Merged image: .exr (linear float, with the combined header) or .png (8-bit sRGB, after
    /// the exposure and tone curve the tiles' headers record, or the flags below)
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub tone: ToneArgs,
}

/// The PNG display transform: the flags, else what the merged header records
/// (`illum:exposure`, `illum:tonemap`), else none.
fn tone(a: &ToneArgs, attributes: &[(String, String)]) -> Tone {
    let get = |k: &str| {
        attributes
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    };
    let exposure = a
        .exposure
        .or_else(|| get("illum:exposure").and_then(|v| v.parse().ok()))
        .unwrap_or(0.0);
    let curve = a
        .tonemap
        .map(|t| t.curve())
        .or_else(|| get("illum:tonemap").and_then(ToneCurve::from_name))
        .unwrap_or_default();
    Tone::new(exposure, curve)
}

fn describe(w: &PixelWindow) -> String {
    format!("x {}..{}, y {}..{}", w.x0, w.x1, w.y0, w.y1)
}

fn read_tile(path: &Path) -> Result<ExrImage, Failure> {
    let meta = std::fs::metadata(path)
        .map_err(|e| Failure::input(format!("{}: cannot read the tile: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(Failure::input(format!(
            "{}: not a regular file",
            path.display()
        )));
    }
    let tile = read_exr(path).map_err(|e| {
        Failure::input(format!(
            "{}: not a readable RGB EXR tile: {e}",
            path.display()
        ))
    })?;
    if !tile.attributes.iter().any(|(k, _)| k == "illum:scene_hash") {
        return Err(Failure::input(format!(
            "{}: not an illum tile (its header has no illum:scene_hash)",
            path.display()
        )));
    }
    if let Some((_, v)) = tile.attributes.iter().find(|(k, _)| k == "illum:partial") {
        return Err(Failure::input(format!(
            "{}: a partial render of an interrupted job ({v}); render this tile again",
            path.display()
        )));
    }
    Ok(tile)
}

/// The merged header: settings checked equal across tiles, statistics combined.
fn merge_headers(tiles: &[(PathBuf, ExrImage)]) -> Result<Vec<(String, String)>, Failure> {
    let (first_path, first) = &tiles[0];
    let keep = |k: &str| !PER_FILE.contains(&k);
    let keys = |t: &ExrImage| -> Vec<String> {
        t.attributes
            .iter()
            .map(|(k, _)| k.clone())
            .filter(|k| keep(k))
            .collect()
    };
    let mut merged: Vec<(String, String)> = first
        .attributes
        .iter()
        .filter(|(k, _)| keep(k))
        .cloned()
        .collect();
    for (path, tile) in &tiles[1..] {
        if keys(tile) != keys(first) {
            let a = keys(first);
            let b = keys(tile);
            let odd = a
                .iter()
                .find(|k| !b.contains(k))
                .or_else(|| b.iter().find(|k| !a.contains(k)))
                .cloned()
                .unwrap_or_default();
            return Err(Failure::input(format!(
                "{} and {}: the headers differ (attribute {odd} is in one only): the tiles come \
                 from different illum versions or settings",
                first_path.display(),
                path.display()
            )));
        }
        for ((key, value), (_, other)) in merged
            .iter_mut()
            .zip(tile.attributes.iter().filter(|(k, _)| keep(k)))
        {
            match combine_rule(key) {
                Some(rule) => {
                    *value = combine(rule, value, other).ok_or_else(|| {
                        Failure::input(format!(
                            "{}: statistic {key} = {other:?} cannot be combined",
                            path.display()
                        ))
                    })?;
                }
                None if value != other => {
                    let original = first
                        .attributes
                        .iter()
                        .find(|(k, _)| k == key)
                        .map(|(_, v)| v.as_str())
                        .unwrap_or("");
                    return Err(Failure::input(format!(
                        "{} and {}: not tiles of the same render: {key} is {original:?} in one \
                         and {other:?} in the other (tiles must come from the same scene and \
                         settings)",
                        first_path.display(),
                        path.display()
                    )));
                }
                None => {}
            }
        }
    }
    Ok(merged)
}

/// Checks that the windows cover `width × height` exactly once.
fn check_cover(tiles: &[(PathBuf, ExrImage)], width: u32, height: u32) -> Result<(), Failure> {
    for (i, (pa, a)) in tiles.iter().enumerate() {
        for (pb, b) in &tiles[i + 1..] {
            let (wa, wb) = (a.film.window, b.film.window);
            let x0 = wa.x0.max(wb.x0);
            let x1 = wa.x1.min(wb.x1);
            let y0 = wa.y0.max(wb.y0);
            let y1 = wa.y1.min(wb.y1);
            if x0 < x1 && y0 < y1 {
                return Err(Failure::input(format!(
                    "{} ({}) and {} ({}) overlap in {}: each pixel must come from exactly one tile",
                    pa.display(),
                    describe(&wa),
                    pb.display(),
                    describe(&wb),
                    describe(&PixelWindow { x0, y0, x1, y1 })
                )));
            }
        }
    }
    let covered: u64 = tiles.iter().map(|(_, t)| t.film.window.area() as u64).sum();
    let frame = u64::from(width) * u64::from(height);
    if covered != frame {
        // No overlaps and every window inside the frame: some pixel is missing. Find the first
        // (row-major) to name it.
        let missing = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .find(|&(x, y)| {
                !tiles.iter().any(|(_, t)| {
                    let w = t.film.window;
                    (w.x0..w.x1).contains(&x) && (w.y0..w.y1).contains(&y)
                })
            });
        let at = missing.map_or(String::new(), |(x, y)| {
            format!(", e.g. pixel ({x}, {y}) is in no tile")
        });
        return Err(Failure::input(format!(
            "the tiles cover {covered} of the {frame} pixels of the {width}×{height} frame{at}: a \
             tile is missing"
        )));
    }
    Ok(())
}

pub fn run(a: &MergeArgs) -> Result<(), Failure> {
    let format = crate::output::check_image(&a.output)?;
    let mut tiles = Vec::with_capacity(a.tiles.len());
    for path in &a.tiles {
        if a.tiles.iter().filter(|p| *p == path).count() > 1 {
            return Err(Failure::input(format!("{}: given twice", path.display())));
        }
        tiles.push((path.clone(), read_tile(path)?));
    }
    let (first_path, first) = &tiles[0];
    let (width, height) = (first.film.full_width, first.film.full_height);
    for (path, t) in &tiles[1..] {
        if (t.film.full_width, t.film.full_height) != (width, height) {
            return Err(Failure::input(format!(
                "{} is a tile of a {}×{} frame but {} of a {width}×{height} frame",
                path.display(),
                t.film.full_width,
                t.film.full_height,
                first_path.display()
            )));
        }
    }
    // The settings first, whatever samples each tile holds (headers only, no pixels).
    merge_headers(&crate::samples::headers_only(&tiles))?;
    // Each sample slice is assembled from its tiles, then the slices are added.
    let mut frames = Vec::new();
    for (range, group) in crate::samples::group_by_range(tiles)? {
        let attributes = merge_headers(&group)?;
        check_cover(&group, width, height)?;
        let mut film = Film::new(width, height, PixelWindow::full(width, height));
        for (_, t) in &group {
            let w = t.film.window;
            let tw = w.width() as usize;
            for (row, chunk) in t.film.pixels.chunks_exact(tw).enumerate() {
                let start = (w.y0 as usize + row) * width as usize + w.x0 as usize;
                film.pixels[start..start + tw].copy_from_slice(chunk);
            }
        }
        let path = group[0].0.clone();
        frames.push((range, path, ExrImage { film, attributes }));
    }
    let ExrImage { film, attributes } = crate::samples::merge_frames(frames, merge_headers)?;
    match format {
        ImageFormat::Png => write_png_toned(&a.output, &film, &tone(&a.tone, &attributes)),
        ImageFormat::Exr => write_exr(&a.output, &film, &attributes),
    }
    .map_err(|e| {
        Failure::render(format!(
            "{}: cannot write the image: {e}",
            a.output.display()
        ))
    })
}
