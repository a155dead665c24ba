//! Issue 30 row 7: HTTP/2 (h2c with prior knowledge) under the same limits as HTTP/1.
//! Before, an h2c connection had no idle or header bound at all: one that sent nothing after
//! its preface, only PINGs, or a HEADERS frame it never finished stayed open for good, and
//! `max_connections` of them shut every new client out.
//!
//! Raw frames where a client must misbehave; the `h2` crate where it must be correct.

use crate::common::{case_body, metric_in, spawn_app_with, TestApp};
use bytes::Bytes;
use head_impact::config::Settings;
use serde_json::Value;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const IDLE: Duration = Duration::from_millis(500);
const GRACE: Duration = Duration::from_millis(500);
/// How long a test waits for what must happen (a liveness guard, not a measurement).
const LIVENESS: Duration = Duration::from_secs(10);

const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
const HEADERS: u8 = 0x1;
const RST_STREAM: u8 = 0x3;
const SETTINGS: u8 = 0x4;
const PING: u8 = 0x6;
const GOAWAY: u8 = 0x7;
const ACK: u8 = 0x1;
const END_HEADERS: u8 = 0x4;

fn short_idle(s: &mut Settings) {
    s.server.idle_timeout_ms = IDLE.as_millis() as u64;
    s.server.header_read_timeout_ms = GRACE.as_millis() as u64;
}

fn frame(kind: u8, flags: u8, stream: u32, payload: &[u8]) -> Vec<u8> {
    let len = u32::try_from(payload.len()).unwrap().to_be_bytes();
    let mut out = vec![len[1], len[2], len[3], kind, flags];
    out.extend_from_slice(&stream.to_be_bytes());
    out.extend_from_slice(payload);
    out
}

/// A HEADERS block (HPACK, no dynamic table) of `POST path` with a JSON body to come.
fn post_headers(path: &str) -> Vec<u8> {
    let mut block = vec![0x83, 0x86]; // :method POST, :scheme http (static table)
    block.push(0x04); // :path, literal value without indexing
    block.push(u8::try_from(path.len()).unwrap());
    block.extend_from_slice(path.as_bytes());
    block.extend_from_slice(&[0x01, 1, b'x']); // :authority x
    block.push(0x00); // content-type, literal name and value without indexing
    block.push(12);
    block.extend_from_slice(b"content-type");
    block.push(16);
    block.extend_from_slice(b"application/json");
    block
}

/// A raw connection that has sent the preface and its (empty) SETTINGS.
async fn open_h2c(app: &TestApp) -> TcpStream {
    let mut stream = TcpStream::connect(("127.0.0.1", app.port)).await.unwrap();
    stream.write_all(PREFACE).await.unwrap();
    stream.write_all(&frame(SETTINGS, 0, 0, &[])).await.unwrap();
    stream
}

/// What the server sent on a raw connection until it closed it.
#[derive(Debug, Default)]
struct Seen {
    /// The connection ended (end of stream or a reset) within the liveness guard.
    closed: bool,
    after: Duration,
    goaway: bool,
    pings: usize,
    /// (stream, error code) of each RST_STREAM.
    resets: Vec<(u32, u32)>,
    /// The parameters of the server's first SETTINGS frame.
    settings: Vec<(u16, u32)>,
}

/// What a raw client answers.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reply {
    /// The server's SETTINGS and PINGs, as a live peer does.
    Everything,
    /// The server's SETTINGS only: a peer gone dead.
    NoPings,
    /// Nothing (a client in the middle of a header block may send only CONTINUATION).
    Nothing,
}

/// Reads frames until the server closes the connection (or [`LIVENESS`] passes), answering
/// as `reply` says and sending a PING of its own every `ping_every`.
async fn until_closed(mut stream: TcpStream, reply: Reply, ping_every: Option<Duration>) -> Seen {
    until(&mut stream, reply, ping_every, |_| false).await
}

