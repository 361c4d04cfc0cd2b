//! illum-render: turning a world into pixels.
//!
//! Owns the camera ([`camera`]), the film and its pixel windows ([`film`]), the settings and
//! their defaults ([`settings`]), sampling ([`sampler`]), the effect plan that decides which rays
//! a scene needs ([`plan`], on the proofs of [`reach`]), the integrators ([`integrator`]: local and Whitted, one code path; area lights in `area`),
//! one camera sample and one pixel ([`pixel`]), adaptive anti-aliasing ([`adaptive`], Whitted
//! 1980), the tiled parallel loop over a frame ([`frame`]), statistics ([`stats`]) and image
//! output ([`output`], with the PNG display transform of [`tone`]).
//!
//! Files depend one way: `frame` → `adaptive` → `pixel` → `integrator` → `plan` →
//! `reach` → `world`/`settings`/`camera`/`film`; `integrator`, `path` and `plan` → `area` →
//! `world`.
#![forbid(unsafe_code)]

pub mod adaptive;
pub(crate) mod area;
mod block;
pub mod camera;
pub mod differential;
pub mod exr_header;
pub mod film;
pub mod frame;
pub mod integrator;
pub mod output;
pub mod path;
pub mod pixel;
pub mod plan;
pub mod reach;
pub mod sampler;
pub mod settings;
pub mod stats;
pub mod stream;
mod texturing;
pub mod tone;
pub mod world;

pub use camera::{Camera, Projection};
pub use film::{Film, PixelWindow};
pub use frame::{Hooks, RenderOutput, ThreadTime, render, render_with_names, render_with_plan};
pub use plan::EffectPlan;
pub use settings::{AaMode, IntegratorKind, LightSampling, RenderSettings};
pub use stats::{RayCounts, RenderStats};
pub use tone::{Tone, ToneCurve};
pub use world::{Scene, Textures, World};
