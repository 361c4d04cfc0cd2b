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
    /// Render local Phong, local Blinn and Whitted; write images, a labelled side-by-side
    /// figure, errors against Whitted and what the global render adds (compare.json, compare.md).
    Compare(crate::compare::CompareArgs),
    /// Sweep a ladder of accuracy settings; time each and measure its error against a
    /// reference (study.csv, study.svg, study.png, report.html).
    Study(crate::study::StudyArgs),
    /// Assemble tile EXRs (from `render --tile` or `--crop`) into one image.
    Merge(crate::merge::MergeArgs),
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
    /// Write render statistics as JSON to this file [default: none]
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar (it only shows when stderr is a terminal anyway) [default: off]
    #[arg(short, long)]
    pub quiet: bool,
    /// Log the phases (load, BVH build, render, write) with their times [default: off]
    #[arg(short, long)]
    pub verbose: bool,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub job: JobArgs,
}

/// Resource limits, checked before any work starts (see docs/reliability.md).
#[derive(Args, Clone)]
pub struct LimitArgs {
    /// Largest width × height × spp (camera samples) [default: 10000000000]
    #[arg(long, value_name = "N")]
    pub max_samples: Option<u64>,
    /// Largest max_depth accepted [default: 256]
    #[arg(long, value_name = "N")]
    pub max_depth_limit: Option<u32>,
    /// Memory the frame and meshes may take, e.g. 512M, 16G [default: MemAvailable of /proc/meminfo]
    #[arg(long, value_name = "SIZE", value_parser = parse_memory)]
    pub max_memory: Option<u64>,
}

fn parse_memory(s: &str) -> Result<u64, String> {
    illum_scene::limits::parse_memory(s)
}

/// Rendering part of a frame, and what happens when a render is interrupted.
#[derive(Args, Clone)]
pub struct JobArgs {
    /// Render only pixels x0 ≤ x < x1, y0 ≤ y < y1 of the frame (a tile EXR: data window = the
    /// crop, display window = the frame) [default: the whole frame]
    #[arg(long, value_name = "x0,y0,x1,y1", value_parser = crate::tile::parse_crop, conflicts_with = "tile")]
    pub crop: Option<crate::tile::Crop>,
    /// Render tile I of N (0 ≤ I < N): the frame cut into N horizontal bands of whole rows
    /// [default: the whole frame]
    #[arg(long, value_name = "I/N", value_parser = crate::tile::parse_tile)]
    pub tile: Option<crate::tile::TileSpec>,
    /// When interrupted (Ctrl-C, SIGTERM), write what was rendered to OUT.partial.png|exr
    /// (unrendered tiles black); OUT itself is never touched [default: off]
    #[arg(long)]
    pub partial: bool,
    /// Also store the wall-clock render time and thread count in the EXR header
    /// (illum:seconds, illum:threads); the file then differs from run to run [default: off]
    #[arg(long)]
    pub header_timings: bool,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    #[command(flatten)]
    pub settings: SettingsArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}
