//! `illum view` end to end: the real binary on a free loopback port, spoken to over HTTP and
//! its WebSocket as the page speaks to it.

mod common;

use common::{SceneText, scratch, write};
use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::{Message, WebSocket};

/// How long any one expected message may take (generous: CI machines are shared).
const PATIENCE: Duration = Duration::from_secs(60);

struct Viewer {
    child: Child,
    /// `127.0.0.1:PORT`
    addr: String,
}

impl Drop for Viewer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(scene: &Path) -> Viewer {
    let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(["view", scene.to_str().unwrap(), "--threads", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("illum view starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .trim()
        .strip_prefix("illum view: http://")
        .and_then(|r| r.strip_suffix('/'))
        .unwrap_or_else(|| panic!("the first line is the URL: {line:?}"))
        .to_string();
    assert!(
        addr.starts_with("127.0.0.1:"),
        "loopback by default: {addr}"
    );
    Viewer { child, addr }
}

/// One raw HTTP request; (status, body).
fn request(addr: &str, raw: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    s.write_all(raw.as_bytes()).unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out);
    let code = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("an HTTP response to {raw:?}: {text:?}"));
    let body = out
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map_or(Vec::new(), |i| out[i + 4..].to_vec());
    (code, body)
}

fn get(addr: &str, path: &str) -> (u16, Vec<u8>) {
    request(
        addr,
        &format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n"),
    )
}

fn socket(addr: &str) -> WebSocket<TcpStream> {
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(PATIENCE)).unwrap();
    let (ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).expect("handshake");
    ws
}

fn send(ws: &mut WebSocket<TcpStream>, text: &str) {
    ws.send(Message::text(text)).unwrap();
}

/// What the socket delivers next: a JSON message, or a frame (its figures and PNG).
enum Got {
    Json(Value),
    Frame(Value, image::RgbImage),
}

fn next(ws: &mut WebSocket<TcpStream>) -> Got {
    loop {
        match ws.read().expect("the socket stays open") {
            Message::Text(t) => {
                let v: Value = serde_json::from_str(&t).unwrap();
                if v["type"] != "frame" {
                    return Got::Json(v);
                }
                let Message::Binary(png) = ws.read().unwrap() else {
                    panic!("a frame's figures are followed by its PNG");
                };
                let img = image::load_from_memory(&png).unwrap().to_rgb8();
                assert_eq!(
                    (img.width(), img.height()),
                    (
                        v["width"].as_u64().unwrap() as u32,
                        v["height"].as_u64().unwrap() as u32
                    )
                );
                return Got::Frame(v, img);
            }
            _ => continue,
        }
    }
}

/// The first frame that `want` accepts.
fn frame(ws: &mut WebSocket<TcpStream>, want: impl Fn(&Value) -> bool) -> (Value, image::RgbImage) {
    let t = Instant::now();
    while t.elapsed() < PATIENCE {
        if let Got::Frame(v, img) = next(ws)
            && want(&v)
        {
            return (v, img);
        }
    }
    panic!("no such frame");
}

/// The first JSON message that `want` accepts.
fn json(ws: &mut WebSocket<TcpStream>, want: impl Fn(&Value) -> bool) -> Value {
    let t = Instant::now();
    while t.elapsed() < PATIENCE {
        if let Got::Json(v) = next(ws)
            && want(&v)
        {
            return v;
        }
    }
    panic!("no such message");
}

fn scene(background: &str) -> String {
    sized_scene(background, 48, 32)
}

fn sized_scene(background: &str, width: u32, height: u32) -> String {
    SceneText::new(width, height)
        .line(format!("background = {background}"))
        .camera([0.0, 1.0, 5.0], [0.0; 3])
        .point_light([1.0, 4.0, 2.0])
        .phong("m", [0.1; 3], [0.5; 3], [0.5; 3], 10.0)
        .sphere([0.0; 3], 1.0, "m")
        .text()
}

