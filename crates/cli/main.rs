//! The `illum` command line: render scenes, check them, compare local against global
//! illumination, study what accuracy costs, and merge tiles.
//!
//! Every command that reads a scene goes through `job` (load, overrides, limits, warnings, the
//! effect plan, the thread pool) and checks its outputs with `output` before any work; each
//! command file owns its arguments, and no file imports a command file but this one.
//!
//! Exit codes: 0 success, 1 render or write failure, 2 bad input or usage, 128 + the signal
//! number when interrupted (130 for Ctrl-C, 143 for SIGTERM).
#![forbid(unsafe_code)]

mod args;
mod check;
mod compare;
mod failure;
mod interrupt;
mod job;
mod limits;
mod merge;
mod output;
mod render;
mod samples;
mod stats_json;
mod study;
mod tile;
mod view;

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "illum",
    version,
    about = "Local (Phong / Blinn-Phong) against global (Whitted) illumination: rendered, timed and measured"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG (8-bit sRGB) or EXR (linear float) image.
    Render(render::RenderArgs),
    /// Validate a scene and print what it contains, its warnings and which effects it calls for.
    Check(check::CheckArgs),
    /// Render local Phong, local Blinn and Whitted; write images, a labelled side-by-side
    /// figure, errors against Whitted and what the global render adds (compare.json, compare.md).
    Compare(compare::CompareArgs),
    /// Sweep a ladder of accuracy settings; time each and measure its error against a
    /// reference (study.csv, study.svg, study.png, report.html).
    Study(study::StudyArgs),
    /// Assemble tile EXRs (from `render --tile` or `--crop`) into one image.
    Merge(merge::MergeArgs),
    /// Serve a live view of a scene on http://127.0.0.1 (a free port): the local model while
    /// the camera moves, the chosen integrator refining when it rests; reloads on file changes.
    View(view::ViewArgs),
    /// Print a shell completion script.
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Check(a) => check::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Study(a) => study::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::View(a) => view::run(&a),
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "illum", &mut std::io::stdout());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
