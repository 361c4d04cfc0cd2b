//! illum-view: `illum view SCENE.toml`, the lecture's contrast live in a browser. The local
//! model answers the mouse in real time; when the camera rests, the chosen global integrator
//! refines the same view (the path tracer progressively, its sample count shown).
//!
//! One page served from the binary ([`server::PAGE`]) over a loopback HTTP server
//! ([`server`], its limits in [`http`]), frames and commands over one WebSocket per tab
//! ([`socket`], [`protocol`]), one render thread ([`frames`]) on the shared state ([`live`])
//! that moves the camera ([`orbit`]), a watcher that reloads the scene when it or a file it
//! names changes ([`source`]), and "save" ([`save`]).
//!
//! Files depend one way: `lib` → `server` → `socket` → `http`, `protocol` → `live` →
//! `orbit`, `source`, `save`; `lib` → `frames` → `live`.
#![forbid(unsafe_code)]

pub mod frames;
pub mod http;
pub mod live;
pub mod orbit;
pub mod protocol;
pub mod save;
pub mod server;
pub mod socket;
pub mod source;

use http::{MAX_CONNECTIONS, RATE_PER_SECOND, Rate, Server};
use live::{Shared, lock};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// Largest frame side the viewer renders (its buffers are per frame and per slice).
pub const MAX_SIDE: u32 = 4096;
/// How often the scene's files are checked for changes.
const WATCH_EVERY: Duration = Duration::from_millis(250);

/// What `illum view` was asked for.
pub struct Options {
    pub scene: PathBuf,
    /// 0 = a free port chosen by the system.
    pub port: u16,
    /// Loopback (127.0.0.1) unless given.
    pub bind: Option<IpAddr>,
    /// The frame's size (the scene's `[render]` size when not given).
    pub width: Option<u32>,
    pub height: Option<u32>,
    /// Render threads (all cores when not given).
    pub threads: Option<usize>,
}

/// Why the view could not start: the message and the exit code (2 for bad input).
pub struct ViewError {
    pub code: u8,
    pub message: String,
}

fn input(message: impl Into<String>) -> ViewError {
    ViewError {
        code: 2,
        message: message.into(),
    }
}

