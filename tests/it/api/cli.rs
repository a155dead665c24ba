//! The binary: `solve` prints the bytes POST /impact answers; bad configuration exits cleanly;
//! a port in use is one line; SIGTERM stops the server gracefully, under load too; the blocking
//! pool keeps to its bound.

use crate::common::{
    case_body, client_runtime, free_port, run, spawn_app, start_binary_with, thread_count, BIN,
    OPENAPI_FILE,
};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[tokio::test]
async fn solve_prints_the_bytes_the_api_answers() {
    let app = spawn_app().await;
    for i in 0..3 {
        let http = app.post_impact(case_body(i)).await.bytes().await.unwrap();
        let cli = run(&["solve", "-"], case_body(i).as_bytes(), &[]);
        assert_eq!(cli.status.code(), Some(0));
        assert_eq!(cli.stdout, http.to_vec(), "case {i}");
    }
    let dir = std::env::temp_dir().join(format!("head-impact-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("case0.json");
    std::fs::write(&file, case_body(0)).unwrap();
    let from_file = run(&["solve", file.to_str().unwrap()], b"", &[]);
    assert_eq!(from_file.status.code(), Some(0));
    let http = app.post_impact(case_body(0)).await.bytes().await.unwrap();
    assert_eq!(from_file.stdout, http.to_vec());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test]
async fn solve_prints_the_same_problem_as_the_api_and_exits_2() {
    let app = spawn_app().await;
    for body in ["{", "{\"head\": 1, \"extra\": 2}"] {
        let http = app.post_impact(body).await.bytes().await.unwrap();
        let cli = run(&["solve", "-"], body.as_bytes(), &[]);
        assert_eq!(cli.status.code(), Some(2), "{body}");
        assert!(cli.stdout.is_empty());
        assert_eq!(cli.stderr, http.to_vec(), "{body}");
    }
}

#[test]
fn openapi_prints_the_committed_document() {
    let out = run(&["openapi"], b"", &[]);
    assert_eq!(out.status.code(), Some(0));
    let committed = std::fs::read(OPENAPI_FILE).unwrap();
    assert_eq!(out.stdout, committed);
}

/// Arguments, environment, and a text the one-line error must contain.
type Case<'a> = (&'a [&'a str], &'a [(&'a str, &'a str)], &'a str);

#[test]
fn bad_configuration_is_one_line_and_a_failure_exit() {
    let missing = std::env::temp_dir().join("head-impact-no-such-config.toml");
    let file = |name: &str, text: &str| {
        let path =
            std::env::temp_dir().join(format!("head-impact-{}-{name}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_owned()
    };
    let malformed = file("malformed", "[server\nbind = 1\n");
    let unknown_key = file("unknown-key", "[server]\nbnd = \"127.0.0.1:1\"\n");
    let unknown_section = file("unknown-section", "[sever]\nbind = \"127.0.0.1:1\"\n");
    let wrong_type = file("wrong-type", "[cache]\nmax_bytes = \"lots\"\n");
    let cases: [Case; 8] = [
        (&["serve", "--config", &malformed], &[], "line 1"),
        (
            &["serve", "--config", &unknown_key],
            &[],
            "unknown key server.bnd",
        ),
        (
            &["--config", &unknown_section],
            &[],
            "unknown section [sever]",
        ),
        (&["serve", "--config", &wrong_type], &[], "cache.max_bytes"),
        (
            &["serve"],
            &[("HEAD_IMPACT_SERVER__BND", "x")],
            "HEAD_IMPACT_SERVER__BND",
        ),
        (
            &[],
            &[("HEAD_IMPACT_CACHE__MAX_BYTES", "lots")],
            "cache.max_bytes",
        ),
        (
            &["serve"],
            &[("HEAD_IMPACT_SERVER__BIND", "nowhere")],
            "server.bind",
        ),
        (
            &["serve", "--config", missing.to_str().unwrap()],
            &[],
            "cannot read config file",
        ),
    ];
    for (args, env, needle) in cases {
        let out = run(args, b"", env);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?} {env:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_port_in_use_is_one_line_and_a_failure_exit() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let bind = taken.local_addr().unwrap().to_string();
    let out = run(&["serve"], b"", &[("HEAD_IMPACT_SERVER__BIND", &bind)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&format!("cannot listen on {bind}")),
        "{stderr}"
    );
    assert!(stderr.contains("in use"), "{stderr}");
}

#[test]
fn the_binary_serves_until_sigterm() {
    let (mut server, bind) = start_binary();
    let status = terminate(&mut server, Duration::from_secs(10));
    assert!(status.success(), "{status}");
    let mut logs = String::new();
    std::io::Read::read_to_string(&mut server.stderr.take().unwrap(), &mut logs).unwrap();
    let first: serde_json::Value = serde_json::from_str(logs.lines().next().unwrap()).unwrap();
    assert_eq!(first["message"], "listening", "JSON log lines: {logs}");
    assert!(logs.contains("SIGTERM received"), "{logs}");
    let probe = run(&["health-check", "--addr", &bind], b"", &[]);
    assert_eq!(probe.status.code(), Some(1));
}

/// Sends SIGTERM and waits at most `limit` for the exit status.
fn terminate(server: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let killed = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = server.try_wait().unwrap() {
            return status;
        }
        assert!(
            Instant::now() < deadline,
            "no exit within {limit:?} of SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts the binary on a free port with JSON logs on a pipe; returns it and its address once
/// it answers health checks.
fn start_binary() -> (std::process::Child, String) {
    start_binary_logging("json")
}

/// [`start_binary`] with logs in `format` ("text" or "json").
fn start_binary_logging(format: &str) -> (std::process::Child, String) {
    start_binary_with(&[("HEAD_IMPACT_LOG__FORMAT", format)])
}

/// An answer of POST /impact, read to its end as JSON, its forces counted but not converted.
#[derive(serde::Deserialize)]
struct Answered {
    history: AnsweredHistory,
}

#[derive(serde::Deserialize)]
struct AnsweredHistory {
    force: Vec<serde::de::IgnoredAny>,
}

#[derive(Default, Debug)]
struct LoadTally {
    /// 200 answers read to their end and parsed.
    whole: usize,
    /// Answers whose head arrived but whose body did not (the failure this test is about).
    cut_off: usize,
    /// Requests the server never took (refused or closed connections once it stopped).
    not_taken: usize,
}

#[test]
fn sigterm_under_load_completes_every_accepted_request_and_exits_0() {
    let (mut server, bind) = start_binary();
    // The log is read because this test checks which answers the server logged.
    let mut stderr = server.stderr.take().unwrap();
    let log_reader = std::thread::spawn(move || {
        let mut logs = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut logs).unwrap();
        logs
    });
    let url = format!("http://{bind}/impact");
    let runtime = client_runtime();
    let tally = std::sync::Arc::new(std::sync::Mutex::new(LoadTally::default()));
    let clients: Vec<_> = (0..16)
        .map(|client| {
            let (url, tally) = (url.clone(), tally.clone());
            runtime.spawn(async move {
                let http = reqwest::Client::new();
                for n in 0.. {
                    // Distinct bodies of 4096 samples: each its own solve and a long answer.
                    let body = crate::common::edited_case(|r| {
                        r["impactor"]["velocity"] =
                            serde_json::json!(3.0 + (client * 100_000 + n) as f64 * 1e-7);
                        r["output"] = serde_json::json!({"samples": 4096});
                    });
                    let sent = http
                        .post(&url)
                        .header("content-type", "application/json")
                        .body(body)
                        .send()
                        .await;
                    let Ok(response) = sent else {
                        let mut t = tally.lock().unwrap();
                        t.not_taken += 1;
                        if t.not_taken > 200 {
                            return;
                        }
                        continue;
                    };
                    let status = response.status();
                    // Checked without building the numbers: a client that parsed each answer
                    // whole kept the server waiting, and at SIGTERM sometimes no request was
                    // in flight.
                    let whole = match response.bytes().await {
                        Ok(bytes) => serde_json::from_slice::<Answered>(&bytes)
                            .is_ok_and(|a| a.history.force.len() == 4096),
                        Err(_) => false,
                    };
                    let mut t = tally.lock().unwrap();
                    if status == 200 && whole {
                        t.whole += 1;
                    } else {
                        t.cut_off += 1;
                    }
                }
            })
        })
        .collect();
    // SIGTERM once the clients are really sending (a fixed wait was too short on a busy
    // machine: no request was in flight yet).
    let started = Instant::now();
    while tally.lock().unwrap().whole < 50 {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the clients never got going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // ... and once the server itself says requests are in flight: on a machine kept busy by
    // something else the clients' threads could all be between two requests at the signal.
    let metrics_url = format!("http://{bind}/metrics");
    let in_flight = || -> f64 {
        runtime.block_on(async {
            let text = reqwest::get(&metrics_url)
                .await
                .unwrap()
                .text()
                .await
                .unwrap();
            crate::common::metric_in(&text, "head_impact_requests_in_flight")
        })
    };
    while in_flight() < 4.0 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the server never had 4 requests in flight"
        );
    }
    let status = terminate(&mut server, Duration::from_secs(15));
    for client in clients {
        runtime.block_on(client).unwrap();
    }
    assert!(status.success(), "exit status {status}");
    let logs = log_reader.join().unwrap();
    let lines: Vec<serde_json::Value> = logs
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let signal = lines
        .iter()
        .position(|l| l["message"] == "SIGTERM received, finishing requests in flight")
        .expect("the signal is logged");
    let answered = |l: &serde_json::Value| {
        l["message"] == "finished processing request" && l["span"]["uri"] == "/impact"
    };
    let answered_total = lines.iter().filter(|l| answered(l)).count();
    // The latency is a number that log pipelines can aggregate, not a string.
    assert!(lines
        .iter()
        .filter(|l| answered(l))
        .all(|l| l["latency_ms"].is_number()));
    let answered_after_signal = lines[signal..].iter().filter(|l| answered(l)).count();
    let tally = tally.lock().unwrap();
    eprintln!(
        "{tally:?}; the server answered {answered_total}, {answered_after_signal} after SIGTERM"
    );
    assert_eq!(tally.cut_off, 0, "{tally:?}");
    assert!(tally.whole > 0);
    // Every answer the server started, the clients received whole.
    assert_eq!(tally.whole, answered_total, "{tally:?}");
    assert!(
        answered_after_signal > 0,
        "no request was in flight at SIGTERM; the test proved nothing"
    );
    assert!(lines.last().unwrap()["message"] == "stopped", "{logs}");
}

/// Issue 15: with stdout and stderr on pipes nobody reads, the server used to block writing a
/// log line after ~175 requests and then answered nothing, /health included.
#[test]
fn a_stalled_log_sink_does_not_stall_the_service() {
    let bind = format!("127.0.0.1:{}", free_port());
    let mut server = Command::new(BIN)
        .env("HEAD_IMPACT_SERVER__BIND", &bind)
        .env("HEAD_IMPACT_LOG__LEVEL", "debug")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Held, never read: the pipes fill up and stay full.
    let (_stdout, _stderr) = (server.stdout.take(), server.stderr.take());
    let runtime = client_runtime();
    let base = format!("http://{bind}");
    let answered = runtime.block_on(async {
        let started = Instant::now();
        let http = reqwest::Client::new();
        while http.get(format!("{base}/health")).send().await.is_err() {
            assert!(started.elapsed() < Duration::from_secs(10), "never up");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let clients: Vec<_> = (0..8)
            .map(|_| {
                let (http, url) = (reqwest::Client::new(), format!("{base}/health"));
                tokio::spawn(async move {
                    let mut ok = 0;
                    for _ in 0..2500 {
                        let response =
                            tokio::time::timeout(Duration::from_secs(5), http.get(&url).send())
                                .await
                                .expect("answered within 5 s")
                                .expect("answered");
                        if response.status() == 200 {
                            ok += 1;
                        }
                    }
                    ok
                })
            })
            .collect();
        let mut answered = 0;
        for client in clients {
            answered += client.await.unwrap();
        }
        let start = Instant::now();
        let health = http.get(format!("{base}/health")).send().await.unwrap();
        assert_eq!(health.status(), 200);
        assert!(
            start.elapsed() < Duration::from_secs(1),
            "/health slow after the stall"
        );
        let metrics = http
            .get(format!("{base}/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        let dropped = crate::common::metric_in(&metrics, "head_impact_log_lines_dropped_total");
        assert!(
            dropped > 0.0,
            "the sink never stalled; the test proved nothing"
        );
        eprintln!("20000 requests answered with the log sink stalled; {dropped} lines dropped");
        answered
    });
    assert_eq!(answered, 20_000);
    let _ = server.kill();
    let _ = server.wait();
}

#[test]
fn text_logs_on_a_pipe_carry_no_colour_codes() {
    let (mut server, _) = start_binary_logging("text");
    assert!(terminate(&mut server, Duration::from_secs(10)).success());
    let mut logs = String::new();
    std::io::Read::read_to_string(&mut server.stderr.take().unwrap(), &mut logs).unwrap();
    assert!(logs.contains("listening"), "{logs}");
    assert!(!logs.contains('\u{1b}'), "{logs}");
}

/// The server's blocking pool is bounded by one thread per solver permit and two more
/// (`Settings::blocking_threads`): without the bound, tokio let it grow to a dozen threads
/// under mixed load, each with a heap arena of its own. Every client here sends bodies that
/// are parsed on the pool without a permit and then solved on it with one, so an unbounded
/// pool would start a thread for each of them.
#[test]
fn the_blocking_pool_stays_within_its_bound_under_concurrent_large_requests() {
    const CLIENTS: usize = 12;
    const REQUESTS: usize = 6;
    let (mut server, bind) = start_binary_with(&[("HEAD_IMPACT_SOLVER__MAX_CONCURRENT", "1")]);
    drop(server.stderr.take());
    let pid = server.id();
    let at_start = thread_count(pid);
    let url = format!("http://{bind}/impact");
    let runtime = client_runtime();
    let clients: Vec<_> = (0..CLIENTS)
        .map(|client| {
            let url = url.clone();
            runtime.spawn(async move {
                let http = reqwest::Client::new();
                let mut answered = 0;
                for n in 0..REQUESTS {
                    // 8000 output times: a body of about 180 kB (parsed off the workers above
                    // 64 KiB) and more than 1024 times (solved on the pool); distinct, so no
                    // answer comes from the cache.
                    let times: Vec<f64> = (1..=8000)
                        .map(|k| k as f64 * 1e-7 + (client * REQUESTS + n) as f64 * 1e-12)
                        .collect();
                    let body = crate::common::edited_case(|r| {
                        r["output"] = serde_json::json!({ "times": times });
                    });
                    let response = http
                        .post(&url)
                        .header("content-type", "application/json")
                        .body(body)
                        .send()
                        .await
                        .unwrap();
                    assert_eq!(response.status(), 200);
                    response.bytes().await.unwrap();
                    answered += 1;
                }
                answered
            })
        })
        .collect();
    let mut most = at_start;
    while !clients.iter().all(|c| c.is_finished()) {
        most = most.max(thread_count(pid));
        std::thread::sleep(Duration::from_millis(2));
    }
    let answered: usize = clients
        .into_iter()
        .map(|c| runtime.block_on(c).unwrap())
        .sum();
    terminate(&mut server, Duration::from_secs(15));
    assert_eq!(answered, CLIENTS * REQUESTS);
    // One solver permit: at most three blocking threads beyond those running at start.
    assert!(
        most <= at_start + 3,
        "{most} threads at most, {at_start} at start"
    );
}
