//! The Redis tier of the response cache (`cache.redis_url`) against a real `redis-server`:
//! shared between two server processes, killed under load, restarted; and, without one, a
//! Redis that refuses or never answers.
//!
//! The tests that need `redis-server` are ignored by `cargo test`, so that the README's
//! command passes on a machine without it; `scripts/redis-test.sh` installs it and runs them
//! (`cargo test --release --test it redis -- --ignored`). Run so, they fail when
//! `redis-server` is missing. Each starts its own `redis-server` on a free port, with no
//! persistence, in its own directory.

use crate::common::{
    batch_inputs_json, case_body, edited_case, metric_in, spawn_app_with, TestApp,
};
use serde_json::json;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_head-impact");
const MEMORY: &str = "head-impact; hit; detail=memory";
const REDIS: &str = "head-impact; hit; detail=redis";
const MISS: &str = "head-impact; fwd=miss";
const ERRORS: &str = "head_impact_redis_errors_total";
const HITS: &str = "head_impact_redis_hits_total";
const SKIPPED: &str = "head_impact_redis_skipped_total";

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// One `redis-server` of a test: no RDB snapshots, no append-only file, its own directory.
struct RedisServer {
    child: Option<Child>,
    port: u16,
    dir: PathBuf,
}

impl RedisServer {
    fn start() -> Self {
        let port = free_port();
        let dir =
            std::env::temp_dir().join(format!("head-impact-redis-{}-{port}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut server = Self {
            child: None,
            port,
            dir,
        };
        server.restart();
        server
    }

    /// Starts `redis-server` on this server's port and waits until it answers PING.
    fn restart(&mut self) {
        assert!(self.child.is_none(), "already running");
        let child = Command::new("redis-server")
            .args(["--port", &self.port.to_string(), "--bind", "127.0.0.1"])
            .args(["--save", "", "--appendonly", "no"])
            .arg("--dir")
            .arg(&self.dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("cannot start redis-server ({e}): scripts/redis-test.sh installs it")
            });
        self.child = Some(child);
        let started = Instant::now();
        while self.command(&["PING"]).as_deref() != Some("+PONG") {
            assert!(
                started.elapsed() < Duration::from_secs(10),
                "redis-server never up"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGKILL (`kill -9`): no goodbye to the clients, nothing saved.
    fn kill(&mut self) {
        let mut child = self.child.take().expect("running");
        child.kill().unwrap();
        child.wait().unwrap();
    }

    fn url(&self) -> String {
        format!("redis://127.0.0.1:{}/0", self.port)
    }

    /// One command in RESP, its one-line reply (`None` if Redis is not there).
    fn command(&self, args: &[&str]) -> Option<String> {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port)).ok()?;
        stream.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
        let mut request = format!("*{}\r\n", args.len());
        for arg in args {
            request.push_str(&format!("${}\r\n{arg}\r\n", arg.len()));
        }
        stream.write_all(request.as_bytes()).ok()?;
        let mut line = String::new();
        BufReader::new(stream).read_line(&mut line).ok()?;
        Some(line.trim_end().to_owned())
    }

    /// Number of keys now (0 if Redis does not answer).
    fn keys(&self) -> u64 {
        self.command(&["DBSIZE"])
            .and_then(|reply| reply.strip_prefix(':').map(str::to_owned))
            .and_then(|n| n.parse().ok())
            .unwrap_or(0)
    }

    /// Number of keys, waiting up to 10 s for at least `at_least` (the service writes in the
    /// background).
    fn wait_for_keys(&self, at_least: u64) -> u64 {
        let started = Instant::now();
        loop {
            let keys = self.keys();
            if keys >= at_least || started.elapsed() > Duration::from_secs(10) {
                return keys;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for RedisServer {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The service binary, configured by its environment as a replica would be.
struct Replica {
    child: Child,
    base: String,
}

impl Replica {
    async fn start(redis_url: &str) -> Self {
        let bind = format!("127.0.0.1:{}", free_port());
        let child = Command::new(BIN)
            .env("HEAD_IMPACT_SERVER__BIND", &bind)
            .env("HEAD_IMPACT_CACHE__REDIS_URL", redis_url)
            .env("HEAD_IMPACT_LOG__LEVEL", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let base = format!("http://{bind}");
        let started = Instant::now();
        while reqwest::get(format!("{base}/health")).await.is_err() {
            assert!(started.elapsed() < Duration::from_secs(10), "never up");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        Self { child, base }
    }

    async fn post(&self, path: &str, body: &str) -> reqwest::Response {
        reqwest::Client::new()
            .post(format!("{}{path}", self.base))
            .header("content-type", "application/json")
            .body(body.to_owned())
            .send()
            .await
            .unwrap()
    }
}

impl Drop for Replica {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn cache_status(response: &reqwest::Response) -> String {
    response.headers()["cache-status"]
        .to_str()
        .unwrap()
        .to_owned()
}

/// A service whose memory cache holds nothing, so that every request asks Redis.
async fn app_without_memory(redis_url: &str) -> TestApp {
    let url = redis_url.to_owned();
    spawn_app_with(move |s| {
        s.cache.redis_url = url;
        s.cache.max_bytes = 0;
    })
    .await
}

#[tokio::test]
#[ignore = "needs redis-server: scripts/redis-test.sh runs it"]
async fn two_replicas_share_one_redis() {
    let redis = RedisServer::start();
    let a = Replica::start(&redis.url()).await;
    let b = Replica::start(&redis.url()).await;

    let solved = a.post("/impact", &case_body(0)).await;
    assert_eq!(solved.status(), 200);
    assert_eq!(cache_status(&solved), MISS);
    let solved = solved.bytes().await.unwrap();
    assert_eq!(redis.wait_for_keys(1), 1, "A wrote its answer to Redis");

    let shared = b.post("/impact", &case_body(0)).await;
    assert_eq!(shared.status(), 200);
    assert_eq!(cache_status(&shared), REDIS);
    assert_eq!(shared.bytes().await.unwrap(), solved, "the same bytes");
    // The Redis hit filled B's memory.
    let again = b.post("/impact", &case_body(0)).await;
    assert_eq!(cache_status(&again), MEMORY);
    assert_eq!(again.bytes().await.unwrap(), solved);

    // The typed answer B parsed back from Redis draws what A's solve draws.
    for path in ["/impact/csv", "/impact/svg"] {
        let from_a = a.post(path, &case_body(0)).await.bytes().await.unwrap();
        let from_b = b.post(path, &case_body(0)).await;
        assert_eq!(cache_status(&from_b), MEMORY, "{path}");
        assert_eq!(from_b.bytes().await.unwrap(), from_a, "{path}");
    }

    // A batch item solved by B is a Redis hit of A's batch, byte for byte.
    let other = edited_case(|r| r["impactor"]["velocity"] = json!(2.5));
    let single = b.post("/impact", &other).await.bytes().await.unwrap();
    assert_eq!(redis.wait_for_keys(2), 2);
    let batch = a.post("/impact/batch", &format!("[{other}]")).await;
    assert_eq!(batch.status(), 200);
    assert_eq!(cache_status(&batch), REDIS);
    let batch = batch.bytes().await.unwrap();
    let head = format!(
        "[{{\"index\":0,\"inputs\":{},\"result\":",
        batch_inputs_json(&other)
    );
    let expected = [head.as_bytes(), &single, b"}]"].concat();
    assert_eq!(batch, expected);

    // An answer over 1 MiB stays in memory only.
    let large = edited_case(|r| r["output"] = json!({ "samples": 30000 }));
    let large = a.post("/impact", &large).await;
    assert_eq!(large.status(), 200);
    assert!(large.bytes().await.unwrap().len() > 1 << 20);
    // Time for a write, had one been started.
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(redis.keys(), 2, "no large value was written");

    let metrics = reqwest::get(format!("{}/metrics", b.base))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(metric_in(&metrics, HITS), 1.0);
    assert_eq!(metric_in(&metrics, ERRORS), 0.0);
    assert_eq!(metric_in(&metrics, "head_impact_solver_runs_total"), 1.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs redis-server: scripts/redis-test.sh runs it"]
async fn redis_killed_under_load_fails_no_request() {
    let mut redis = RedisServer::start();
    let app = Arc::new(app_without_memory(&redis.url()).await);
    let bodies: Arc<Vec<String>> = Arc::new(
        (0..8)
            .map(|i| edited_case(|r| r["impactor"]["velocity"] = json!(1.0 + i as f64 / 4.0)))
            .collect(),
    );
    for body in bodies.iter() {
        assert_eq!(app.post_impact(body.clone()).await.status(), 200);
    }
    assert_eq!(redis.wait_for_keys(8), 8);

    const CLIENTS: usize = 8;
    const EACH: usize = 40;
    let answered = Arc::new(AtomicUsize::new(0));
    let clients: Vec<_> = (0..CLIENTS)
        .map(|client| {
            let (app, bodies, answered) = (app.clone(), bodies.clone(), answered.clone());
            tokio::spawn(async move {
                let mut failures = Vec::new();
                for i in 0..EACH {
                    let body = &bodies[(client + i) % bodies.len()];
                    let response = app.post_impact(body.clone()).await;
                    let status = response.status();
                    let tier = cache_status(&response);
                    if status != 200 || response.bytes().await.is_err() {
                        failures.push(format!("{status} ({tier})"));
                    }
                    answered.fetch_add(1, Ordering::Relaxed);
                }
                failures
            })
        })
        .collect();
    // Kill Redis a third of the way through.
    while answered.load(Ordering::Relaxed) < CLIENTS * EACH / 3 {
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let hits_before_kill = app.metric(HITS).await;
    let errors_before_kill = app.metric(ERRORS).await;
    let skipped_before_kill = app.metric(SKIPPED).await;
    let answered_before_kill = answered.load(Ordering::Relaxed);
    redis.kill();
    let mut failures = Vec::new();
    for client in clients {
        failures.extend(client.await.unwrap());
    }
    assert!(failures.is_empty(), "failed requests: {failures:?}");
    assert!(answered.load(Ordering::Relaxed) == CLIENTS * EACH);
    assert!(
        hits_before_kill > 0.0,
        "Redis answered before it was killed"
    );
    assert_eq!(errors_before_kill, 0.0);
    let errors = app.metric(ERRORS).await;
    assert!(errors > 0.0, "the failures were counted");
    eprintln!(
        "{} requests, Redis killed after {answered_before_kill} answers, {hits_before_kill} \
         Redis hits, {skipped_before_kill} skipped; {errors} Redis errors, {} skipped in all",
        CLIENTS * EACH,
        app.metric(SKIPPED).await
    );
    // Every request after the kill was solved.
    let after = app.post_impact(bodies[0].clone()).await;
    assert_eq!(after.status(), 200);
    assert_eq!(cache_status(&after), MISS);
}

#[tokio::test]
#[ignore = "needs redis-server: scripts/redis-test.sh runs it"]
async fn hits_resume_after_redis_restarts_on_the_same_port() {
    let mut redis = RedisServer::start();
    let app = app_without_memory(&redis.url()).await;
    let body = case_body(0);
    assert_eq!(cache_status(&app.post_impact(body.clone()).await), MISS);
    redis.wait_for_keys(1);
    assert_eq!(cache_status(&app.post_impact(body.clone()).await), REDIS);

    redis.kill();
    for _ in 0..5 {
        let response = app.post_impact(body.clone()).await;
        assert_eq!(response.status(), 200);
        assert_eq!(cache_status(&response), MISS);
    }
    assert!(app.metric(ERRORS).await > 0.0);

    // A new, empty Redis on the same port: the first lookups let through miss and write the
    // answer, the next ones hit.
    redis.restart();
    let started = Instant::now();
    loop {
        let response = app.post_impact(body.clone()).await;
        assert_eq!(response.status(), 200);
        if cache_status(&response) == REDIS {
            eprintln!(
                "Redis hits resumed {:?} after the restart",
                started.elapsed()
            );
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "no Redis hit within 10 s of the restart"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(redis.wait_for_keys(1) >= 1);
}

/// Nothing listens on the port: every request is solved, the first failures are counted,
/// and then the circuit breaker keeps the service from trying each time.
#[tokio::test]
async fn a_refusing_redis_is_a_miss_and_is_left_alone_after_a_few_failures() {
    let app = app_without_memory(&format!("redis://127.0.0.1:{}/0", free_port())).await;
    const REQUESTS: usize = 20;
    for _ in 0..REQUESTS {
        let response = app.post_impact(case_body(0)).await;
        assert_eq!(response.status(), 200);
        assert_eq!(cache_status(&response), MISS);
    }
    let (errors, skipped) = (app.metric(ERRORS).await, app.metric(SKIPPED).await);
    assert!(errors >= 3.0, "errors {errors}");
    // Each request looks up and writes: 40 operations, most of them never tried.
    assert!(
        errors < REQUESTS as f64,
        "errors {errors}, skipped {skipped}"
    );
    assert!(skipped > 0.0, "skipped {skipped}");
    assert_eq!(app.metric(HITS).await, 0.0);
}

/// A Redis that accepts connections and never answers (a hung server): each operation ends at
/// `cache.redis_timeout_ms` and the request goes on without it; an operation that comes while
/// another is connecting does not wait; after a few timeouts in a row the circuit opens.
#[tokio::test]
async fn a_redis_that_never_answers_times_out_into_a_miss() {
    let hung = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("redis://{}/0", hung.local_addr().unwrap());
    let app = app_without_memory(&url).await;
    const REQUESTS: usize = 10;
    for _ in 0..REQUESTS {
        let response = app.post_impact(case_body(0)).await;
        assert_eq!(response.status(), 200);
        assert_eq!(cache_status(&response), MISS);
        // Room for the background write of the answer to time out too.
        tokio::time::sleep(Duration::from_millis(60)).await;
    }
    let (errors, skipped) = (app.metric(ERRORS).await, app.metric(SKIPPED).await);
    assert!(errors >= 3.0, "errors {errors}, skipped {skipped}");
    // 10 lookups and 10 writes, and the circuit open after the first three failures.
    assert!(
        errors < REQUESTS as f64 && skipped > 0.0,
        "errors {errors}, skipped {skipped}"
    );
    drop(hung);
}

#[test]
fn a_bad_redis_url_stops_the_binary_naming_the_key() {
    let output = Command::new(BIN)
        .env("HEAD_IMPACT_SERVER__BIND", "127.0.0.1:0")
        .env("HEAD_IMPACT_CACHE__REDIS_URL", "redis-host:6379")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("cache.redis_url"), "{stderr}");
}
