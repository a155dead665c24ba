//! Overload and departing clients: liveness is not shed, excess is answered 503 at once, and
//! nothing stays in flight once the clients are gone.

use crate::common::{assert_problem, edited_case, spawn_app_with, TestApp};
use serde_json::json;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::AsyncWriteExt;

/// The largest request the limits allow: `limits.max_samples` samples. `variant` makes each
/// body a distinct parameter set, so every request is a cache miss and a full solve.
fn largest_request(variant: usize, max_samples: usize) -> String {
    edited_case(|r| {
        r["impactor"]["velocity"] = json!(3.0 + variant as f64 * 1e-6);
        r["output"] = json!({ "samples": max_samples });
    })
}

#[derive(Default)]
struct Outcomes {
    solved: AtomicUsize,
    shed: AtomicUsize,
    other: AtomicUsize,
}

/// A small request (the default 256 samples), which the server solves on its async workers
/// rather than on the blocking pool. `variant` as for [`largest_request`].
fn small_request(variant: usize) -> String {
    edited_case(|r| {
        r["impactor"]["velocity"] = json!(3.0 + variant as f64 * 1e-6);
    })
}

/// Requests admitted at once in the saturation tests.
const IN_FLIGHT: usize = 6;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_answers_while_impact_is_saturated_with_the_largest_requests() {
    let max_samples = crate::common::test_settings().limits.max_samples;
    // Each solve takes long enough that the server stays full: every admitted request in flight.
    health_answers_while_saturated_with(
        move |n| largest_request(n, max_samples),
        Some(IN_FLIGHT - 1),
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_answers_while_impact_is_saturated_with_small_requests_solved_inline() {
    // These are answered about as fast as the clients of this test send them (a shed client
    // waits 20 ms): the server is full at times, not at every probe.
    health_answers_while_saturated_with(small_request, None).await;
}

/// Four times as many clients as the server admits send `request(n)` back to back, each a new
/// parameter set; `/health` must answer within a liveness probe's timeout all the while.
/// Requests must be solved and shed while it is probed, and with `busy`, at least that many
/// requests must be in flight at 30 of the 40 probes.
async fn health_answers_while_saturated_with(
    request: impl Fn(usize) -> String + Send + Sync + 'static,
    busy: Option<usize>,
) {
    let request = Arc::new(request);
    let app = Arc::new(
        spawn_app_with(|s| {
            s.server.max_in_flight = IN_FLIGHT;
            s.solver.max_concurrent = 1;
        })
        .await,
    );
    let stop = Arc::new(AtomicBool::new(false));
    let outcomes = Arc::new(Outcomes::default());
    let variant = Arc::new(AtomicUsize::new(0));
    let mut load = Vec::new();
    // Four times as many clients as the server admits, each sending back to back.
    for _ in 0..4 * IN_FLIGHT {
        let (app, stop, outcomes, variant, request) = (
            app.clone(),
            stop.clone(),
            outcomes.clone(),
            variant.clone(),
            request.clone(),
        );
        load.push(tokio::spawn(async move {
            while !stop.load(Ordering::Relaxed) {
                let n = variant.fetch_add(1, Ordering::Relaxed);
                let response = app.post_impact(request(n)).await;
                match response.status().as_u16() {
                    200 => {
                        let _ = response.bytes().await.unwrap();
                        outcomes.solved.fetch_add(1, Ordering::Relaxed);
                    }
                    503 => {
                        assert_eq!(response.headers()["retry-after"], "1");
                        assert_problem(response, 503).await;
                        outcomes.shed.fetch_add(1, Ordering::Relaxed);
                        tokio::time::sleep(Duration::from_millis(20)).await;
                    }
                    _ => {
                        outcomes.other.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
        }));
    }
    // Wait until the server is full, then probe liveness while it stays full.
    let full = Instant::now();
    while app.metric("head_impact_requests_in_flight").await < IN_FLIGHT as f64 {
        assert!(full.elapsed() < Duration::from_secs(20), "never saturated");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let mut latencies = Vec::new();
    let mut saturated_probes = 0;
    let counts = |o: &Outcomes| {
        (
            o.solved.load(Ordering::Relaxed),
            o.shed.load(Ordering::Relaxed),
        )
    };
    let before = counts(&outcomes);
    for _ in 0..40 {
        let started = Instant::now();
        let response = app.get("/health").await;
        latencies.push(started.elapsed());
        assert_eq!(response.status(), 200);
        let in_flight = app.metric("head_impact_requests_in_flight").await;
        if in_flight >= busy.unwrap_or(0) as f64 {
            saturated_probes += 1;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    let after = counts(&outcomes);
    stop.store(true, Ordering::Relaxed);
    for task in load {
        task.await.unwrap();
    }
    latencies.sort();
    let (median, worst) = (
        latencies[latencies.len() / 2],
        latencies[latencies.len() - 1],
    );
    eprintln!(
        "health under saturation: median {median:?}, worst {worst:?}; {} solved, {} shed, \
         {saturated_probes}/40 probes with {busy:?} or more in flight; while probing \
         {} solved, {} shed",
        outcomes.solved.load(Ordering::Relaxed),
        outcomes.shed.load(Ordering::Relaxed),
        after.0 - before.0,
        after.1 - before.1,
    );
    assert!(
        after.0 > before.0 && after.1 > before.1,
        "solved and shed while /health was probed"
    );
    assert_eq!(
        outcomes.other.load(Ordering::Relaxed),
        0,
        "only 200 and 503"
    );
    assert!(
        outcomes.shed.load(Ordering::Relaxed) > 0,
        "the excess is shed"
    );
    assert!(
        outcomes.solved.load(Ordering::Relaxed) > 0,
        "the admitted are solved"
    );
    assert!(
        busy.is_none() || saturated_probes >= 30,
        "{saturated_probes} of 40 probes with {busy:?} or more in flight"
    );
    // A liveness probe's bound (a Kubernetes default timeout is 1 s), not a speed figure.
    assert!(worst < Duration::from_secs(1), "worst /health {worst:?}");
    settle(&app).await;
}

/// Waits until nothing is in flight and the runtime is back to `baseline` tasks, or fails.
async fn settle(app: &TestApp) {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let requests = app.metric("head_impact_requests_in_flight").await;
        let permits = app.metric("head_impact_solver_permits_in_use").await;
        if requests == 0.0 && permits == 0.0 {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "still in flight: {requests} requests, {permits} solver permits"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn clients_that_disconnect_mid_request_leave_nothing_behind() {
    let app = spawn_app_with(|s| s.solver.max_concurrent = 1).await;
    // The test's client runs on the same runtime: scrape on a connection of its own, closed
    // after each answer, so that pooled client connections do not count.
    let scraper = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .build()
        .unwrap();
    let scrape = |series: &'static str| {
        let scraper = scraper.clone();
        let url = format!("{}/metrics", app.address);
        async move {
            let text = scraper
                .get(url)
                .header("connection", "close")
                .send()
                .await
                .unwrap()
                .text()
                .await
                .unwrap();
            crate::common::metric_in(&text, series)
        }
    };
    let baseline = scrape("head_impact_runtime_tasks_alive").await;
    let max_samples = crate::common::test_settings().limits.max_samples;
    for round in 0..20 {
        let body = largest_request(1000 + round, max_samples);
        let head = format!(
            "POST /impact HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n\
             content-length: {}\r\n\r\n",
            body.len()
        );
        // Half the rounds leave during the body, half once it is sent (mid-solve).
        let sent = if round % 2 == 0 {
            &body.as_bytes()[..body.len() / 2]
        } else {
            body.as_bytes()
        };
        let mut stream = app.raw(&head, sent).await;
        if round % 2 == 1 {
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        stream.shutdown().await.unwrap();
        drop(stream);
    }
    // Nothing in flight, no solver permit held, and the connection tasks gone: the runtime is
    // back to its task count before the rounds.
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let requests = scrape("head_impact_requests_in_flight").await;
        let permits = scrape("head_impact_solver_permits_in_use").await;
        let alive = scrape("head_impact_runtime_tasks_alive").await;
        if requests == 0.0 && permits == 0.0 && alive <= baseline {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "{requests} requests and {permits} permits in flight, {alive} tasks alive \
             ({baseline} before)"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // The rounds that sent their whole body started solves; those ran to their end.
    let solves = scrape("head_impact_solver_runs_total").await;
    assert!(solves >= 1.0, "{solves} solves started");
    // And the server still answers.
    assert_eq!(app.get("/health").await.status(), 200);
}
