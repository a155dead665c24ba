//! One way to start the service for a test, and small tools to talk to it: requests by route,
//! raw connections, a /metrics read.

use super::metric_in;
use head_impact::api::Application;
use head_impact::config::Settings;
use serde_json::Value;
use std::sync::Once;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// A running server and a client for it.
pub struct TestApp {
    pub address: String,
    pub port: u16,
    pub client: reqwest::Client,
    shutdown: Option<oneshot::Sender<()>>,
    server: Option<JoinHandle<std::io::Result<()>>>,
}

static TRACING: Once = Once::new();

/// The settings of `config/default.toml` alone (never the process environment), bound to
/// 127.0.0.1:0.
pub fn test_settings() -> Settings {
    let mut settings = Settings::load(None, std::iter::empty()).expect("default settings");
    settings.server.bind = "127.0.0.1:0".parse().unwrap();
    settings
}

/// Starts the real [`Application`] with the default settings on a free port.
pub async fn spawn_app() -> TestApp {
    spawn_app_with(|_| {}).await
}

/// Starts the real [`Application`] with settings changed by `customize`.
pub async fn spawn_app_with(customize: impl FnOnce(&mut Settings)) -> TestApp {
    TRACING.call_once(|| {
        if std::env::var_os("TEST_LOG").is_some() {
            let log = head_impact::config::LogSettings {
                level: "debug".into(),
                format: head_impact::config::LogFormat::Text,
            };
            // Kept for the life of the test process: dropping it would stop the log writer.
            std::mem::forget(head_impact::telemetry::init_tracing(&log).unwrap());
        }
    });
    let mut settings = test_settings();
    customize(&mut settings);
    let app = Application::build(&settings).await.expect("bind");
    let port = app.port();
    let (tx, rx) = oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async {
        let _ = rx.await;
    }));
    TestApp {
        address: format!("http://127.0.0.1:{port}"),
        port,
        client: reqwest::Client::builder()
            .redirect(reqwest::redirect::Policy::limited(3))
            .build()
            .unwrap(),
        shutdown: Some(tx),
        server: Some(server),
    }
}

impl TestApp {
    /// POST /impact with a JSON content type.
    pub async fn post_impact(&self, body: impl Into<String>) -> reqwest::Response {
        self.client
            .post(format!("{}/impact", self.address))
            .header("content-type", "application/json")
            .body(body.into())
            .send()
            .await
            .expect("POST /impact")
    }

    /// POST `path` with a JSON content type.
    pub async fn post_json(&self, path: &str, body: impl Into<String>) -> reqwest::Response {
        self.client
            .post(format!("{}{path}", self.address))
            .header("content-type", "application/json")
            .body(body.into())
            .send()
            .await
            .expect("POST")
    }

    /// POST /impact/batch with a JSON body and an optional Accept header.
    pub async fn post_batch(
        &self,
        body: impl Into<String>,
        accept: Option<&str>,
    ) -> reqwest::Response {
        let mut request = self
            .client
            .post(format!("{}/impact/batch", self.address))
            .header("content-type", "application/json")
            .body(body.into());
        if let Some(accept) = accept {
            request = request.header("accept", accept);
        }
        request.send().await.expect("POST /impact/batch")
    }

    /// POST /impact/sweep with a JSON body.
    pub async fn post_sweep(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(format!("{}/impact/sweep", self.address))
            .header("content-type", "application/json")
            .body(body.to_string())
            .send()
            .await
            .expect("POST /impact/sweep")
    }

    /// POST `path` with a JSON body and `accept`.
    pub async fn post_accepting(&self, path: &str, body: &str, accept: &str) -> reqwest::Response {
        self.client
            .post(format!("{}{path}", self.address))
            .header("content-type", "application/json")
            .header("accept", accept)
            .body(body.to_owned())
            .send()
            .await
            .expect("POST")
    }

    /// POST /severity with a JSON body.
    pub async fn post_severity(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(format!("{}/severity", self.address))
            .header("content-type", "application/json")
            .body(body.to_string())
            .send()
            .await
            .expect("POST /severity")
    }

    /// GET `path`.
    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client
            .get(format!("{}{path}", self.address))
            .send()
            .await
            .expect("GET")
    }

    /// The value of one sample of /metrics, e.g.
    /// `head_impact_cache_hits_total` or `head_impact_http_requests_total{route="/health",...}`;
    /// panics if the series is not exposed (see [`metric_in`]).
    pub async fn metric(&self, series: &str) -> f64 {
        let text = self.get("/metrics").await.text().await.unwrap();
        metric_in(&text, series)
    }

    /// Asks the server to stop; returns the server task, which ends once requests in flight
    /// are answered.
    pub fn begin_shutdown(&mut self) -> JoinHandle<std::io::Result<()>> {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        self.server.take().expect("server still running")
    }

    /// Opens a raw connection and sends `head` (request line and headers, ending in an empty
    /// line) plus the first part of a body, for tests that need a request in flight.
    pub async fn raw(&self, head: &str, partial_body: &[u8]) -> TcpStream {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port)).await.unwrap();
        stream.write_all(head.as_bytes()).await.unwrap();
        stream.write_all(partial_body).await.unwrap();
        stream.flush().await.unwrap();
        stream
    }
}

impl Drop for TestApp {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.abort();
        }
    }
}

/// Reads one whole HTTP/1.1 response from a raw connection opened with `Connection: close`:
/// (status, lower-cased head, body).
pub async fn read_response(stream: &mut TcpStream) -> (u16, String, Vec<u8>) {
    let mut bytes = Vec::new();
    tokio::time::timeout(Duration::from_secs(20), stream.read_to_end(&mut bytes))
        .await
        .expect("response within 20 s")
        .expect("read");
    let split = bytes
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a response head");
    let head = String::from_utf8_lossy(&bytes[..split]).to_lowercase();
    let status = head[9..12].parse().expect("status code");
    let mut body = bytes[split + 4..].to_vec();
    if head.contains("transfer-encoding: chunked") {
        body = dechunk(&body);
    }
    (status, head, body)
}

/// The body of a chunked HTTP/1.1 message: the chunks joined, their size lines dropped.
pub fn dechunk(mut data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let line_end = data.windows(2).position(|w| w == b"\r\n").unwrap();
        let size =
            usize::from_str_radix(std::str::from_utf8(&data[..line_end]).unwrap().trim(), 16)
                .unwrap();
        data = &data[line_end + 2..];
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&data[..size]);
        data = &data[size + 2..];
    }
}
