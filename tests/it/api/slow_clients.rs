//! Issue 15: clients that open connections and never finish their headers, or sit idle, must
//! not lock everyone out (before: the server kept every one open indefinitely, ran out of
//! descriptors and answered nobody, /health included, until the client let go).

use crate::common::{metric_in, spawn_app_with};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const HEADER_TIMEOUT: Duration = Duration::from_millis(1000);
const IDLE_TIMEOUT: Duration = Duration::from_millis(3000);
const MAX_CONNECTIONS: usize = 300;
const SLOW_CLIENTS: usize = 900;

#[tokio::test]
async fn slow_and_idle_connections_are_shed_and_health_answers_again() {
    let app = spawn_app_with(|s| {
        s.server.header_read_timeout_ms = HEADER_TIMEOUT.as_millis() as u64;
        s.server.idle_timeout_ms = IDLE_TIMEOUT.as_millis() as u64;
        s.server.max_connections = MAX_CONNECTIONS;
    })
    .await;
    let address = app.address.trim_start_matches("http://").to_owned();
    // Three times the cap: each sends the start of a request and never finishes its headers.
    let mut slow = Vec::with_capacity(SLOW_CLIENTS);
    for _ in 0..SLOW_CLIENTS {
        let mut stream = TcpStream::connect(&address).await.unwrap();
        let _ = stream.write_all(b"GET /health HTTP/1.1\r\n").await;
        slow.push(stream);
    }
    let opened = Instant::now();
    // /health answers again within the header timeout and a few seconds.
    let answered = loop {
        let health = tokio::time::timeout(
            Duration::from_secs(1),
            app.client.get(format!("{}/health", app.address)).send(),
        )
        .await;
        if let Ok(Ok(response)) = health {
            if response.status() == 200 {
                break opened.elapsed();
            }
        }
        assert!(
            opened.elapsed() < HEADER_TIMEOUT + Duration::from_secs(5),
            "/health did not answer while slow clients held connections"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    // The server closed every slow connection (end of stream, or a reset).
    let mut closed = 0;
    for stream in &mut slow {
        let mut byte = [0u8; 256];
        match tokio::time::timeout(
            HEADER_TIMEOUT + Duration::from_secs(5),
            stream.read(&mut byte),
        )
        .await
        {
            Ok(Ok(0)) | Ok(Err(_)) => closed += 1,
            // A 408 answer is the server closing it too.
            Ok(Ok(_)) => closed += 1,
            Err(_) => {}
        }
    }
    assert_eq!(
        closed, SLOW_CLIENTS,
        "every slow connection is closed by the server"
    );
    // An idle kept-alive connection, and one that never sent a byte, are closed after the idle
    // timeout, not the (shorter) header timeout.
    let mut kept_alive = TcpStream::connect(&address).await.unwrap();
    kept_alive
        .write_all(b"GET /health HTTP/1.1\r\nhost: x\r\n\r\n")
        .await
        .unwrap();
    let mut answer = vec![0u8; 4096];
    let n = kept_alive.read(&mut answer).await.unwrap();
    assert!(String::from_utf8_lossy(&answer[..n]).starts_with("HTTP/1.1 200"));
    let silent = TcpStream::connect(&address).await.unwrap();
    let waited = Instant::now();
    for (name, mut stream) in [("kept-alive", kept_alive), ("silent", silent)] {
        let end = tokio::time::timeout(
            IDLE_TIMEOUT + Duration::from_secs(5),
            stream.read(&mut answer),
        )
        .await;
        assert!(
            matches!(end, Ok(Ok(0)) | Ok(Err(_))),
            "the {name} idle connection was not closed"
        );
        let after = waited.elapsed();
        assert!(
            after >= IDLE_TIMEOUT - Duration::from_millis(300),
            "the {name} idle connection was closed after {after:?}, before the idle timeout"
        );
    }
    let refused = metric_in(
        &app.get("/metrics").await.text().await.unwrap(),
        "head_impact_connections_refused_total",
    );
    assert!(
        refused > 0.0,
        "the cap was never reached; the test proved nothing"
    );
    eprintln!(
        "{SLOW_CLIENTS} slow clients, cap {MAX_CONNECTIONS}: /health answered after {answered:?}, {refused} connections refused on arrival"
    );
}
