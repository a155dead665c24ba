//! Issue 30 rows 2, 3, 4, 6 and 9, and the memory after a storm: an answer's size is bounded
//! before it is computed, a stream that makes no progress ends and frees its slot, a client
//! that sends its whole body before it reads is answered every line (real sockets, the real
//! server), and the server runs with the allocator setting that gives memory back.

use crate::common::{cases, read_response, spawn_app_with, validator};
use head_impact::contract::answer::answer_bytes_bound;
use head_impact::contract::ImpactRequest;
use head_impact::contract::Request;
use serde_json::{json, Value};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

fn with_output(request: &Value, output: Value, sensitivities: bool) -> Value {
    let mut request = request.clone();
    request["output"] = output;
    if sensitivities {
        request["sensitivities"] = json!(true);
    }
    request
}

/// The bound weighs an answer before it is solved: it is never below the answer's length, and
/// within a factor 1.4 of it from 4096 samples on (where the history dominates), on every
/// reference case, with and without sensitivities, and for explicit times of the longest
/// number form.
#[test]
fn the_answer_bound_holds_every_reference_answer() {
    let mut checked = 0;
    let all: Vec<Value> = cases()
        .into_iter()
        .chain(crate::common::near_lip_cases())
        .collect();
    for case in &all {
        let request = &case["request"];
        let longest: Vec<f64> = (0..300)
            .map(|k| 1.234_567_890_123_456_7e-300 * f64::from(k + 1))
            .collect();
        let outputs = [2usize, 256, 4096, 65536]
            .iter()
            .map(|&n| json!({ "samples": n }))
            .chain([json!({ "times": longest })]);
        for output in outputs {
            for sensitivities in [false, true] {
                let body = with_output(request, output.clone(), sensitivities).to_string();
                let case = ImpactRequest::from_json_slice(body.as_bytes(), validator()).unwrap();
                let Ok(answer) = head_impact::service::impact(&case) else {
                    continue;
                };
                let bytes = answer.to_json().unwrap().len();
                let bound = answer_bytes_bound(&case);
                assert!(bound >= bytes, "{bound} < {bytes} for {body:.200}");
                if case.output().times_count() >= 4096 {
                    assert!(
                        (bound as f64) < 1.4 * bytes as f64,
                        "{bound} is far above {bytes}"
                    );
                }
                checked += 1;
            }
        }
    }
    // Every output of every case but the solver's refusals.
    assert!(
        checked >= 8 * all.len(),
        "{checked} answers of {} cases",
        all.len()
    );
}

/// Settings where a batch of a few 4096-sample items is too large to answer whole:
/// 16 KiB + 50 x 4096 = 221,184 bytes an item, at most 1 MiB.
fn small_answers(settings: &mut head_impact::config::Settings) {
    settings.limits.max_samples = 4096;
    settings.limits.max_times = 4096;
    settings.limits.max_answer_bytes = 1 << 20;
    settings.server.answer_memory_bytes = 4 << 20;
}

fn items(count: usize, samples: usize) -> Vec<Value> {
    let base = &cases()[0]["request"];
    (0..count)
        .map(|i| {
            let mut item = with_output(base, json!({ "samples": samples }), false);
            item["impactor"]["velocity"] = json!(1.0 + i as f64 * 0.01);
            item
        })
        .collect()
}

