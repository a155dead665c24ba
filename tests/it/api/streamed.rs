//! Issue 15 §2: `POST /impact/batch` with `Content-Type: application/x-ndjson`, one request a
//! line, read and solved as the lines arrive and answered as a stream, in bounded memory
//! whatever the number of lines; a bad line is its own problem, never the end of the stream.

use crate::common::{
    case_body, client_runtime, edited_case, peak_rss_bytes, spawn_app_with, start_binary_with,
};
use bytes::Bytes;
use futures_util::StreamExt;
use serde_json::Value;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

const LINES: usize = 100_000;
const LINE_LIMIT: usize = 64 * 1024;
const RSS_BOUND: u64 = 200 * 1024 * 1024;

/// A request body whose chunks are sent as `chunks` gives them.
fn streamed_body(chunks: mpsc::Receiver<String>) -> reqwest::Body {
    let stream = futures_util::stream::unfold(chunks, |mut chunks| async move {
        let chunk = chunks.recv().await?;
        Some((Ok::<_, std::io::Error>(Bytes::from(chunk)), chunks))
    });
    reqwest::Body::wrap_stream(stream)
}

/// Reads answer lines off a streamed response.
struct AnswerLines {
    bytes: std::pin::Pin<Box<dyn futures_util::Stream<Item = reqwest::Result<Bytes>> + Send>>,
    pending: Vec<u8>,
}

impl AnswerLines {
    fn new(response: reqwest::Response) -> Self {
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["content-type"], "application/x-ndjson");
        Self {
            bytes: Box::pin(response.bytes_stream()),
            pending: Vec::new(),
        }
    }

    /// The next answer line, parsed; `None` at the end of the stream.
    async fn next(&mut self) -> Option<Value> {
        loop {
            if let Some(at) = self.pending.iter().position(|&b| b == b'\n') {
                let line: Vec<u8> = self.pending.drain(..=at).collect();
                return Some(serde_json::from_slice(&line).expect("an answer line is JSON"));
            }
            match self.bytes.next().await {
                Some(chunk) => self
                    .pending
                    .extend_from_slice(&chunk.expect("the stream reads")),
                None => {
                    assert!(self.pending.is_empty(), "the stream ends inside a line");
                    return None;
                }
            }
        }
    }
}

/// Line `i` of the big stream: distinct scenarios, with an invalid line every 1000th, a line
/// that is not JSON every 1000th (offset 500) and one line over the limit.
fn big_stream_line(i: usize) -> String {
    if i == 12_345 {
        return format!("{{\"head\": \"{}\"}}", "x".repeat(LINE_LIMIT + 10));
    }
    if i % 1000 == 999 {
        return edited_case(|r| r["contact"]["gamma"] = serde_json::json!(1.5));
    }
    if i % 1000 == 499 {
        return "{not json".to_owned();
    }
    edited_case(|r| {
        r["impactor"]["velocity"] = serde_json::json!(3.0 + i as f64 * 1e-6);
        r["output"] = serde_json::json!({"samples": 16});
    })
}

#[test]
fn a_hundred_thousand_lines_through_one_request_every_index_answered_once_in_bounded_memory() {
    // The cache has its own budget (16 MiB here); what is measured is the stream.
    let (mut server, bind) = start_binary_with(&[
        ("HEAD_IMPACT_CACHE__MAX_BYTES", "16777216"),
        (
            "HEAD_IMPACT_SERVER__BODY_LIMIT_BYTES",
            &LINE_LIMIT.to_string(),
        ),
    ]);
    drop(server.stderr.take());
    let runtime = client_runtime();
    let started = Instant::now();
    let seen = runtime.block_on(async {
        let (chunks, body) = mpsc::channel(4);
        let writer = tokio::spawn(async move {
            for first in (0..LINES).step_by(100) {
                let chunk: String = (first..first + 100)
                    .map(|i| big_stream_line(i) + "\n")
                    .collect();
                if chunks.send(chunk).await.is_err() {
                    return;
                }
            }
        });
        let response = reqwest::Client::new()
            .post(format!("http://{bind}/impact/batch"))
            .header("content-type", "application/x-ndjson")
            .body(streamed_body(body))
            .send()
            .await
            .unwrap();
        let mut answers = AnswerLines::new(response);
        let mut seen = vec![0u8; LINES];
        while let Some(answer) = answers.next().await {
            let index = answer["index"].as_u64().unwrap() as usize;
            assert!(index < LINES, "index {index} beyond the stream");
            seen[index] += 1;
            let expected_status = match index {
                12_345 => Some(413),
                i if i % 1000 == 999 => Some(422),
                i if i % 1000 == 499 => Some(400),
                _ => None,
            };
            match expected_status {
                None => assert!(
                    answer["result"]["peak_force"].as_f64().unwrap() > 0.0,
                    "line {index}: {answer}"
                ),
                Some(status) => assert_eq!(answer["problem"]["status"], status, "{answer}"),
            }
        }
        writer.await.unwrap();
        seen
    });
    let elapsed = started.elapsed();
    let peak = peak_rss_bytes(server.id());
    let _ = server.kill();
    let _ = server.wait();
    let twice: Vec<usize> = (0..LINES).filter(|&i| seen[i] > 1).take(5).collect();
    let never: Vec<usize> = (0..LINES).filter(|&i| seen[i] == 0).take(5).collect();
    assert!(twice.is_empty(), "answered more than once: {twice:?}");
    assert!(never.is_empty(), "never answered: {never:?}");
    eprintln!(
        "{LINES} lines streamed in {elapsed:.2?} ({:.0} lines/s); server peak RSS {:.1} MiB",
        LINES as f64 / elapsed.as_secs_f64(),
        peak as f64 / 1024.0 / 1024.0
    );
    assert!(
        peak < RSS_BOUND,
        "peak RSS {:.1} MiB over the bound",
        peak as f64 / 1024.0 / 1024.0
    );
}