/// [`until_closed`], or until what the server sent satisfies `enough`.
async fn until(
    stream: &mut TcpStream,
    reply: Reply,
    ping_every: Option<Duration>,
    enough: fn(&Seen) -> bool,
) -> Seen {
    let started = Instant::now();
    let deadline = tokio::time::Instant::now() + LIVENESS;
    let (mut read, mut write) = stream.split();
    let mut seen = Seen::default();
    let mut pending: Vec<u8> = Vec::new();
    let mut ticks = tokio::time::interval(ping_every.unwrap_or(LIVENESS));
    let mut buf = vec![0u8; 16 * 1024];
    loop {
        // Every whole frame read so far.
        while pending.len() >= 9 {
            let len = u32::from_be_bytes([0, pending[0], pending[1], pending[2]]) as usize;
            if pending.len() < 9 + len {
                break;
            }
            let (kind, flags) = (pending[3], pending[4]);
            let stream_id = u32::from_be_bytes(pending[5..9].try_into().unwrap()) & 0x7fff_ffff;
            let payload: Vec<u8> = pending[9..9 + len].to_vec();
            pending.drain(..9 + len);
            match kind {
                SETTINGS if flags & ACK == 0 => {
                    if seen.settings.is_empty() {
                        seen.settings = payload
                            .chunks(6)
                            .map(|p| {
                                (
                                    u16::from_be_bytes([p[0], p[1]]),
                                    u32::from_be_bytes([p[2], p[3], p[4], p[5]]),
                                )
                            })
                            .collect();
                    }
                    if reply != Reply::Nothing {
                        let _ = write.write_all(&frame(SETTINGS, ACK, 0, &[])).await;
                    }
                }
                PING if flags & ACK == 0 => {
                    seen.pings += 1;
                    if reply == Reply::Everything {
                        let _ = write.write_all(&frame(PING, ACK, 0, &payload)).await;
                    }
                }
                GOAWAY => seen.goaway = true,
                RST_STREAM => seen.resets.push((
                    stream_id,
                    u32::from_be_bytes(payload[..4].try_into().unwrap()),
                )),
                _ => {}
            }
            if enough(&seen) {
                return seen;
            }
        }
        tokio::select! {
            read = read.read(&mut buf) => match read {
                Ok(0) | Err(_) => {
                    seen.closed = true;
                    seen.after = started.elapsed();
                    return seen;
                }
                Ok(n) => pending.extend_from_slice(&buf[..n]),
            },
            _ = ticks.tick(), if ping_every.is_some() => {
                let _ = write.write_all(&frame(PING, 0, 0, b"client!!")).await;
            }
            () = tokio::time::sleep_until(deadline) => return seen,
        }
    }
}

#[tokio::test]
async fn an_idle_h2c_connection_is_closed_after_the_idle_timeout() {
    let app = spawn_app_with(short_idle).await;
    let seen = until_closed(open_h2c(&app).await, Reply::Everything, None).await;
    assert!(seen.closed, "the idle h2c connection stayed open: {seen:?}");
    assert!(seen.goaway, "closed without a GOAWAY: {seen:?}");
    assert!(
        seen.after >= IDLE - Duration::from_millis(50),
        "closed after {:?}, before the idle timeout",
        seen.after
    );
}

#[tokio::test]
async fn a_connection_that_only_sends_pings_is_closed() {
    let app = spawn_app_with(short_idle).await;
    let stream = open_h2c(&app).await;
    let seen = until_closed(stream, Reply::Everything, Some(Duration::from_millis(100))).await;
    assert!(seen.closed, "PINGs kept the connection open: {seen:?}");
    assert!(seen.goaway, "{seen:?}");
}

#[tokio::test]
async fn a_headers_frame_never_finished_does_not_hold_the_connection() {
    let app = spawn_app_with(short_idle).await;
    let mut stream = open_h2c(&app).await;
    let handshake = until(&mut stream, Reply::Everything, None, |s| {
        !s.settings.is_empty()
    })
    .await;
    assert!(!handshake.closed);
    // The start of a header block, without END_HEADERS: a CONTINUATION must follow, and never
    // does (any other frame would be a protocol error, which the server closes on at once).
    let block = post_headers("/impact");
    stream
        .write_all(&frame(HEADERS, 0, 1, &block[..4]))
        .await
        .unwrap();
    let seen = until_closed(stream, Reply::Nothing, None).await;
    assert!(
        seen.closed,
        "the unfinished HEADERS kept the connection open: {seen:?}"
    );
}

