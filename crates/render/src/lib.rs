//! illum-render: turning a world into pixels.
//!
//! Owns the camera ([`camera`]), the film and its pixel windows ([`film`]), sampling
//! ([`sampler`]), the effect plan that decides which rays a scene needs ([`plan`]), the
//! integrators ([`integrator`]: local and Whitted, one code path), the tiled parallel render loop
//! ([`render`]) with fixed or adaptive ([`adaptive`], Whitted 1980) anti-aliasing, statistics
//! ([`stats`]) and image output ([`output`]).
#![forbid(unsafe_code)]

pub mod adaptive;
pub mod camera;
pub mod exr_header;
pub mod film;
pub mod integrator;
pub mod output;
pub mod plan;
pub mod render;
pub mod sampler;
pub mod stats;
pub mod world;

pub use camera::{Camera, Projection};
pub use film::{Film, PixelWindow};
pub use plan::EffectPlan;
pub use render::{Hooks, RenderOutput, ThreadTime, render, render_with_plan};
pub use stats::{RayCounts, RenderStats};
pub use world::{AaMode, IntegratorKind, RenderSettings, Scene, World};