/// Serves the view until `stop` rises (the CLI raises it on SIGINT or SIGTERM), then stops
/// the render, closes the pages' sockets and returns. The URL is printed to stdout once the
/// server listens.
pub fn run(opts: &Options, stop: &AtomicBool) -> Result<(), ViewError> {
    let src = source::load(&opts.scene).map_err(|e| input(e.to_string()))?;
    let s = src.loaded.scene.settings;
    let (width, height) = (
        opts.width.unwrap_or(s.width),
        opts.height.unwrap_or(s.height),
    );
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(input(format!(
            "{width}×{height}: the viewer renders frames of at most {MAX_SIDE} pixels a side"
        )));
    }
    for w in &src.loaded.warnings {
        eprintln!("warning: {w}");
    }
    let max_depth = s.max_depth;
    let shared = Shared::new(opts.scene.clone(), src, width, height).ok_or_else(|| {
        input(format!(
            "{}: the camera's eye equals its look_at",
            opts.scene.display()
        ))
    })?;
    let shared = Arc::new(shared);
    let ip = opts.bind.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    let listener = TcpListener::bind(SocketAddr::new(ip, opts.port))
        .map_err(|e| input(format!("cannot listen on {ip}:{}: {e}", opts.port)))?;
    let addr = listener.local_addr().map_err(|e| input(e.to_string()))?;
    listener
        .set_nonblocking(true)
        .map_err(|e| input(e.to_string()))?;
    if !ip.is_loopback() {
        eprintln!(
            "warning: --bind {ip}: the view is reachable from other machines on this network; \
             anyone who can connect sees the scene and can move the camera and save copies \
             beside it"
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .stack_size(illum_scene::limits::stack_bytes(max_depth.max(64)))
        .build()
        .map_err(|e| ViewError {
            code: 1,
            message: format!("cannot start render threads: {e}"),
        })?;
    let port = addr.port();
    let bound = match ip {
        IpAddr::V4(v4) => format!("{v4}:{port}"),
        IpAddr::V6(v6) => format!("[{v6}]:{port}"),
    };
    let mut hosts = vec![
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
        bound.clone(),
    ];
    if ip.is_unspecified() {
        // Bound to every interface: any name the machine is reached by.
        hosts.push(String::new());
    }
    let server = Arc::new(Server {
        shared: shared.clone(),
        rate: Rate::new(RATE_PER_SECOND),
        connections: AtomicUsize::new(0),
        viewers: AtomicUsize::new(0),
        hosts,
    });
    let shown = if ip.is_unspecified() {
        format!("127.0.0.1:{port}")
    } else {
        bound
    };
    println!("illum view: http://{shown}/");
    eprintln!("illum view: serving {}; Ctrl-C stops", opts.scene.display());
    let _ = std::io::Write::flush(&mut std::io::stdout());
    std::thread::scope(|scope| {
        let render = scope.spawn(|| frames::render_loop(&shared, &pool));
        let watch = scope.spawn(|| watch(&shared));
        accept(&server, &listener, stop);
        shared.stop.store(true, Ordering::SeqCst);
        shared.cancel.store(true, Ordering::SeqCst);
        shared.wake.notify_all();
        let _ = render.join();
        let _ = watch.join();
    });
    // The sockets see `stop` within their poll interval and close.
    for _ in 0..100 {
        if server.viewers.load(Ordering::SeqCst) == 0 {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!("illum view: stopped");
    Ok(())
}

/// Accepts connections until `stop`; each gets a thread, within the limits.
fn accept(server: &Arc<Server>, listener: &TcpListener, stop: &AtomicBool) {
    while !stop.load(Ordering::SeqCst) {
        let mut stream = match listener.accept() {
            Ok((s, _)) => s,
            Err(_) => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
        };
        let _ = stream.set_nonblocking(false);
        let limited = !server.rate.allow();
        if limited || server.connections.load(Ordering::SeqCst) >= MAX_CONNECTIONS {
            // Read what the client sent (briefly) so closing does not reset the connection
            // before it reads the answer.
            let _ = stream.set_read_timeout(Some(Duration::from_millis(50)));
            let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
            let _ = std::io::Read::read(&mut stream, &mut [0u8; 4096]);
            let (code, why) = if limited {
                (
                    429,
                    format!("more than {RATE_PER_SECOND} requests a second; try again"),
                )
            } else {
                (
                    503,
                    format!("{MAX_CONNECTIONS} connections are open already"),
                )
            };
            http::error_text(&mut stream, code, &why);
            continue;
        }
        server.connections.fetch_add(1, Ordering::SeqCst);
        let worker = server.clone();
        let spawned = std::thread::Builder::new()
            .name("illum-view-http".into())
            .spawn(move || {
                server::handle(&worker, stream);
                worker.connections.fetch_sub(1, Ordering::SeqCst);
            });
        if spawned.is_err() {
            // No thread to be had: the connection is dropped, the server keeps accepting.
            server.connections.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// Polls the scene's files and reloads on a change.
fn watch(shared: &Shared) {
    let files = || lock(&shared.control).files.clone();
    let mut watched = files();
    let mut seen = source::stamps(&watched);
    while !shared.stop.load(Ordering::SeqCst) {
        std::thread::sleep(WATCH_EVERY);
        let now = source::stamps(&watched);
        if now == seen {
            continue;
        }
        // A writer may still be writing: wait until two looks agree.
        std::thread::sleep(Duration::from_millis(50));
        let settled = source::stamps(&watched);
        if settled != now {
            continue;
        }
        shared.reloaded(source::load(&shared.scene_path));
        // The versions loaded are the settled ones; a mesh newly named starts watched as it is.
        let named = files();
        seen = if named == watched {
            settled
        } else {
            source::stamps(&named)
        };
        watched = named;
    }
}
