//! The `illum` command line: render scenes, check them, and (as later commands land) compare
//! local against global illumination.
//!
//! Exit codes: 0 success, 1 render or write failure, 2 bad input or usage, 128 + the signal
//! number when interrupted (130 for Ctrl-C, 143 for SIGTERM).
#![forbid(unsafe_code)]

mod args;
mod check;
mod compare;
mod header;
mod interrupt;
mod limits;
mod merge;
mod render;
mod stats_json;
mod study;
mod tile;

use clap::Parser;
use std::process::ExitCode;

/// A failure with its exit code.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// Bad input or usage (exit 2).
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            code: 2,
            message: message.into(),
        }
    }
    /// The render or its output failed (exit 1).
    pub fn render(message: impl Into<String>) -> Failure {
        Failure {
            code: 1,
            message: message.into(),
        }
    }
}

impl From<illum_scene::SceneError> for Failure {
    fn from(e: illum_scene::SceneError) -> Failure {
        Failure::input(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Render(a) => render::run(&a),
        args::Command::Check(a) => check::run(&a),
        args::Command::Compare(a) => compare::run(&a),
        args::Command::Study(a) => study::run(&a),
        args::Command::Merge(a) => merge::run(&a),
        args::Command::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(
                shell,
                &mut args::Cli::command(),
                "illum",
                &mut std::io::stdout(),
            );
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