#[tokio::test]
async fn idle_h2c_connections_at_the_cap_stop_shutting_out_new_clients() {
    const CAP: usize = 4;
    let app = spawn_app_with(|s| {
        short_idle(s);
        s.server.max_connections = CAP;
    })
    .await;
    let mut idle = Vec::new();
    for _ in 0..CAP {
        idle.push(open_h2c(&app).await);
    }
    // The cap is reached: the next client is closed unanswered.
    let mut shut_out = app
        .raw("GET /health HTTP/1.1\r\nhost: x\r\n\r\n", b"")
        .await;
    let mut answer = Vec::new();
    let read = tokio::time::timeout(LIVENESS, shut_out.read_to_end(&mut answer)).await;
    assert!(
        matches!(read, Ok(Ok(0)) | Ok(Err(_))),
        "a client beyond the cap was answered: {}",
        String::from_utf8_lossy(&answer)
    );
    // Once the idle timeout has passed, new clients are answered again.
    let started = Instant::now();
    loop {
        let health = tokio::time::timeout(
            Duration::from_secs(1),
            app.client.get(format!("{}/health", app.address)).send(),
        )
        .await;
        if matches!(&health, Ok(Ok(response)) if response.status() == 200) {
            break;
        }
        assert!(
            started.elapsed() < LIVENESS,
            "idle h2c connections shut new clients out for good"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    for stream in idle {
        let seen = until_closed(stream, Reply::Everything, None).await;
        assert!(seen.closed, "{seen:?}");
    }
    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(metric_in(&metrics, "head_impact_connections_refused_total") >= 1.0);
}

/// An h2 client connection (the `h2` crate) to the app.
async fn h2_client(app: &TestApp) -> h2::client::SendRequest<Bytes> {
    let tcp = TcpStream::connect(("127.0.0.1", app.port)).await.unwrap();
    let (client, connection) = h2::client::handshake(tcp).await.unwrap();
    tokio::spawn(async move {
        let _ = connection.await;
    });
    client
}

fn h2_post(app: &TestApp, path: &str, content_type: &str) -> axum::http::Request<()> {
    axum::http::Request::post(format!("http://127.0.0.1:{}{path}", app.port))
        .header("content-type", content_type)
        .body(())
        .unwrap()
}

/// The rest of an h2 body, capacity released as it is read.
async fn read_body(body: &mut h2::RecvStream) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(chunk) = body.data().await {
        let chunk = chunk.expect("the answer reads");
        let _ = body.flow_control().release_capacity(chunk.len());
        out.extend_from_slice(&chunk);
    }
    out
}

#[tokio::test]
async fn an_h2c_post_impact_is_answered_as_over_http1() {
    let app = spawn_app_with(short_idle).await;
    let mut client = h2_client(&app).await.ready().await.unwrap();
    let (answer, mut body) = client
        .send_request(h2_post(&app, "/impact", "application/json"), false)
        .unwrap();
    body.send_data(Bytes::from(case_body(0)), true).unwrap();
    let response = answer.await.unwrap();
    assert_eq!(response.status(), 200);
    let h2_answer = read_body(&mut response.into_body()).await;
    let over_http1 = app.post_impact(case_body(0)).await.bytes().await.unwrap();
    assert_eq!(h2_answer, over_http1);
}

#[tokio::test]
async fn a_streamed_h2_batch_longer_than_the_idle_timeout_is_not_cut() {
    const LINES: usize = 8;
    let gap = Duration::from_millis(250);
    let app = spawn_app_with(short_idle).await;
    let mut client = h2_client(&app).await.ready().await.unwrap();
    let mut request = h2_post(&app, "/impact/batch", "application/x-ndjson");
    request
        .headers_mut()
        .insert("accept", "application/x-ndjson".parse().unwrap());
    let (answer, mut upload) = client.send_request(request, false).unwrap();
    let line = |i: usize| {
        crate::common::edited_case(|r| {
            r["impactor"]["velocity"] = serde_json::json!(3.0 + i as f64 * 1e-3);
            r["output"] = serde_json::json!({"samples": 16});
        }) + "\n"
    };
    upload.send_data(Bytes::from(line(0)), false).unwrap();
    let response = answer.await.unwrap();
    assert_eq!(response.status(), 200);
    let mut body = response.into_body();
    let mut pending = Vec::new();
    let started = Instant::now();
    // One line up, its answer down, then a pause: the request lasts 4 x the idle timeout
    // plus its grace, with no request starting on the connection meanwhile.
    for i in 0..LINES {
        if i > 0 {
            tokio::time::sleep(gap).await;
            upload
                .send_data(Bytes::from(line(i)), i + 1 == LINES)
                .unwrap();
        }
        let answer: Value = loop {
            if let Some(at) = pending.iter().position(|&b| b == b'\n') {
                let line: Vec<u8> = pending.drain(..=at).collect();
                break serde_json::from_slice(&line).unwrap();
            }
            let chunk = tokio::time::timeout(LIVENESS, body.data())
                .await
                .expect("an answer line within the liveness guard")
                .unwrap_or_else(|| panic!("the answer ended after {i} lines"))
                .expect("the streamed answer was cut");
            let _ = body.flow_control().release_capacity(chunk.len());
            pending.extend_from_slice(&chunk);
        };
        assert_eq!(answer["index"], i, "{answer}");
        assert!(answer["result"]["peak_force"].as_f64().unwrap() > 0.0);
    }
    assert!(read_body(&mut body).await.is_empty());
    assert!(started.elapsed() > IDLE + GRACE);
}

#[tokio::test]
async fn a_peer_that_stops_answering_pings_is_closed_with_a_request_in_progress() {
    let app = spawn_app_with(|s| {
        s.server.http2_keepalive_interval_ms = 300;
        s.server.request_timeout_ms = 60_000;
    })
    .await;
    let mut stream = open_h2c(&app).await;
    // A POST /impact whose body never comes: in progress until the request timeout.
    stream
        .write_all(&frame(HEADERS, END_HEADERS, 1, &post_headers("/impact")))
        .await
        .unwrap();
    let seen = until_closed(stream, Reply::NoPings, None).await;
    assert!(
        seen.closed,
        "a peer that answers no PING held its connection: {seen:?}"
    );
    assert!(seen.pings >= 1, "{seen:?}");
}

#[tokio::test]
async fn streams_beyond_http2_max_streams_are_refused() {
    const MAX_STREAMS: u32 = 3;
    let app = spawn_app_with(|s| {
        s.server.http2_max_streams = MAX_STREAMS;
        s.server.request_timeout_ms = 60_000;
    })
    .await;
    let mut stream = open_h2c(&app).await;
    // MAX_STREAMS + 1 POSTs whose bodies never come: the last is one too many.
    let ids: Vec<u32> = (0..=MAX_STREAMS).map(|i| 2 * i + 1).collect();
    for &id in &ids {
        stream
            .write_all(&frame(HEADERS, END_HEADERS, id, &post_headers("/impact")))
            .await
            .unwrap();
    }
    let seen = until(&mut stream, Reply::Everything, None, |seen| {
        !seen.resets.is_empty()
    })
    .await;
    assert!(
        seen.settings.contains(&(0x3, MAX_STREAMS)),
        "SETTINGS_MAX_CONCURRENT_STREAMS is not {MAX_STREAMS}: {:?}",
        seen.settings
    );
    // REFUSED_STREAM (0x7) on the last stream only.
    assert_eq!(seen.resets, [(*ids.last().unwrap(), 0x7)]);
}