#[tokio::test]
async fn each_line_is_answered_while_the_body_is_still_open() {
    let app = spawn_app_with(|_| {}).await;
    let (chunks, body) = mpsc::channel(4);
    let response = app
        .client
        .post(format!("{}/impact/batch", app.address))
        .header("content-type", "application/x-ndjson")
        .body(streamed_body(body))
        .send();
    chunks.send(case_body(0) + "\n").await.unwrap();
    let mut answers = AnswerLines::new(response.await.unwrap());
    for index in 0..3 {
        let answer = tokio::time::timeout(Duration::from_secs(10), answers.next())
            .await
            .expect("the line is answered before the body ends")
            .unwrap();
        assert_eq!(answer["index"], index);
        assert!(answer["result"]["peak_force"].as_f64().unwrap() > 0.0);
        // An open stream counts against server.max_in_flight, its head long sent.
        assert_eq!(app.metric("head_impact_requests_in_flight").await, 1.0);
        // The next line is sent only now that this one is answered.
        chunks
            .send(case_body((index + 1) % 3) + "\n")
            .await
            .unwrap();
    }
    drop(chunks);
    let last = answers.next().await.expect("the last line's answer");
    assert_eq!(last["index"], 3);
    assert!(answers.next().await.is_none());
    let ended = Instant::now();
    while app.metric("head_impact_requests_in_flight").await != 0.0 {
        assert!(
            ended.elapsed() < Duration::from_secs(5),
            "the stream's permit was not returned"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn a_stream_past_its_timeout_ends_with_a_line_naming_the_first_unread_index() {
    let app = spawn_app_with(|s| s.server.stream_timeout_ms = 1500).await;
    let (chunks, body) = mpsc::channel(4);
    let response = app
        .client
        .post(format!("{}/impact/batch/ndjson", app.address))
        .header("content-type", "application/x-ndjson")
        .body(streamed_body(body))
        .send();
    chunks
        .send(format!("{}\n{}\n", case_body(0), case_body(1)))
        .await
        .unwrap();
    let mut answers = AnswerLines::new(response.await.unwrap());
    let mut indices = Vec::new();
    let last = loop {
        let answer = tokio::time::timeout(Duration::from_secs(10), answers.next())
            .await
            .expect("the stream ends after its timeout")
            .expect("a last line");
        if answer.get("result").is_some() {
            indices.push(answer["index"].as_u64().unwrap());
        } else {
            break answer;
        }
    };
    indices.sort_unstable();
    assert_eq!(indices, [0, 1]);
    assert_eq!(last["index"], 2);
    assert_eq!(last["problem"]["status"], 408);
    let detail = last["problem"]["detail"].as_str().unwrap();
    assert!(
        detail.contains("server.stream_timeout_ms") && detail.contains("index 2"),
        "{detail}"
    );
    assert!(
        answers.next().await.is_none(),
        "nothing after the last line"
    );
    // The body was never finished; the server is fine.
    drop(chunks);
    assert_eq!(app.get("/health").await.status(), 200);
}

#[tokio::test]
async fn a_client_that_expects_100_continue_is_told_to_go_on_before_the_answer() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let app = spawn_app_with(|_| {}).await;
    let body = format!("{}\n", case_body(0));
    let head = format!(
        "POST /impact/batch HTTP/1.1\r\nhost: x\r\ncontent-type: application/x-ndjson\r\ncontent-length: {}\r\nexpect: 100-continue\r\nconnection: close\r\n\r\n",
        body.len()
    );
    let mut stream = app.raw(&head, b"").await;
    // Before: the final answer's head came first, and curl waited 1 s before sending the body.
    let mut first = vec![0u8; 64];
    let n = tokio::time::timeout(Duration::from_secs(5), stream.read(&mut first))
        .await
        .expect("an interim answer")
        .unwrap();
    let interim = String::from_utf8_lossy(&first[..n]).to_string();
    assert!(interim.starts_with("HTTP/1.1 100 Continue"), "{interim}");
    stream.write_all(body.as_bytes()).await.unwrap();
    let mut rest = Vec::new();
    stream.read_to_end(&mut rest).await.unwrap();
    let rest = String::from_utf8_lossy(&rest).to_string();
    assert!(
        rest.contains("HTTP/1.1 200 OK") && rest.contains("\"peak_force\""),
        "{rest}"
    );
}
