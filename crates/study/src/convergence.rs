//! The path tracer's own ladder: spp 1, 2, 4, … against a path-traced reference, and the slope
//! of log relMSE against log spp. An unbiased estimator's variance falls as 1/N, so the slope
//! is −1 (once past the first few spp, while the reference's own noise is far below the
//! ladder's; the reference is rendered with another seed so that no rung shares its samples).

use crate::metrics::{ImageRef, relmse};
use illum_render::{Film, Hooks, IntegratorKind, RenderSettings, Scene};
use std::io;
use std::path::Path;

/// XORed into the seed of the reference render: its samples are not the ladder's.
const REFERENCE_SEED: u64 = 0x7265_6665_7265_6e63;

/// Path-tracer settings from `base` with `spp` samples (`reference`: with the reference's seed).
pub fn path_settings(base: &RenderSettings, spp: u32, reference: bool) -> RenderSettings {
    RenderSettings {
        integrator: IntegratorKind::Path,
        spp,
        window: None,
        sample_range: None,
        seed: if reference {
            base.seed ^ REFERENCE_SEED
        } else {
            base.seed
        },
        ..*base
    }
}

/// One rung.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rung {
    pub spp: u32,
    pub relmse: f64,
    pub seconds: f64,
    pub rays: u64,
}

pub struct PathLadder {
    pub rungs: Vec<Rung>,
    /// Least-squares slope of ln relMSE against ln spp over the rungs from 4 spp on (all of
    /// them when there are fewer than three such); `None` with fewer than two usable rungs.
    pub slope: Option<f64>,
}

/// The slope of the least-squares line through `(ln x, ln y)` of the points with `y > 0`.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Renders the rungs spp = 1, 2, 4, … up to `max_spp` and measures each against `reference`.
pub fn path_ladder(
    scene: &Scene,
    pool: &rayon::ThreadPool,
    reference: &Film,
    max_spp: u32,
    progress: &dyn Fn(usize, usize, &str),
) -> PathLadder {
    let spps: Vec<u32> = std::iter::successors(Some(1u32), |&s| s.checked_mul(2))
        .take_while(|&s| s <= max_spp.max(1))
        .collect();
    let mut rungs = Vec::with_capacity(spps.len());
    for (i, &spp) in spps.iter().enumerate() {
        progress(i, spps.len(), &format!("path {spp} spp"));
        let settings = path_settings(&scene.settings, spp, false);
        let out = pool.install(|| {
            illum_render::render(&scene.world, &scene.camera, &settings, Hooks::default())
        });
        rungs.push(Rung {
            spp,
            relmse: relmse(&ImageRef::of_film(&out.film), &ImageRef::of_film(reference)),
            seconds: out.seconds,
            rays: out.stats.rays.total(),
        });
    }
    let past_first: Vec<(f64, f64)> = rungs
        .iter()
        .filter(|r| r.spp >= 4)
        .map(|r| (f64::from(r.spp), r.relmse))
        .collect();
    let all: Vec<(f64, f64)> = rungs.iter().map(|r| (f64::from(r.spp), r.relmse)).collect();
    let slope = if past_first.len() >= 3 {
        log_log_slope(&past_first)
    } else {
        log_log_slope(&all)
    };
    PathLadder { rungs, slope }
}

/// `path_ladder.csv`: spp, relMSE, seconds, rays; the slope in a last comment line.
pub fn write_csv(path: &Path, ladder: &PathLadder, reference_spp: u32) -> io::Result<()> {
    let mut text = String::from("spp,relmse,seconds,rays\n");
    for r in &ladder.rungs {
        text += &format!("{},{},{},{}\n", r.spp, r.relmse, r.seconds, r.rays);
    }
    text += &format!(
        "# reference: path tracer {reference_spp} spp (another seed); slope of ln relMSE vs ln spp: {}\n",
        ladder
            .slope
            .map_or_else(|| "n/a".to_string(), |s| format!("{s:.3}"))
    );
    illum_render::output::write_atomic(path, |w| io::Write::write_all(w, text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0, 16.0]
            .iter()
            .map(|&n| (n, 0.3 / n))
            .collect();
        assert!((log_log_slope(&pts).unwrap() + 1.0).abs() < 1e-12);
        let half: Vec<(f64, f64)> = pts.iter().map(|&(n, _)| (n, 2.0 / n.sqrt())).collect();
        assert!((log_log_slope(&half).unwrap() + 0.5).abs() < 1e-12);
        assert_eq!(log_log_slope(&pts[..1]), None);
        assert_eq!(
            log_log_slope(&[(1.0, 0.0), (2.0, 0.0)]),
            None,
            "zero errors are left out"
        );
    }
}
