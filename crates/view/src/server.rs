//! The HTTP side: one request per connection (`Connection: close`), its head read within
//! [`MAX_HEAD_BYTES`] and parsed by httparse, no body accepted, GET only. It serves the page,
//! the newest frame, the figures, the scene's own files and the WebSocket; every other path is
//! 404, a path with `..` is 400, and more than [`crate::http::RATE_PER_SECOND`] requests in a second are
//! answered 429 without being read further.

use crate::http::{Server, error_text, respond};
use crate::live::{Shared, lock};
use std::io::Read;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

/// The page, served from the binary.
pub const PAGE: &str = include_str!("page.html");

/// Largest request head (request line and headers) read; a larger one is refused with 431.
pub const MAX_HEAD_BYTES: usize = 8 << 10;
/// How long a client may take to send its request head or to take a response.
const IO_TIMEOUT: Duration = Duration::from_secs(5);

/// Reads the request head: the bytes up to the blank line, or `Err(code)`. The whole head must
/// arrive within [`IO_TIMEOUT`] (a client trickling bytes cannot hold a connection longer).
fn read_head(stream: &mut TcpStream) -> Result<Vec<u8>, u16> {
    let start = std::time::Instant::now();
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        if buf.windows(4).any(|w| w == b"\r\n\r\n") {
            return Ok(buf);
        }
        if buf.len() > MAX_HEAD_BYTES {
            return Err(431);
        }
        let left = IO_TIMEOUT.saturating_sub(start.elapsed());
        if left.is_zero() || stream.set_read_timeout(Some(left)).is_err() {
            return Err(408);
        }
        match stream.read(&mut chunk) {
            Ok(0) | Err(_) => return Err(400),
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
    }
}

/// One connection, on its own thread.
pub fn handle(server: &Arc<Server>, mut stream: TcpStream) {
    let _ = stream.set_read_timeout(Some(IO_TIMEOUT));
    let _ = stream.set_write_timeout(Some(IO_TIMEOUT));
    let head = match read_head(&mut stream) {
        Ok(h) => h,
        Err(431) => {
            return error_text(
                &mut stream,
                431,
                &format!("the request head is larger than {MAX_HEAD_BYTES} bytes"),
            );
        }
        Err(408) => return error_text(&mut stream, 408, "the request head took too long"),
        Err(code) => return error_text(&mut stream, code, "incomplete request"),
    };
    let mut headers = [httparse::EMPTY_HEADER; 32];
    let mut req = httparse::Request::new(&mut headers);
    match req.parse(&head) {
        Ok(httparse::Status::Complete(_)) => {}
        Err(httparse::Error::TooManyHeaders) => {
            return error_text(&mut stream, 431, "more than 32 headers");
        }
        _ => return error_text(&mut stream, 400, "malformed request"),
    }
    let header = |name: &str| {
        req.headers
            .iter()
            .find(|h| h.name.eq_ignore_ascii_case(name))
            .map(|h| String::from_utf8_lossy(h.value).into_owned())
    };
    let method = req.method.unwrap_or("");
    let target = req.path.unwrap_or("");
    if method != "GET" {
        return error_text(&mut stream, 405, "only GET is served");
    }
    let length = header("content-length").map(|v| v.trim().to_string());
    if header("transfer-encoding").is_some() || length.is_some_and(|l| l != "0") {
        return error_text(&mut stream, 413, "requests carry no body");
    }
    let host = header("host").unwrap_or_default();
    if !server.allows(&host) {
        return error_text(&mut stream, 403, &format!("unknown Host {host:?}"));
    }
    let path = target.split(['?', '#']).next().unwrap_or("");
    let decoded = percent_decode(path);
    if decoded.split(['/', '\\']).any(|part| part == "..") || decoded.contains('\0') {
        return error_text(
            &mut stream,
            400,
            "a path may not leave the scene's folder (`..`)",
        );
    }
    let shared = &server.shared;
    match decoded.as_str() {
        "/" | "/index.html" => respond(
            &mut stream,
            200,
            "text/html; charset=utf-8",
            PAGE.as_bytes(),
        ),
        "/frame.png" => match lock(&shared.latest).clone() {
            Some(f) => respond(&mut stream, 200, "image/png", &f.png),
            None => error_text(&mut stream, 503, "no frame rendered yet"),
        },
        "/frame.json" => match lock(&shared.latest).clone() {
            Some(f) => respond(&mut stream, 200, "application/json", f.meta.as_bytes()),
            None => error_text(&mut stream, 503, "no frame rendered yet"),
        },
        "/status.json" => {
            let (_, status) = shared.status(server.viewers.load(Ordering::SeqCst));
            respond(&mut stream, 200, "application/json", status.as_bytes());
        }
        "/ws" => {
            let key = header("sec-websocket-key");
            let upgrade = header("upgrade").is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
            let origin_ok = header("origin").is_none_or(|o| {
                let o = o.trim_start_matches("http://");
                server.allows(o)
            });
            match key {
                _ if !origin_ok => error_text(
                    &mut stream,
                    403,
                    "the WebSocket is for this server's own page",
                ),
                Some(key) if upgrade => crate::socket::session(server, stream, key.trim()),
                _ => error_text(
                    &mut stream,
                    400,
                    "/ws is a WebSocket: send Upgrade: websocket",
                ),
            }
        }
        p => match p
            .strip_prefix("/files/")
            .and_then(|rel| scene_file(shared, rel))
        {
            Some(bytes) => respond(&mut stream, 200, "text/plain; charset=utf-8", &bytes),
            None => error_text(
                &mut stream,
                404,
                &format!("{p}: not served (the page is at /)"),
            ),
        },
    }
}

/// A file of the scene by its path relative to the scene's folder, if it is one.
fn scene_file(shared: &Shared, rel: &str) -> Option<Vec<u8>> {
    let dir = shared.scene_path.parent()?;
    let files = lock(&shared.control).files.clone();
    let file = files.iter().find(|f| {
        f.strip_prefix(dir)
            .is_ok_and(|r| r == std::path::Path::new(rel))
    })?;
    std::fs::read(file).ok()
}

/// `%XX` escapes decoded (so `%2e%2e` is seen as `..`); invalid escapes stay as written.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::Rate;

    #[test]
    fn escapes_decode_and_the_bucket_empties() {
        assert_eq!(percent_decode("/files/%2e%2e/x%20y"), "/files/../x y");
        assert_eq!(percent_decode("/a%2"), "/a%2");
        assert_eq!(percent_decode("/a%zz%41"), "/a%zzA");
        let r = Rate::new(5.0);
        let allowed = (0..20).filter(|_| r.allow()).count();
        // Five at once, and at most one more refilled while the loop ran.
        assert!((5..=6).contains(&allowed), "{allowed}");
    }
}