#[test]
fn the_view_serves_moves_reloads_shows_errors_and_stops_on_sigint() {
    let dir = scratch("view-live");
    let path = write(&dir, "s.toml", &scene("[0.0, 0.0, 0.0]"));
    let v = start(&path);
    let (code, page) = get(&v.addr, "/");
    assert_eq!(code, 200);
    let page = String::from_utf8(page).unwrap();
    assert!(
        page.contains("<canvas") && page.contains("new WebSocket"),
        "{page}"
    );

    let mut ws = socket(&v.addr);
    let (first, a) = frame(&mut ws, |f| f["stage"] == "done");
    assert_eq!(first["integrator"], "local");
    // The unmoved view is the scene's own camera: the same pixels `illum render` writes.
    let out = dir.join("render.png");
    common::render(&path, &out, &[]);
    assert_eq!(
        a,
        common::read_png(&out),
        "the view's first frame is `illum render`'s image"
    );
    let (code, png) = get(&v.addr, "/frame.png");
    assert_eq!(code, 200);
    assert_eq!(image::load_from_memory(&png).unwrap().to_rgb8(), a);

    // A camera move: a frame from elsewhere, first the local model while moving (maybe at a
    // lower resolution), then the full frame once still.
    send(&mut ws, r#"{"op":"orbit","dx":60,"dy":0}"#);
    let (moved, b) = frame(&mut ws, |f| {
        f["stage"] == "done" && f["camera"] != first["camera"]
    });
    assert_eq!(
        (moved["width"].as_u64(), moved["height"].as_u64()),
        (Some(48), Some(32))
    );
    assert_ne!(a, b, "the moved camera sees the sphere from the side");

    // An edit on disk: the reloaded scene's frame, its background red in the corner.
    std::fs::write(&path, scene("[1.0, 0.0, 0.0]")).unwrap();
    let (reloaded, c) = frame(&mut ws, |f| f["scene_version"] == 1 && f["stage"] == "done");
    assert_eq!(
        reloaded["camera"], moved["camera"],
        "a reload keeps the view's camera"
    );
    assert_eq!(c.get_pixel(0, 0).0, [255, 0, 0]);

    // A broken edit: the located error, and the last good image still served.
    let broken = scene("[1.0, 0.0, 0.0]").replace("radius = 1.0", "radius = -1.0");
    assert_ne!(broken, scene("[1.0, 0.0, 0.0]"));
    std::fs::write(&path, &broken).unwrap();
    let status = json(&mut ws, |m| {
        m["type"] == "status" && !m["scene_error"].is_null()
    });
    let err = &status["scene_error"];
    let line = broken.lines().position(|l| l == "radius = -1.0").unwrap() + 1;
    assert_eq!(err["location"]["line"], line, "{err}");
    assert_eq!(err["location"]["column"], 10, "{err}");
    assert_eq!(err["key"], "object[0].radius", "{err}");
    assert!(
        err["text"]
            .as_str()
            .unwrap()
            .contains(&format!("{line} | radius = -1.0")),
        "{err}"
    );
    let (_, png) = get(&v.addr, "/frame.png");
    assert_eq!(image::load_from_memory(&png).unwrap().to_rgb8(), c);

    // SIGINT: the sockets are closed and the process exits 0.
    let mut v = v;
    let pid = v.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let t = Instant::now();
    let status = loop {
        if let Some(s) = v.child.try_wait().unwrap() {
            break s;
        }
        assert!(t.elapsed() < PATIENCE, "illum view did not stop on SIGINT");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    v.child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(status.success(), "{status:?}: {stderr}");
    assert!(stderr.contains("illum view: stopped"), "{stderr}");
    let closed = loop {
        match ws.read() {
            Ok(Message::Close(c)) => break c,
            Ok(_) => continue,
            Err(e) => panic!("a close frame before the end: {e}"),
        }
    };
    assert_eq!(closed.unwrap().reason.as_str(), "illum view stopped");
}

#[test]
fn the_path_tracer_refines_and_the_local_image_shows_its_error() {
    let dir = scratch("view-path");
    // Large enough that a slice of samples outlasts the socket's poll, so a refining frame is
    // seen (a page is sent the newest frame only).
    let path = write(&dir, "s.toml", &sized_scene("[0.2, 0.2, 0.2]", 120, 80));
    let v = start(&path);
    let mut ws = socket(&v.addr);
    frame(&mut ws, |f| f["stage"] == "done");
    send(&mut ws, r#"{"op":"integrator","value":"path"}"#);
    let (first, _) = frame(&mut ws, |f| f["chosen_integrator"] == "path");
    // The local preview at full resolution comes first, unless the first slice replaced it
    // before the socket sent it.
    let shown = (first["stage"].as_str(), first["integrator"].as_str());
    assert!(
        shown == (Some("preview"), Some("local")) || shown == (Some("refining"), Some("path")),
        "{first}"
    );
    let (refining, _) = frame(&mut ws, |f| f["stage"] == "refining");
    let (done, _) = frame(&mut ws, |f| {
        f["stage"] == "done" && f["integrator"] == "path"
    });
    assert!(refining["spp"].as_u64() < done["spp"].as_u64());
    assert_eq!(done["spp"], 256);
    // The converged image is the reference of the same view under the local model.
    send(&mut ws, r#"{"op":"integrator","value":"local"}"#);
    let (local, _) = frame(&mut ws, |f| {
        f["stage"] == "done" && f["integrator"] == "local"
    });
    let e = local["error"]["relmse"]
        .as_f64()
        .expect("an error against the path render");
    assert!(e > 0.0 && e.is_finite(), "{local}");
    assert_eq!(local["error"]["against"], "path, 256 spp");

    // Save: the camera into a copy of the scene, the image beside it.
    send(&mut ws, r#"{"op":"orbit","dx":30,"dy":10}"#);
    frame(&mut ws, |f| f["stage"] == "done" && f["error"].is_null());
    send(&mut ws, r#"{"op":"save"}"#);
    let saved = json(&mut ws, |m| m["type"] == "saved");
    let copy = dir.join("s.view-1.toml");
    assert_eq!(saved["scene"], copy.display().to_string());
    let out = dir.join("copy.png");
    common::render(&copy, &out, &[]);
    assert_eq!(
        common::read_png(&dir.join("s.view-1.png")),
        common::read_png(&out)
    );
}

#[test]
fn bad_requests_get_errors_and_the_server_keeps_serving() {
    let dir = scratch("view-bad");
    let path = write(&dir, "s.toml", &scene("[0.0, 0.0, 0.0]"));
    let v = start(&path);
    let a = v.addr.as_str();
    let ok = |what: &str| assert_eq!(get(a, "/").0, 200, "still serving after {what}");
    let threads = || {
        let status = std::fs::read_to_string(format!("/proc/{}/status", v.child.id()));
        status.ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Threads:"))
                .and_then(|n| n.trim().parse::<u32>().ok())
        })
    };
    // Settled: the first frame rendered, no connection open.
    frame(&mut socket(a), |f| f["stage"] == "done");
    std::thread::sleep(Duration::from_millis(300));
    let before = threads();
    assert_eq!(get(a, "/nope").0, 404);
    ok("an unknown path");
    assert_eq!(get(a, "/files/../../etc/passwd").0, 400);
    assert_eq!(get(a, "/files/%2e%2e/s.toml").0, 400);
    assert_eq!(get(a, "/files/s.toml").0, 200, "the scene's own file");
    ok("`..`");
    let big = format!(
        "GET / HTTP/1.1\r\nHost: {a}\r\nX-Pad: {}\r\n\r\n",
        "x".repeat(10_000)
    );
    assert_eq!(request(a, &big).0, 431);
    let body = format!("GET / HTTP/1.1\r\nHost: {a}\r\nContent-Length: 5\r\n\r\nhello");
    assert_eq!(request(a, &body).0, 413);
    assert_eq!(
        request(a, &format!("POST / HTTP/1.1\r\nHost: {a}\r\n\r\n")).0,
        405
    );
    assert_eq!(
        request(a, "GET / HTTP/1.1\r\nHost: evil.example:80\r\n\r\n").0,
        403
    );
    assert_eq!(request(a, "\x16\x03\x01garbage\r\n\r\n").0, 400);
    ok("oversize and malformed requests");

    // Over the socket: malformed JSON and unknown commands are answered, the socket stays.
    let mut ws = socket(a);
    for bad in [
        "{not json",
        r#"{"op":"fly"}"#,
        r#"{"op":"zoom","steps":"far"}"#,
        "[]",
    ] {
        send(&mut ws, bad);
        let reply = json(&mut ws, |m| m["type"] == "bad_request");
        assert!(!reply["message"].as_str().unwrap().is_empty());
    }
    send(&mut ws, r#"{"op":"zoom","steps":2}"#);
    frame(&mut ws, |f| {
        f["stage"] == "done" && f["camera"]["eye"][2].as_f64() > Some(5.0)
    });
    // An oversize message closes that socket with 1009; the server goes on.
    send(&mut ws, &format!(r#"{{"op":"{}"}}"#, "x".repeat(20_000)));
    let close = loop {
        match ws.read() {
            Ok(Message::Close(c)) => break c.unwrap(),
            Ok(_) => continue,
            Err(e) => panic!("a close frame: {e}"),
        }
    };
    assert_eq!(u16::from(close.code), 1009);
    // A page from another origin may not drive the view.
    let foreign = format!(
        "GET /ws HTTP/1.1\r\nHost: {a}\r\nOrigin: http://evil.example\r\nUpgrade: websocket\r\n\
         Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\
         Sec-WebSocket-Version: 13\r\n\r\n"
    );
    assert_eq!(request(a, &foreign).0, 403);

    // Four tabs share the view; a fifth is refused with a reason.
    let mut tabs: Vec<_> = (0..4).map(|_| socket(a)).collect();
    for t in &mut tabs {
        frame(t, |f| f["stage"] == "done");
    }
    let stream = TcpStream::connect(a).unwrap();
    match tungstenite::client(format!("ws://{a}/ws"), stream) {
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(r))) => {
            assert_eq!(r.status(), 503);
        }
        other => panic!("a refusal, not {:?}", other.map(|_| ())),
    }
    let upgrade = foreign.replace("Origin: http://evil.example\r\n", "");
    let (code, body) = request(a, &upgrade);
    let body = String::from_utf8_lossy(&body);
    assert_eq!(code, 503, "{body}");
    assert!(body.contains("already open in 4 tabs"), "{body}");
    drop(tabs);

    // A thousand requests as fast as eight threads send them: those past the rate are 429, and
    // no more are served than the bucket allows in the time they took.
    let t = Instant::now();
    let codes: Vec<u16> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..8)
            .map(|_| {
                s.spawn(|| {
                    (0..125)
                        .map(|_| get(a, "/status.json").0)
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    let seconds = t.elapsed().as_secs_f64();
    let served = codes.iter().filter(|c| **c == 200).count();
    let limited = codes.iter().filter(|c| **c == 429).count();
    assert_eq!(served + limited, 1000, "every request answered 200 or 429");
    let allowed = illum_view_rate() * (1.0 + seconds) + 1.0;
    assert!(
        (served as f64) <= allowed,
        "{served} served in {seconds:.2} s"
    );
    std::thread::sleep(Duration::from_millis(1100));
    ok("a thousand requests");
    let mut ws = socket(a);
    frame(&mut ws, |f| f["stage"] == "done");
    drop(ws);
    // Every connection's thread ends (each within its poll or timeout): as many threads as
    // before the first request.
    let t = Instant::now();
    while threads() != before && t.elapsed() < PATIENCE {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(threads(), before, "threads before the requests and after");
}

/// The server's request rate (requests a second, and its burst): `server::RATE_PER_SECOND`.
fn illum_view_rate() -> f64 {
    200.0
}

#[test]
fn an_edit_of_a_mesh_the_scene_names_reloads_the_view() {
    let dir = scratch("view-mesh");
    let obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";
    write(&dir, "tri.obj", obj);
    let text = SceneText::new(32, 24)
        .camera([0.0, 0.0, 4.0], [0.0; 3])
        .point_light([0.0, 2.0, 4.0])
        .phong("m", [0.1; 3], [0.7; 3], [0.0; 3], 1.0)
        .table("[[object]]\nkind = \"mesh\"\npath = \"tri.obj\"\nmaterial = \"m\"")
        .text();
    let path = write(&dir, "s.toml", &text);
    let v = start(&path);
    let (_, files) = get(&v.addr, "/status.json");
    let files: Value = serde_json::from_slice(&files).unwrap();
    assert_eq!(files["files"], serde_json::json!(["s.toml", "tri.obj"]));
    assert_eq!(
        get(&v.addr, "/files/tri.obj"),
        (200, obj.as_bytes().to_vec())
    );
    let mut ws = socket(&v.addr);
    let (_, before) = frame(&mut ws, |f| f["stage"] == "done");
    // The triangle's apex moves from the top of the frame to the middle.
    write(&dir, "tri.obj", "v -1 -1 0\nv 1 -1 0\nv 0 0.1 0\nf 1 2 3\n");
    let (_, after) = frame(&mut ws, |f| f["scene_version"] == 1 && f["stage"] == "done");
    assert_ne!(before, after);
    let lit = |img: &image::RgbImage, x, y| img.get_pixel(x, y).0 != [0, 0, 0];
    // Row 10 sees y ≈ 0.29 at the centre: inside the first triangle, above the second.
    assert!(
        lit(&before, 16, 10) && !lit(&after, 16, 10),
        "the apex moved below row 10"
    );
}

#[test]
fn a_scene_that_does_not_load_at_start_is_a_located_error_exit_2() {
    let dir = scratch("view-start");
    let broken = scene("[0.0, 0.0, 0.0]").replace("radius = 1.0", "radius = \"big\"");
    let path = write(&dir, "s.toml", &broken);
    let o = common::run(&["view", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = common::stderr(&o);
    let line = broken
        .lines()
        .position(|l| l.starts_with("radius"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("s.toml:{line}:10: `object[0].radius`")),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "no URL for a view that does not start");
}

#[test]
fn a_moved_view_accumulated_in_slices_is_the_render_of_its_saved_copy() {
    let dir = scratch("view-default");
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml"))
            .unwrap()
            .replace("width = 800\nheight = 450", "width = 320\nheight = 180");
    let path = write(&dir, "default.toml", &text);
    let v = start(&path);
    let mut ws = socket(&v.addr);
    frame(&mut ws, |f| f["stage"] == "done");
    // One move, so every frame after it is of the one camera that "save" writes.
    send(&mut ws, r#"{"op":"orbit","dx":-400,"dy":0}"#);
    let (done, shown) = frame(&mut ws, |f| {
        f["stage"] == "done" && f["camera"]["eye"][2].as_f64() < Some(0.0)
    });
    assert_eq!(done["integrator"], "local");
    send(&mut ws, r#"{"op":"save"}"#);
    json(&mut ws, |m| m["type"] == "saved");
    let out = dir.join("copy.png");
    common::render(&dir.join("default.view-1.toml"), &out, &[]);
    let reference = common::read_png(&out);
    // The 16 samples were accumulated in slices of 1, 2, 4, 8 and 1: the same samples as one
    // render of the saved camera, their slice means added in f64 where the render sums them
    // in f32, so a pixel may round to the next level, never further. (A camera off by an ulp
    // flips checker cells near the horizon by tens of levels.)
    assert_eq!(done["spp"], 16);
    let level = |a: &image::Rgb<u8>, b: &image::Rgb<u8>| {
        a.0.iter()
            .zip(b.0)
            .map(|(x, y)| x.abs_diff(y))
            .max()
            .unwrap_or(0)
    };
    let off: Vec<u8> = shown
        .pixels()
        .zip(reference.pixels())
        .map(|(a, b)| level(a, b))
        .filter(|d| *d > 0)
        .collect();
    assert!(off.iter().all(|d| *d == 1), "{off:?}");
    assert!(
        off.len() * 1000 <= (320 * 180),
        "{} pixels a level off",
        off.len()
    );
}