#[tokio::test]
async fn a_whole_answer_over_the_limit_is_a_422_naming_what_makes_it_large() {
    let app = spawn_app_with(small_answers).await;
    // Four items fit (884,736 bytes), five do not (1,105,920).
    let fits = app
        .post_json("/impact/batch", Value::from(items(4, 4096)).to_string())
        .await;
    assert_eq!(fits.status(), 200);
    let too_large = app
        .post_json("/impact/batch", Value::from(items(5, 4096)).to_string())
        .await;
    let problem = crate::common::assert_problem(too_large, 422).await;
    assert_eq!(crate::common::error_fields(&problem), ["request body"]);
    let message = problem["errors"][0]["message"].as_str().unwrap();
    assert!(
        message.contains("1105920 bytes") && message.contains("limits.max_answer_bytes"),
        "{message}"
    );
    // Streamed line by line, the same batch is answered.
    let streamed = app
        .post_json(
            "/impact/batch/ndjson",
            Value::from(items(5, 4096)).to_string(),
        )
        .await;
    assert_eq!(streamed.status(), 200);
    let text = streamed.text().await.unwrap();
    assert_eq!(text.lines().filter(|l| l.contains("\"result\"")).count(), 5);

    let sweep = json!({"base": with_output(&cases()[0]["request"], json!({"samples": 4096}), false),
        "parameter": "contact.gamma", "range": {"min": 0.2, "max": 0.8, "points": 5}, "history": true});
    let problem = crate::common::assert_problem(app.post_sweep(&sweep).await, 422).await;
    let mut fields = crate::common::error_fields(&problem);
    fields.sort_unstable();
    assert_eq!(fields, ["base.output.samples", "range.points"]);
    let fewer = json!({"base": sweep["base"], "parameter": "contact.gamma",
        "values": [0.3, 0.4, 0.5, 0.6], "history": true});
    assert_eq!(app.post_sweep(&fewer).await.status(), 200);
    let more = json!({"base": sweep["base"], "parameter": "contact.gamma",
        "values": [0.3, 0.4, 0.5, 0.6, 0.7]});
    let problem = crate::common::assert_problem(app.post_sweep(&more).await, 422).await;
    let mut fields = crate::common::error_fields(&problem);
    fields.sort_unstable();
    assert_eq!(fields, ["base.output.samples", "values"]);
}

/// Row 6: a streamed batch that sends its head and one byte, then nothing, is ended after
/// `server.stream_idle_timeout_ms` with a last line saying so, and gives its in-flight slot
/// back: with `max_in_flight` 2, two such streams stop shutting out other requests.
#[tokio::test]
async fn a_stalled_stream_ends_after_its_idle_timeout_and_frees_its_slot() {
    let app = spawn_app_with(|s| {
        s.server.max_in_flight = 2;
        s.server.stream_idle_timeout_ms = 400;
    })
    .await;
    let head = "POST /impact/batch HTTP/1.1\r\nhost: x\r\ncontent-type: application/x-ndjson\r\ntransfer-encoding: chunked\r\nconnection: close\r\n\r\n";
    let mut stalled = Vec::new();
    for _ in 0..2 {
        stalled.push(app.raw(head, b"1\r\n{\r\n").await);
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    let shut_out = app.post_impact(cases()[0]["request"].to_string()).await;
    assert_eq!(
        shut_out.status(),
        503,
        "both slots are held while the streams last"
    );
    for stream in &mut stalled {
        let (status, _, body) = read_response(stream).await;
        assert_eq!(status, 200);
        let last: Value = serde_json::from_slice(body.trim_ascii()).unwrap();
        assert_eq!(last["index"], 0);
        assert_eq!(last["problem"]["status"], 408);
        let detail = last["problem"]["detail"].as_str().unwrap();
        assert!(detail.contains("server.stream_idle_timeout_ms"), "{detail}");
    }
    assert_eq!(app.metric("head_impact_requests_in_flight").await, 0.0);
    let served = app.post_impact(cases()[0]["request"].to_string()).await;
    assert_eq!(served.status(), 200);
}

/// Row 9: a client that sends its whole body (5,000 lines, 2 MB, whose 63 MB of answers are far more than the stream's window and the socket buffers) before it reads a byte of
/// the answer gets every line: the answers wait in the spool.
#[tokio::test]
async fn a_client_that_sends_everything_before_reading_gets_every_line() {
    let app = spawn_app_with(|_| {}).await;
    let base = cases()[0]["request"].clone();
    let lines = 5_000;
    let mut body = Vec::new();
    for i in 0..lines {
        let mut line = base.clone();
        line["impactor"]["velocity"] = json!(1.0 + i as f64 * 1e-6);
        body.extend_from_slice(line.to_string().as_bytes());
        body.push(b'\n');
    }
    let mut stream = app
        .raw(
            &format!("POST /impact/batch HTTP/1.1\r\nhost: x\r\ncontent-type: application/x-ndjson\r\ncontent-length: {}\r\nconnection: close\r\n\r\n", body.len()),
            b"",
        )
        .await;
    tokio::time::timeout(Duration::from_secs(120), stream.write_all(&body))
        .await
        .expect("the whole body is taken while nothing is read")
        .unwrap();
    let mut answer = Vec::new();
    tokio::time::timeout(Duration::from_secs(120), stream.read_to_end(&mut answer))
        .await
        .expect("the answer within 120 s")
        .unwrap();
    // The body without the chunked framing, whose size lines may fall inside any line.
    let split = answer
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a response head");
    let head = String::from_utf8_lossy(&answer[..split]).to_lowercase();
    assert!(head.starts_with("http/1.1 200"), "{head}");
    let body = if head.contains("transfer-encoding: chunked") {
        crate::common::dechunk(&answer[split + 4..])
    } else {
        answer[split + 4..].to_vec()
    };
    let text = String::from_utf8_lossy(&body);
    let answered: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l:.200}")))
        .collect();
    let results = answered.iter().filter(|a| a["result"].is_object()).count();
    let others: Vec<&Value> = answered
        .iter()
        .filter(|a| !a["result"].is_object())
        .take(3)
        .collect();
    assert_eq!(
        results, lines,
        "every line answered; not a result: {others:?}"
    );
}

