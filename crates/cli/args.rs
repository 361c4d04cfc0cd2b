//! Command-line arguments. Every flag overrides the scene file's value.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "illum",
    version,
    about = "Local (Phong / Blinn-Phong) against global (Whitted) illumination: rendered, timed and measured"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to a PNG (8-bit sRGB) or EXR (linear float) image.
    Render(RenderArgs),
    /// Validate a scene and print what it contains and which effects it calls for.
    Check(CheckArgs),
    /// Print a shell completion script.
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub enum IntegratorArg {
    Local,
    Whitted,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum AaArg {
    /// `--spp` stratified samples in every pixel
    Fixed,
    /// Whitted (1980): pixel corners first, subdivide only where they differ
    Adaptive,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ModelArg {
    Phong,
    Blinn,
}

/// Settings shared by every command that renders.
#[derive(Args, Clone)]
pub struct SettingsArgs {
    /// Integrator [scene default: local]
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// Local reflection model [scene default: phong]
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Image width in pixels [scene default: 800]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height in pixels [scene default: 600]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Samples per pixel, stratified and jittered [scene default: 1]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Anti-aliasing: fixed (--spp samples per pixel) or adaptive [scene default: fixed]
    #[arg(long, value_enum)]
    pub aa: Option<AaArg>,
    /// Adaptive AA: subdivide where corner samples differ by more than this (largest channel,
    /// sRGB-encoded, 0..1) [scene default: 0.05]
    #[arg(long)]
    pub aa_threshold: Option<f32>,
    /// Adaptive AA: deepest subdivision level, 0..=8 (level L splits a pixel into up to
    /// 2^L × 2^L squares) [scene default: 3]
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=8))]
    pub aa_max_level: Option<u32>,
    /// Ray-tree depth cap: 0 = camera rays only [scene default: 5]
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Adaptive depth control threshold; 0 disables it [scene default: 1/255]
    #[arg(long)]
    pub min_weight: Option<f32>,
    /// Sampling seed: the same seed gives the same image bits [scene default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Render threads [default: all cores]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
}

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB) or .exr (linear 32-bit float)
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub settings: SettingsArgs,
    /// Write render statistics as JSON to this file
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar
    #[arg(short, long)]
    pub quiet: bool,
    /// Log the phases (load, render, write) with their times
    #[arg(short, long)]
    pub verbose: bool,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    #[command(flatten)]
    pub settings: SettingsArgs,
}
