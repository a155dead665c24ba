//! Work ends with its request (issue 30): a long computation whose client goes away, or whose
//! request times out (408), stops at its next step and gives its solver permit back, and the
//! server's CPU time stops growing; a fit under a short request timeout answers its best point
//! in time. Against the real binary, so that the CPU time read (utime + stime of
//! /proc/PID/stat) is the server's alone.

use crate::common::{cases, cpu_seconds, metric_in, run, start_binary_with};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::{Shutdown, TcpStream};
use std::process::Child;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The bound: the server's CPU time over one second, from half a second after the
/// request ended.
const QUIET_CPU_SECONDS: f64 = 0.1;
const PERMITS: &str = "head_impact_solver_permits_in_use";
const RUNS: &str = "head_impact_solver_runs_total";
/// How long the server may take to give a permit back (generous: a loaded machine).
const PERMIT_BACK: Duration = Duration::from_secs(2);

/// A POST /fit body of the issue: reference case 0's pulse at 65,536 times, all five contact
/// fields fitted and every start omitted (72 grid starts scored, then three refinements: some
/// 300 evaluations of 65,536 times, several CPU-seconds).
fn fit_body() -> &'static str {
    static BODY: OnceLock<String> = OnceLock::new();
    BODY.get_or_init(|| {
        let mut scenario = cases()[0]["request"].clone();
        let object = scenario.as_object_mut().unwrap();
        object.remove("output");
        object.remove("head_mass");
        let solve = |request: &Value| -> Value {
            let out = run(&["solve", "-"], request.to_string().as_bytes(), &[]);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            serde_json::from_slice(&out.stdout).unwrap()
        };
        let end = solve(&scenario)["contact_duration"].as_f64().unwrap();
        let n = 65_536;
        let time: Vec<f64> = (0..n)
            .map(|k| 1.1 * end * k as f64 / (n - 1) as f64)
            .collect();
        let mut request = scenario.clone();
        request["output"] = json!({ "times": time });
        let force = solve(&request)["history"]["force"].clone();
        let mut fit = scenario;
        fit["contact"] = json!({});
        fit["fit"] = json!(["radius", "e0", "e_inf", "gamma", "tau_eps"]);
        fit["measured"] = json!({ "time": time, "force": force });
        fit.to_string()
    })
}

/// The server binary in a process of its own, killed when dropped.
struct Server {
    child: Child,
    bind: String,
}

impl Server {
    fn start(request_timeout_ms: u64, env: &[(&str, &str)]) -> Self {
        let timeout = request_timeout_ms.to_string();
        let mut all = vec![("HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS", timeout.as_str())];
        all.extend_from_slice(env);
        let (mut child, bind) = start_binary_with(&all);
        drop(child.stderr.take());
        Self { child, bind }
    }

    fn cpu(&self) -> f64 {
        cpu_seconds(self.child.id())
    }

    /// Sends a POST with `body` on a connection of its own, not waiting for the answer.
    fn post(&self, path: &str, body: &str) -> TcpStream {
        let mut stream = TcpStream::connect(&self.bind).unwrap();
        let head = format!(
            "POST {path} HTTP/1.1\r\nhost: test\r\ncontent-type: application/json\r\n\
             content-length: {}\r\nconnection: close\r\n\r\n",
            body.len()
        );
        stream.write_all(head.as_bytes()).unwrap();
        stream.write_all(body.as_bytes()).unwrap();
        stream
    }

    /// One series of GET /metrics (HTTP/1.0: the body ends with the connection).
    fn metric(&self, series: &str) -> f64 {
        Self::metric_at(&self.bind)(series)
    }