/// The server process runs with glibc's mmap threshold fixed (`src/cli/allocator.rs`): it
/// re-executes itself with the tunable, under the same process id.
#[test]
fn the_server_runs_with_a_fixed_mmap_threshold() {
    let (mut server, _) = crate::common::start_binary_with(&[]);
    let environ = std::fs::read(format!("/proc/{}/environ", server.id())).unwrap();
    server.kill().unwrap();
    server.wait().unwrap();
    let tunables = environ
        .split(|&b| b == 0)
        .find_map(|v| v.strip_prefix(b"GLIBC_TUNABLES="))
        .map(|v| String::from_utf8_lossy(v).into_owned());
    assert_eq!(
        tunables.as_deref(),
        Some("glibc.malloc.mmap_threshold=131072")
    );
}

/// A client that never reads a whole answer is closed after `server.stream_idle_timeout_ms`,
/// and the answer's place in `server.answer_memory_bytes` comes back: a second client whose
/// identical batch needs that place is answered (without the bound it would wait until its
/// request timeout).
#[tokio::test]
async fn a_client_that_never_reads_its_answer_gives_its_memory_back() {
    let app = spawn_app_with(|s| {
        s.server.stream_idle_timeout_ms = 500;
        s.limits.max_answer_bytes = 32 << 20;
        s.server.answer_memory_bytes = 64 << 20;
        s.server.request_timeout_ms = 20_000;
    })
    .await;
    // Nine items of 65,536 samples: 29.6 MB weighed, 59 MB reserved, most of the budget.
    let body = Value::from(items(9, 65536)).to_string();
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    let mut stalled = socket
        .connect(format!("127.0.0.1:{}", app.port).parse().unwrap())
        .await
        .unwrap();
    stalled
        .write_all(
            format!(
                "POST /impact/batch HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
                body.len()
            )
            .as_bytes(),
        )
        .await
        .unwrap();
    // The first batch has its place; the second waits for it.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let second = tokio::time::timeout(
        Duration::from_secs(15),
        app.post_json("/impact/batch", body.clone()),
    )
    .await
    .expect("the second batch is answered once the stalled client is closed");
    assert_eq!(second.status(), 200);
    assert!(second.bytes().await.unwrap().len() > 20 << 20);
    // The stalled client got part of its answer, then the end of the connection.
    let mut got = Vec::new();
    let read = tokio::time::timeout(Duration::from_secs(10), stalled.read_to_end(&mut got)).await;
    let whole = got.len() > 20 << 20;
    assert!(
        !whole,
        "the stalled client was sent everything ({} bytes, {read:?})",
        got.len()
    );
}
