//! Ctrl-C and SIGTERM during `illum render`: stop cleanly within a second and say so.
//!
//! The first SIGINT or SIGTERM raises the render's cancel flag (polled once per pixel), prints
//! that the render is stopping, and starts a 0.9-second watchdog: if the process is still
//! loading or rendering after it, it exits without writing anything. A second signal exits at
//! once. Either way the previous output file is untouched, because images only ever reach their
//! name by an atomic rename. The exit status is 128 + the signal number, the shell convention:
//! 130 for SIGINT, 143 for SIGTERM.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU8, Ordering};
use std::time::{Duration, Instant};

/// Time the render gets to stop after the first signal before the process exits anyway: under a
/// second, with room for the exit itself.
pub const GRACE: Duration = Duration::from_millis(900);

const WORKING: u8 = 0;
const WRITING: u8 = 1;

/// Installed handlers and what they saw.
pub struct Interrupt {
    cancel: Arc<AtomicBool>,
    signal: Arc<AtomicI32>,
    phase: Arc<AtomicU8>,
}

pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

impl Interrupt {
    /// Installs the handlers for SIGINT and SIGTERM.
    pub fn install() -> std::io::Result<Interrupt> {
        let cancel = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicI32::new(0));
        let phase = Arc::new(AtomicU8::new(WORKING));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it sees the flag as the *previous* signal left it: the
            // second signal exits at once (signal-hook's documented pattern).
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&cancel))?;
            signal_hook::flag::register(sig, Arc::clone(&cancel))?;
        }
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
        let (seen, phase_w) = (Arc::clone(&signal), Arc::clone(&phase));
        std::thread::Builder::new()
            .name("illum-interrupt".into())
            .spawn(move || {
                let Some(sig) = signals.forever().next() else {
                    return;
                };
                seen.store(sig, Ordering::SeqCst);
                eprintln!(
                    "\ninterrupted by {}: stopping (a second Ctrl-C quits at once)",
                    signal_name(sig)
                );
                let start = Instant::now();
                while start.elapsed() < GRACE || phase_w.load(Ordering::SeqCst) == WRITING {
                    std::thread::sleep(Duration::from_millis(20));
                }
                eprintln!(
                    "error: the render did not stop within {} ms; exiting without writing \
                     (the previous output file is untouched)",
                    GRACE.as_millis()
                );
                std::process::exit(128 + sig);
            })?;
        Ok(Interrupt {
            cancel,
            signal,
            phase,
        })
    }

    /// The render's cancel flag.
    pub fn flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// Whether a signal arrived.
    pub fn raised(&self) -> bool {
        self.cancel.load(Ordering::SeqCst)
    }

    /// The signal that arrived (waits a moment for the watcher thread to record it).
    pub fn signal(&self) -> i32 {
        for _ in 0..50 {
            let s = self.signal.load(Ordering::SeqCst);
            if s != 0 {
                return s;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        SIGINT
    }

    /// While writing, the watchdog waits: an atomic write finishes or leaves nothing behind.
    pub fn writing(&self) {
        self.phase.store(WRITING, Ordering::SeqCst);
    }
}
