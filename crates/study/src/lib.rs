//! illum-study: what accuracy costs in time.
//!
//! Owns the error metrics of an image against a reference ([`metrics`]: RMSE, relMSE, PSNR,
//! FLIP), `illum compare` (local Phong and Blinn against Whitted, with the share of pixels each
//! global effect changes: [`compare::run`]), the ladder of accuracy settings ([`ladder`]) that
//! `illum study` sweeps and times ([`study::run`]), the figures and pages that show the results
//! ([`figure`]: captioned panels and heat maps; [`plot`]: error against time with the Pareto
//! front, its axes' ticks from [`ticks`]; [`report`]: the self-contained HTML report), and the files of both commands
//! ([`write`]). It renders only through `illum_render::render`/`render_with_plan`; the CLI stays
//! a thin layer of flags and files.
#![forbid(unsafe_code)]

pub mod compare;
pub mod convergence;
pub mod figure;
pub mod ground_truth;
pub mod ladder;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod study;
#[cfg(test)]
mod testing;
pub mod ticks;
pub mod write;

pub use compare::Comparison;
pub use ladder::{Ladder, LadderScene, Setting, Step, Sweep};
pub use metrics::ErrorMetrics;
pub use study::{Metric, Study, StudyOptions};
