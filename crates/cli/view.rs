//! `illum view`: its flags, and SIGINT/SIGTERM as the way to stop it (exit 0 once the render
//! and the pages' sockets are closed; a second signal exits at once with 128 + its number).

use crate::args::positive_u32;
use crate::failure::Failure;
use clap::Args;
use signal_hook::consts::{SIGINT, SIGTERM};
use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[derive(Args)]
pub struct ViewArgs {
    /// Scene file (TOML)
    pub scene: PathBuf,
    /// Port to listen on [default: a free port]
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Address to listen on; anything but loopback is reachable from other machines and
    /// warns [default: 127.0.0.1]
    #[arg(long)]
    pub bind: Option<IpAddr>,
    /// Frame width in pixels [default: the scene's]
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    pub width: Option<u32>,
    /// Frame height in pixels [default: the scene's]
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    pub height: Option<u32>,
    /// Render threads [default: all cores]
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    pub threads: Option<u32>,
}

pub fn run(a: &ViewArgs) -> Result<(), Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // The first signal raises `stop`; one arriving with it raised exits at once.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop))
            .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&stop)))
            .map_err(|e| Failure::render(format!("cannot install the signal handlers: {e}")))?;
    }
    let opts = illum_view::Options {
        scene: a.scene.clone(),
        port: a.port,
        bind: a.bind,
        width: a.width,
        height: a.height,
        threads: a.threads.map(|t| t as usize),
    };
    illum_view::run(&opts, &stop).map_err(|e| Failure {
        code: e.code,
        message: e.message,
    })
}
