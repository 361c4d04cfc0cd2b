//! One page's WebSocket: the newest frame and status pushed as they change (a slow page skips
//! frames rather than queueing them), the page's commands applied as they arrive. Messages are
//! capped at [`MAX_MESSAGE_BYTES`]; more than [`MESSAGES_PER_SECOND`] a second are answered
//! with an error and dropped.

use crate::http::{MAX_VIEWERS, Rate, Server, error_text};
use crate::protocol;
use serde_json::json;
use std::io::ErrorKind;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tungstenite::protocol::{CloseFrame, Role, WebSocketConfig, frame::coding::CloseCode};
use tungstenite::{Error, Message, WebSocket};

/// Largest message a page may send (its commands are tens of bytes).
pub const MAX_MESSAGE_BYTES: usize = 16 << 10;
/// Commands a page may send per second: a drag sends one per animation frame (60).
pub const MESSAGES_PER_SECOND: f64 = 240.0;
/// How long a read waits before the loop looks for a new frame to send.
const POLL: Duration = Duration::from_millis(4);

/// Counts a viewer while it lives.
struct Viewer<'a>(&'a Server);

impl Drop for Viewer<'_> {
    fn drop(&mut self) {
        self.0.viewers.fetch_sub(1, Ordering::SeqCst);
    }
}

pub fn session(server: &Arc<Server>, mut stream: TcpStream, key: &str) {
    let n = server.viewers.fetch_add(1, Ordering::SeqCst);
    let _viewer = Viewer(server);
    if n >= MAX_VIEWERS {
        return error_text(
            &mut stream,
            503,
            &format!(
                "the view is already open in {MAX_VIEWERS} tabs or windows; close one to open \
                 it here (they all share one camera)"
            ),
        );
    }
    let accept = tungstenite::handshake::derive_accept_key(key.as_bytes());
    let response = format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {accept}\r\n\r\n"
    );
    if std::io::Write::write_all(&mut stream, response.as_bytes()).is_err()
        || stream.set_read_timeout(Some(POLL)).is_err()
    {
        return;
    }
    let _ = stream.set_nodelay(true);
    let mut config = WebSocketConfig::default();
    config.max_message_size = Some(MAX_MESSAGE_BYTES);
    config.max_frame_size = Some(MAX_MESSAGE_BYTES);
    let mut ws = WebSocket::from_raw_socket(stream, Role::Server, Some(config));
    let shared = &server.shared;
    let rate = Rate::new(MESSAGES_PER_SECOND);
    let (mut sent_frame, mut sent_status) = (0u64, (0u64, 0usize));
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            let _ = ws.close(Some(CloseFrame {
                code: CloseCode::Away,
                reason: "illum view stopped".into(),
            }));
            let _ = ws.flush();
            return;
        }
        // Status and frame are looked at without building anything unless they changed.
        let version = (shared.status_id(), server.viewers.load(Ordering::SeqCst));
        if version != sent_status {
            let (_, status) = shared.status(version.1);
            if ws.send(Message::text(status)).is_err() {
                return;
            }
            sent_status = version;
        }
        if let Some(f) = shared.frame_after(sent_frame) {
            if ws.send(Message::text(f.meta)).is_err() || ws.send(Message::binary(f.png)).is_err() {
                return;
            }
            sent_frame = f.id;
        }
        let reply = match ws.read() {
            Ok(Message::Text(t)) if !rate.allow() => Some(bad(&format!(
                "more than {MESSAGES_PER_SECOND} messages a second: this one ({} bytes) was dropped",
                t.len()
            ))),
            Ok(Message::Text(t)) => match protocol::parse(&t) {
                Ok(cmd) => match shared.apply(cmd) {
                    Ok(v) => v.map(|v| v.to_string()),
                    Err(e) => Some(bad(&e)),
                },
                Err(e) => Some(bad(&e)),
            },
            Ok(Message::Binary(_)) => Some(bad("binary messages are not accepted; send JSON text")),
            Ok(_) => None,
            Err(Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                None
            }
            Err(Error::Capacity(e)) => {
                let _ = ws.close(Some(CloseFrame {
                    code: CloseCode::Size,
                    reason: format!("{e} (at most {MAX_MESSAGE_BYTES} bytes)").into(),
                }));
                let _ = ws.flush();
                return;
            }
            Err(_) => return,
        };
        if let Some(r) = reply
            && ws.send(Message::text(r)).is_err()
        {
            return;
        }
    }
}

fn bad(message: &str) -> String {
    json!({"type": "bad_request", "message": message}).to_string()
}
