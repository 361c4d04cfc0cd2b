//! What the HTTP side and the sockets share: the server's state, its limits, the request
//! rate's token bucket, and plain responses.

use crate::live::{Shared, lock};
use std::io::Write;
use std::net::TcpStream;
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Requests accepted per second (a token bucket of this size, refilled at this rate): far
/// above what the page sends (one load, one WebSocket), far below what would load the machine.
pub const RATE_PER_SECOND: f64 = 200.0;
/// Connections handled at once; more wait in the kernel's backlog.
pub const MAX_CONNECTIONS: usize = 32;
/// WebSocket connections at once: a second tab shares the view, a fifth gets a refusal.
pub const MAX_VIEWERS: usize = 4;
/// A token bucket: `allow` is false once the burst is spent until it refills.
pub struct Rate {
    state: Mutex<(f64, Instant)>,
    per_second: f64,
}

impl Rate {
    pub fn new(per_second: f64) -> Rate {
        Rate {
            state: Mutex::new((per_second, Instant::now())),
            per_second,
        }
    }

    pub fn allow(&self) -> bool {
        let mut s = lock(&self.state);
        let now = Instant::now();
        s.0 = (s.0 + now.duration_since(s.1).as_secs_f64() * self.per_second).min(self.per_second);
        s.1 = now;
        if s.0 >= 1.0 {
            s.0 -= 1.0;
            true
        } else {
            false
        }
    }
}

/// What the HTTP side shares.
pub struct Server {
    pub shared: Arc<Shared>,
    pub rate: Rate,
    pub connections: AtomicUsize,
    pub viewers: AtomicUsize,
    /// `host:port` values the Host header may carry (DNS rebinding: a page from another origin
    /// resolving its name to 127.0.0.1 sends its own name).
    pub hosts: Vec<String>,
}

impl Server {
    /// Whether `host` (a Host header, or an Origin's host) names this server; an empty entry
    /// in `hosts` (bound to every interface) allows any.
    pub fn allows(&self, host: &str) -> bool {
        self.hosts
            .iter()
            .any(|h| h.is_empty() || h.eq_ignore_ascii_case(host))
    }
}

pub fn respond(stream: &mut TcpStream, code: u16, kind: &str, body: &[u8]) {
    let reason = match code {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        413 => "Payload Too Large",
        429 => "Too Many Requests",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Error",
    };
    let head = format!(
        "HTTP/1.1 {code} {reason}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
         Content-Security-Policy: default-src 'none'; script-src 'unsafe-inline'; \
         style-src 'unsafe-inline'; img-src blob:; connect-src 'self'\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body);
    let _ = stream.flush();
}

pub fn error_text(stream: &mut TcpStream, code: u16, message: &str) {
    respond(
        stream,
        code,
        "text/plain; charset=utf-8",
        format!("{message}\n").as_bytes(),
    );
}
