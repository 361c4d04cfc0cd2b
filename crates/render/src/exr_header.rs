//! What an EXR header records about its render (`illum:*` text attributes), and how the
//! headers of a frame's tiles combine into the frame's.
//!
//! Every attribute is either a *setting* (the same for every tile of a frame: `illum merge`
//! refuses tiles that differ in one), a *statistic* listed in [`STATISTICS`] (merge sums or
//! takes the maximum), or a per-file value listed in [`PER_FILE`] (merge drops it). Times vary
//! from run to run, so [`attributes`] leaves them out and the same scene and flags give the
//! same bytes; [`timings`] adds them where a caller wants them.

// Root paths: the modules behind them may move.
use crate::{RenderOutput, RenderSettings};
use std::path::Path;

/// How a statistic of a frame is made from its tiles' values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// An integer: the frame's value is the sum.
    Sum,
    /// An integer: the frame's value is the maximum.
    Max,
    /// `name=value` integers separated by spaces, summed name by name.
    SumFields,
}

/// The statistics: per-pixel counts, so a frame's value is its tiles' values combined.
pub const STATISTICS: &[(&str, Combine)] = &[
    ("illum:rays", Combine::SumFields),
    ("illum:rays_total", Combine::Sum),
    ("illum:samples", Combine::Sum),
    ("illum:nonfinite", Combine::Sum),
    ("illum:deepest_level", Combine::Max),
];

/// The samples `A..B` of each pixel a slice holds (`RenderSettings::sample_range`); absent
/// when it holds all `spp`. `illum merge` adds slices of different ranges by their counts.
pub const SPP_RANGE: &str = "illum:spp_range";

/// Per-file attributes: written only for one run, dropped by merge.
pub const PER_FILE: &[&str] = &["illum:seconds", "illum:threads", "illum:partial"];

/// FNV-1a, 64 bits (Fowler, Noll, Vo): a checksum to tell scene files apart, not a defence.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Settings and statistics of a render of `scene_file` with `s`, deterministic (no times).
pub fn attributes(
    s: &RenderSettings,
    out: &RenderOutput,
    scene_file: &Path,
) -> Vec<(String, String)> {
    let r = &out.stats.rays;
    let name = scene_file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let hash = std::fs::read(scene_file)
        .map(|b| format!("fnv1a64:{:016x}", fnv1a64(&b)))
        .unwrap_or_else(|_| "unknown".into());
    let mut attributes = vec![
        ("illum:version".into(), env!("CARGO_PKG_VERSION").into()),
        ("illum:scene".into(), name),
        ("illum:scene_hash".into(), hash),
        ("illum:integrator".into(), s.integrator.name().into()),
        ("illum:model".into(), s.model.name().into()),
        ("illum:spp".into(), s.spp.to_string()),
        ("illum:aa".into(), s.aa.name().into()),
        ("illum:aa_threshold".into(), s.aa_threshold.to_string()),
        ("illum:aa_max_level".into(), s.aa_max_level.to_string()),
        ("illum:max_depth".into(), s.max_depth.to_string()),
        ("illum:min_weight".into(), s.min_weight.to_string()),
        ("illum:light_samples".into(), s.light_samples.to_string()),
        ("illum:seed".into(), s.seed.to_string()),
        // The PNG display transform: the pixels stay linear, but a merge into a PNG applies it.
        ("illum:exposure".into(), s.exposure.to_string()),
        ("illum:tonemap".into(), s.tonemap.name().into()),
        (
            "illum:rays".into(),
            format!(
                "camera={} shadow={} reflection={} refraction={}",
                r.camera, r.shadow, r.reflection, r.refraction
            ),
        ),
        ("illum:rays_total".into(), r.total().to_string()),
        ("illum:samples".into(), out.stats.samples.to_string()),
        (
            "illum:nonfinite".into(),
            out.stats.nonfinite_samples.to_string(),
        ),
        (
            "illum:deepest_level".into(),
            out.stats.deepest_level.to_string(),
        ),
    ];
    if let Some((a, b)) = s.sample_range {
        attributes.push((SPP_RANGE.into(), format!("{a}..{b}")));
    }
    attributes
}

/// The timing attributes: the render's wall-clock seconds and its thread count.
pub fn timings(out: &RenderOutput) -> Vec<(String, String)> {
    vec![
        ("illum:seconds".into(), format!("{:.6}", out.seconds)),
        ("illum:threads".into(), out.threads.to_string()),
    ]
}

/// `illum:lens`: the camera's lens — `pinhole`, or its aperture radius and focus distance — a
/// setting (the lens flags override the scene file, which `illum:scene_hash` alone would miss),
/// so `illum merge` refuses tiles rendered through different lenses.
pub fn lens(lens: Option<crate::camera::Lens>) -> (String, String) {
    let value = match lens {
        None => "pinhole".to_string(),
        Some(l) => format!(
            "aperture_radius={} focus_distance={}",
            l.aperture_radius, l.focus_distance
        ),
    };
    ("illum:lens".into(), value)
}

/// [`attributes`] followed by [`timings`]: the header of a render that is a measurement
/// (`illum compare` and `illum study` time every render they write).
pub fn timed_attributes(
    s: &RenderSettings,
    out: &RenderOutput,
    scene_file: &Path,
) -> Vec<(String, String)> {
    let mut a = attributes(s, out, scene_file);
    a.extend(timings(out));
    a
}

/// How a statistic combines across tiles; `None` for a setting.
pub fn combine_rule(key: &str) -> Option<Combine> {
    STATISTICS.iter().find(|(k, _)| *k == key).map(|(_, c)| *c)
}

/// Combines two values of a statistic; `None` when one does not parse.
pub fn combine(rule: Combine, a: &str, b: &str) -> Option<String> {
    let int = |s: &str| s.trim().parse::<u64>().ok();
    match rule {
        Combine::Sum => Some(int(a)?.checked_add(int(b)?)?.to_string()),
        Combine::Max => Some(int(a)?.max(int(b)?).to_string()),
        Combine::SumFields => {
            let fields = |s: &str| -> Option<Vec<(String, u64)>> {
                s.split_whitespace()
                    .map(|f| {
                        let (k, v) = f.split_once('=')?;
                        Some((k.to_string(), v.parse().ok()?))
                    })
                    .collect()
            };
            let (fa, fb) = (fields(a)?, fields(b)?);
            if fa.len() != fb.len() || fa.iter().zip(&fb).any(|(x, y)| x.0 != y.0) {
                return None;
            }
            let parts: Option<Vec<String>> = fa
                .iter()
                .zip(&fb)
                .map(|(x, y)| Some(format!("{}={}", x.0, x.1.checked_add(y.1)?)))
                .collect();
            Some(parts?.join(" "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_reference_values() {
        // Test vectors of the FNV reference (Landon Curt Noll's fnv test suite).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn statistics_combine() {
        assert_eq!(combine(Combine::Sum, "3", "4").as_deref(), Some("7"));
        assert_eq!(combine(Combine::Max, "3", "4").as_deref(), Some("4"));
        assert_eq!(
            combine(
                Combine::SumFields,
                "camera=1 shadow=2",
                "camera=10 shadow=20"
            )
            .as_deref(),
            Some("camera=11 shadow=22")
        );
        assert_eq!(combine(Combine::SumFields, "camera=1", "shadow=1"), None);
        assert_eq!(combine(Combine::Sum, "x", "1"), None);
    }
}
