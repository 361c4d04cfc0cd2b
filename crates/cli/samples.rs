//! `--spp-range A..B`: render samples `A..B` of each pixel's `spp` (a slice of a progressive
//! job), and `illum merge` of slices: the slices of one window, weighted by their sample
//! counts, are that window rendered with all their samples (each sample depends only on the
//! pixel, its index and the seed, so slice and full render trace the same samples).

use crate::failure::Failure;
use illum_render::output::ExrImage;
use illum_render::{AaMode, Film, IntegratorKind, RenderSettings};
use std::path::PathBuf;

use illum_render::exr_header::SPP_RANGE;

/// Samples `start..end` of each pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleRange {
    pub start: u32,
    pub end: u32,
}

pub fn parse_range(s: &str) -> Result<SampleRange, String> {
    let Some((a, b)) = s.split_once("..") else {
        return Err(format!(
            "{s:?}: expected A..B, samples A (inclusive) to B (exclusive) of spp (e.g. 0..16)"
        ));
    };
    let n = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| format!("{s:?}: {t:?} is not a sample index"))
    };
    let r = SampleRange {
        start: n(a)?,
        end: n(b)?,
    };
    if r.start >= r.end {
        return Err(format!(
            "{s:?}: an empty range; A < B is required (B is exclusive)"
        ));
    }
    Ok(r)
}

/// The settings' sample range for `--spp-range`, checked against the final settings.
pub fn apply(range: Option<SampleRange>, s: &mut RenderSettings) -> Result<(), Failure> {
    let Some(r) = range else {
        return Ok(());
    };
    if r.end > s.spp {
        return Err(Failure::input(format!(
            "--spp-range {}..{}: the pixel has only spp = {} samples (B ≤ spp is required)",
            r.start, r.end, s.spp
        )));
    }
    if s.aa == AaMode::Adaptive && s.integrator != IntegratorKind::Path {
        return Err(Failure::input(format!(
            "--spp-range {}..{}: adaptive anti-aliasing has no fixed samples to slice; use --aa fixed",
            r.start, r.end
        )));
    }
    s.sample_range = Some((r.start, r.end));
    Ok(())
}

fn attribute<'a>(t: &'a ExrImage, key: &str) -> Option<&'a str> {
    t.attributes
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

/// A tile's samples: its `illum:spp_range`, or all `illum:spp` of them.
fn range_of(path: &std::path::Path, t: &ExrImage) -> Result<(u32, u32), Failure> {
    let bad = |what: &str| {
        Failure::input(format!(
            "{}: {what} in the header cannot be read",
            path.display()
        ))
    };
    if let Some(v) = attribute(t, SPP_RANGE) {
        let r = parse_range(v).map_err(|_| bad(SPP_RANGE))?;
        return Ok((r.start, r.end));
    }
    let spp = attribute(t, "illum:spp")
        .and_then(|v| v.parse::<u32>().ok())
        .ok_or_else(|| bad("illum:spp"))?;
    Ok((0, spp))
}

/// The tiles' headers without their sample ranges, on empty films: for checking that every
/// tile shares the settings before they are grouped by their samples.
pub fn headers_only(tiles: &[(PathBuf, ExrImage)]) -> Vec<(PathBuf, ExrImage)> {
    tiles
        .iter()
        .map(|(path, t)| {
            let film = Film {
                pixels: Vec::new(),
                full_width: t.film.full_width,
                full_height: t.film.full_height,
                window: t.film.window,
            };
            let attributes = t
                .attributes
                .iter()
                .filter(|(k, _)| k != SPP_RANGE)
                .cloned()
                .collect();
            (path.clone(), ExrImage { film, attributes })
        })
        .collect()
}

/// The tiles grouped by the samples they hold (first appearance order): each group is
/// assembled into a frame on its own, then the frames are added by [`merge_frames`].
pub type Slice = ((u32, u32), Vec<(PathBuf, ExrImage)>);

pub fn group_by_range(tiles: Vec<(PathBuf, ExrImage)>) -> Result<Vec<Slice>, Failure> {
    let mut groups: Vec<Slice> = Vec::new();
    for (path, t) in tiles {
        let r = range_of(&path, &t)?;
        match groups.iter_mut().find(|(g, _)| *g == r) {
            Some((_, g)) => g.push((path, t)),
            None => groups.push((r, vec![(path, t)])),
        }
    }
    Ok(groups)
}

/// Adds whole-frame sample slices weighted by their sample counts. The slices must follow each
/// other without gap or overlap; their union is recorded as `illum:spp_range` unless it is all
/// of `spp`. `headers` merges the slices' headers (settings equal, statistics combined).
pub fn merge_frames(
    mut frames: Vec<((u32, u32), PathBuf, ExrImage)>,
    headers: impl Fn(&[(PathBuf, ExrImage)]) -> Result<Vec<(String, String)>, Failure>,
) -> Result<ExrImage, Failure> {
    frames.sort_by_key(|(r, _, _)| *r);
    for pair in frames.windows(2) {
        let ((ra, pa, _), (rb, pb, _)) = (&pair[0], &pair[1]);
        if ra.1 != rb.0 {
            let what = if ra.1 > rb.0 {
                "overlap"
            } else {
                "leave a gap"
            };
            return Err(Failure::input(format!(
                "{} (samples {}..{}) and {} (samples {}..{}) {what}: sample slices must follow \
                 each other, each sample in exactly one",
                pa.display(),
                ra.0,
                ra.1,
                pb.display(),
                rb.0,
                rb.1
            )));
        }
    }
    let (start, end) = (frames[0].0.0, frames[frames.len() - 1].0.1);
    let spp = attribute(&frames[0].2, "illum:spp").and_then(|v| v.parse::<u32>().ok());
    let all = start == 0 && spp == Some(end);
    let film = if frames.len() == 1 {
        frames[0].2.film.clone()
    } else {
        let total = f64::from(end - start);
        let first = &frames[0].2.film;
        let mut sum = vec![[0.0f64; 3]; first.pixels.len()];
        for ((a, b), _, t) in &frames {
            let n = f64::from(b - a);
            for (s, p) in sum.iter_mut().zip(&t.film.pixels) {
                for c in 0..3 {
                    s[c] += n * f64::from(p[c]);
                }
            }
        }
        let pixels = sum
            .iter()
            .map(|s| {
                illum_math::Rgb::new(
                    (s[0] / total) as f32,
                    (s[1] / total) as f32,
                    (s[2] / total) as f32,
                )
            })
            .collect();
        Film {
            pixels,
            ..first.clone()
        }
    };
    let stripped: Vec<(PathBuf, ExrImage)> = frames
        .into_iter()
        .map(|(_, path, mut t)| {
            t.attributes.retain(|(k, _)| k != SPP_RANGE);
            (path, t)
        })
        .collect();
    let mut attributes = headers(&stripped)?;
    if !all {
        attributes.push((SPP_RANGE.into(), format!("{start}..{end}")));
    }
    Ok(ExrImage { film, attributes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_reject() {
        assert_eq!(parse_range("4..16"), Ok(SampleRange { start: 4, end: 16 }));
        for bad in ["4", "4..4", "5..4", "a..3", "-1..3", "1..", "..2"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
        let mut s = RenderSettings {
            spp: 8,
            ..Default::default()
        };
        assert!(apply(Some(SampleRange { start: 2, end: 9 }), &mut s).is_err());
        assert!(apply(Some(SampleRange { start: 2, end: 8 }), &mut s).is_ok());
        assert_eq!(s.sample_range, Some((2, 8)));
    }
}