    /// Waits until `series` reads `value`; how long that took. Panics after `limit`.
    #[track_caller]
    fn wait_for_at_least(&self, series: &str, value: f64, limit: Duration) {
        let start = Instant::now();
        while self.metric(series) < value {
            assert!(
                start.elapsed() < limit,
                "{series} below {value} after {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn wait_for(&self, series: &str, value: f64, limit: Duration) -> Duration {
        let start = Instant::now();
        loop {
            let now = self.metric(series);
            if now == value {
                return start.elapsed();
            }
            assert!(
                start.elapsed() < limit,
                "{series} is {now}, not {value}, after {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The server's CPU time over one second from half a second after `ended`; asserted
    /// below the bound.
    #[track_caller]
    fn assert_quiet_after(&self, ended: Instant, what: &str) -> f64 {
        std::thread::sleep(
            (ended + Duration::from_millis(500)).saturating_duration_since(Instant::now()),
        );
        let before = self.cpu();
        std::thread::sleep(Duration::from_secs(1));
        let used = self.cpu() - before;
        eprintln!("{what}: {used:.2} CPU-s from 0.5 s to 1.5 s after the request ended");
        assert!(
            used < QUIET_CPU_SECONDS,
            "{what}: the server used {used:.2} CPU-s from 0.5 s to 1.5 s after the request ended"
        );
        used
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The status and body of the answer on `stream` (read to its end).
fn answer(mut stream: TcpStream) -> (u16, Vec<u8>) {
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).unwrap();
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let status = head[9..12].parse().unwrap();
    let mut body = raw[split + 4..].to_vec();
    if head.contains("transfer-encoding: chunked") {
        let (mut data, mut out) = (&body[..], Vec::new());
        loop {
            let line = data.windows(2).position(|w| w == b"\r\n").unwrap();
            let size =
                usize::from_str_radix(std::str::from_utf8(&data[..line]).unwrap().trim(), 16)
                    .unwrap();
            if size == 0 {
                break;
            }
            out.extend_from_slice(&data[line + 2..line + 2 + size]);
            data = &data[line + 4 + size..];
        }
        body = out;
    }
    (status, body)
}

/// Closes the client's side at once.
fn go_away(stream: TcpStream) -> Instant {
    let _ = stream.shutdown(Shutdown::Both);
    drop(stream);
    Instant::now()
}

#[test]
fn a_fit_whose_client_goes_away_stops_and_gives_its_permit_back() {
    let body = fit_body();
    // The fit's own deadline (80 % of 10 s) is far beyond what is measured here.
    let server = Server::start(10_000, &[]);
    let sent = Instant::now();
    let client = server.post("/fit", body);
    server.wait_for(PERMITS, 1.0, Duration::from_secs(8));
    let running = server.cpu();
    std::thread::sleep(Duration::from_millis(300));
    let busy = server.cpu() - running;
    let left = go_away(client);
    let back = server.wait_for(PERMITS, 0.0, PERMIT_BACK);
    let quiet = server.assert_quiet_after(left, "fit, client gone");
    assert!(
        sent.elapsed() < Duration::from_secs(8),
        "measured before the fit's own deadline"
    );
    eprintln!(
        "fit running: {busy:.2} CPU-s in 300 ms; client gone: permit back after {back:.0?}, \
         then {quiet:.2} CPU-s"
    );
    // The server serves on: the permit is really free.
    assert_eq!(server.metric(PERMITS), 0.0);
}

#[test]
fn a_fit_under_a_short_request_timeout_answers_its_best_point_not_408() {
    let body = fit_body();
    let server = Server::start(3_000, &[]);
    let sent = Instant::now();
    let (status, answer) = answer(server.post("/fit", body));
    let took = sent.elapsed();
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&answer));
    let answer: Value = serde_json::from_slice(&answer).unwrap();
    assert_eq!(answer["converged"], false);
    assert_eq!(
        answer["termination"],
        head_impact::service::fit::TIME_LIMIT,
        "{}",
        answer["termination"]
    );
    let parameters = answer["parameters"].as_array().unwrap();
    assert_eq!(parameters.len(), 5);
    for p in parameters {
        assert!(p["value"].as_f64().unwrap().is_finite(), "{p}");
        // No profile re-fit runs past the deadline.
        assert_eq!(p["identifiable"], false, "{p}");
    }
    assert_eq!(
        answer["fitted"]["history"]["force"]
            .as_array()
            .unwrap()
            .len(),
        65_536
    );
    eprintln!(
        "fit under a 3 s timeout: 200 after {took:.2?}, {} iterations",
        answer["iterations"]
    );
    assert!(took < Duration::from_secs(3), "{took:?}");
    server.wait_for(PERMITS, 0.0, PERMIT_BACK);
    server.assert_quiet_after(Instant::now(), "fit answered at its deadline");
}

/// Sends `body` to `path`, waits until its work holds a solver permit, then goes away; checks
/// that the permits come back, the CPU goes quiet and (almost) no solve runs after. The client
/// leaving drops the request's future exactly as the guard's timeout does for a 408.
fn stops_when_its_client_leaves(server: &Server, path: &str, body: &str, what: &str) {
    let runs_before = server.metric(RUNS);
    let client = server.post(path, body);
    server.wait_for_at_least(PERMITS, 1.0, Duration::from_secs(30));
    let left = go_away(client);
    let runs = server.metric(RUNS);
    let back = server.wait_for(PERMITS, 0.0, PERMIT_BACK);
    server.assert_quiet_after(left, what);
    let more = server.metric(RUNS) - runs;
    eprintln!(
        "{what}: {} solves before the client left, permits back {back:.0?} after, {more} solves after",
        runs - runs_before
    );
    assert!(more <= 64.0, "{what}: {more} solves after the client left");
}

/// Sends `body` to `path` and waits for its 408; checks the permits come back and the CPU goes
/// quiet after it, whatever stage the work had reached.
fn stops_at_its_408(server: &Server, path: &str, body: &str, what: &str) {
    let (status, answer) = answer(server.post(path, body));
    let ended = Instant::now();
    assert_eq!(status, 408, "{what}: {}", String::from_utf8_lossy(&answer));
    server.wait_for(PERMITS, 0.0, PERMIT_BACK);
    server.assert_quiet_after(ended, what);
}

impl Server {
    /// [`Server::metric`] for another thread.
    fn metric_at(bind: &str) -> impl Fn(&str) -> f64 {
        let bind = bind.to_owned();
        move |series| {
            let mut stream = TcpStream::connect(&bind).unwrap();
            stream
                .write_all(b"GET /metrics HTTP/1.0\r\nhost: test\r\n\r\n")
                .unwrap();
            let mut text = String::new();
            stream.read_to_string(&mut text).unwrap();
            metric_in(&text, series)
        }
    }
}

fn base(samples: u64) -> Value {
    let mut base = cases()[0]["request"].clone();
    base["output"] = json!({ "samples": samples });
    base
}

#[test]
fn an_uncertainty_and_a_sweep_stop_when_their_request_ends() {
    // Answers this large are refused before solving unless the answer limits allow them.
    let limits = [
        ("HEAD_IMPACT_LIMITS__MAX_SWEEP_POINTS", "50000"),
        ("HEAD_IMPACT_LIMITS__MAX_UNCERTAINTY_SAMPLES", "200000"),
        ("HEAD_IMPACT_LIMITS__MAX_ANSWER_BYTES", "2147483648"),
        ("HEAD_IMPACT_SERVER__ANSWER_MEMORY_BYTES", "4294967296"),
    ];
    // 200,000 samples (an uncertainty solve computes the figures, not the history: about
    // 0.05 ms each): seconds of work on two cores.
    let uncertainty = json!({"base": base(4096), "samples": 200_000, "seed": 11,
        "vary": {"contact.gamma": {"uniform": {"min": 0.3, "max": 0.9}}}})
    .to_string();
    // 5,000 points whose 4096-sample histories are asked for: seconds of solving.
    let sweep = json!({"base": base(4096), "parameter": "contact.gamma", "history": true,
        "range": {"min": 0.3, "max": 0.9, "points": 5_000}})
    .to_string();
    let server = Server::start(60_000, &limits);
    stops_when_its_client_leaves(&server, "/impact/uncertainty", &uncertainty, "uncertainty");
    stops_when_its_client_leaves(&server, "/impact/sweep", &sweep, "sweep");
    let server = Server::start(500, &limits);
    stops_at_its_408(
        &server,
        "/impact/uncertainty",
        &uncertainty,
        "uncertainty, 408",
    );
    stops_at_its_408(&server, "/impact/sweep", &sweep, "sweep, 408");
}

#[test]
fn a_batch_whose_client_goes_away_stops_solving() {
    const ITEMS: usize = 40_000;
    let server = Server::start(
        60_000,
        &[
            ("HEAD_IMPACT_LIMITS__MAX_BATCH", "40000"),
            ("HEAD_IMPACT_SERVER__BODY_LIMIT_BYTES", "67108864"),
            ("HEAD_IMPACT_LIMITS__MAX_ANSWER_BYTES", "1073741824"),
            ("HEAD_IMPACT_SERVER__ANSWER_MEMORY_BYTES", "2147483648"),
        ],
    );
    let items: Vec<Value> = (0..ITEMS)
        .map(|i| {
            let mut item = base(16);
            item["impactor"]["velocity"] = json!(3.0 + i as f64 * 1e-6);
            item
        })
        .collect();
    let body = Value::Array(items).to_string();
    let client = server.post("/impact/batch", &body);
    // Solving has begun.
    let start = Instant::now();
    while server.metric(RUNS) == 0.0 {
        assert!(start.elapsed() < Duration::from_secs(20), "never solving");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));
    let left = go_away(client);
    let back = server.wait_for(PERMITS, 0.0, PERMIT_BACK);
    std::thread::sleep(
        (left + Duration::from_millis(500)).saturating_duration_since(Instant::now()),
    );
    let runs = server.metric(RUNS);
    server.assert_quiet_after(left, "batch, client gone");
    let later = server.metric(RUNS);
    eprintln!(
        "batch of {ITEMS}: client gone after {runs} solves, permits back {back:.0?} later, \
         {} solves from 0.5 s to 1.5 s after",
        later - runs
    );
    assert_eq!(later, runs, "solves went on after the client left");
    assert!(
        runs < ITEMS as f64,
        "the batch was not stopped: {runs} solves"
    );
}
