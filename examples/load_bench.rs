//! Closed-loop HTTP load generator for `scripts/load-bench.sh`.
//!
//! `cargo run --release --example load_bench -- URL SCENARIO SECONDS CONNECTIONS`
//! with SCENARIO one of `health` (GET /health), `cached` (POST /impact, one body: every
//! request after the first is a cache hit) or `distinct` (POST /impact, a new impactor
//! velocity per request: every request is a cache miss and a solve). Each of CONNECTIONS
//! workers sends one request at a time on its own keep-alive connection for SECONDS seconds.
//! `batch` posts POST /impact/batch requests of 400 distinct items each. `inprocess` needs no
//! server (URL is ignored): it times `head_impact::service::impact` on distinct-velocity
//! requests, the work each uncached POST /impact does besides HTTP and JSON, on CONNECTIONS
//! threads at once (1: the other cores idle; one a core: every core busy, as in a loaded
//! server).
//! A scenario named with `-summary` (`cached-summary`, `distinct-summary`, `batch-summary`,
//! `inprocess-summary`) sends the same requests with `"history": false`: summary answers.
//! Prints one Markdown table row: scenario, requests/s (items/s for batch), p50 and p99
//! latency (ms), errors; then a line `completed N` (requests, or batch items).

use head_impact::contract::Request;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

const CASE: &str = include_str!("../tests/data/impact_cases.json");

/// The first reference case's request with its impactor velocity left as `"VELOCITY"`, and
/// `"history": false` when `summary`.
fn body_template(summary: bool) -> String {
    let reference: serde_json::Value = serde_json::from_str(CASE).unwrap();
    let mut request = reference["cases"][0]["request"].clone();
    request["impactor"]["velocity"] = serde_json::json!("VELOCITY");
    if summary {
        request["history"] = serde_json::json!(false);
    }
    request.to_string()
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: load_bench URL health|cached|distinct|batch|inprocess[-summary] SECONDS CONNECTIONS");
        std::process::exit(2);
    }
    let base = args[1].trim_end_matches('/').to_owned();
    let (scenario, summary) = match args[2].strip_suffix("-summary") {
        Some(scenario) => (scenario.to_owned(), true),
        None => (args[2].clone(), false),
    };
    let seconds: f64 = args[3].parse().expect("SECONDS");
    let connections: usize = args[4].parse().expect("CONNECTIONS");
    let template = Arc::new(body_template(summary));
    if scenario == "inprocess" {
        in_process(&args[2], &template, seconds, connections.max(1));
        return;
    }
    let cached_body = Arc::new(template.replace("\"VELOCITY\"", "3.0"));
    // Distinct velocities from run to run, so that no run hits an earlier run's cache.
    let offset = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as f64
        * 1e-12;
    let counter = Arc::new(AtomicU64::new(0));
    let errors = Arc::new(AtomicU64::new(0));
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let started = Instant::now();
    let mut workers = Vec::new();
    for _ in 0..connections {
        let client = reqwest::Client::builder()
            .pool_max_idle_per_host(1)
            .build()
            .unwrap();
        let (base, scenario) = (base.clone(), scenario.clone());
        let (template, cached_body) = (template.clone(), cached_body.clone());
        let (counter, errors) = (counter.clone(), errors.clone());
        workers.push(tokio::spawn(async move {
            let mut latencies = Vec::with_capacity(1 << 16);
            while Instant::now() < deadline {
                let request = match scenario.as_str() {
                    "health" => client.get(format!("{base}/health")),
                    "cached" => client
                        .post(format!("{base}/impact"))
                        .header("content-type", "application/json")
                        .body(cached_body.as_str().to_owned()),
                    "distinct" => {
                        let k = counter.fetch_add(1, Ordering::Relaxed) as f64;
                        let velocity = 3.0 + offset + k * 1e-7;
                        client
                            .post(format!("{base}/impact"))
                            .header("content-type", "application/json")
                            .body(template.replace("\"VELOCITY\"", &format!("{velocity:?}")))
                    }
                    "batch" => {
                        let first = counter.fetch_add(BATCH_ITEMS, Ordering::Relaxed) as f64;
                        let items: Vec<String> = (0..BATCH_ITEMS)
                            .map(|k| {
                                let velocity = 3.0 + offset + (first + k as f64) * 1e-7;
                                template.replace("\"VELOCITY\"", &format!("{velocity:?}"))
                            })
                            .collect();
                        client
                            .post(format!("{base}/impact/batch"))
                            .header("content-type", "application/json")
                            .body(format!("[{}]", items.join(",")))
                    }
                    other => panic!("unknown scenario {other}"),
                };
                let t = Instant::now();
                let ok = match request.send().await {
                    Ok(response) => {
                        let ok = response.status().is_success();
                        ok && response.bytes().await.is_ok()
                    }
                    Err(_) => false,
                };
                if ok {
                    latencies.push(t.elapsed().as_micros() as u64);
                } else {
                    errors.fetch_add(1, Ordering::Relaxed);
                }
            }
            latencies
        }));
    }
    let mut latencies = Vec::new();
    for w in workers {
        latencies.extend(w.await.unwrap());
    }
    let elapsed = started.elapsed().as_secs_f64();
    latencies.sort_unstable();
    let quantile = |q: f64| {
        if latencies.is_empty() {
            f64::NAN
        } else {
            let i = ((latencies.len() as f64 - 1.0) * q).round() as usize;
            latencies[i] as f64 / 1000.0
        }
    };
    let per_request = if scenario == "batch" { BATCH_ITEMS } else { 1 };
    let completed = latencies.len() as u64 * per_request;
    report(&format!(
        "| {} | {:.0} | {:.3} | {:.3} | {} |\ncompleted {completed}\n",
        args[2],
        completed as f64 / elapsed,
        quantile(0.50),
        quantile(0.99),
        errors.load(Ordering::Relaxed)
    ));
}

/// Prints `lines` in one write: a reader that takes the first line and closes the pipe
/// (`| head -1`) must not make a second write fail.
fn report(lines: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(lines.as_bytes());
}

/// Items of one `batch` request.
const BATCH_ITEMS: u64 = 400;

/// `inprocess`: service::impact on distinct requests for SECONDS, on `threads` threads.
fn in_process(name: &str, template: &str, seconds: f64, threads: usize) {
    use head_impact::contract::{Contract, ImpactRequest, Limits};
    let contract = Contract::new(Limits::default());
    let cases: Vec<_> = (0..1000)
        .map(|k| {
            let body = template.replace("\"VELOCITY\"", &format!("{:?}", 3.0 + k as f64 * 1e-7));
            ImpactRequest::from_json_slice(body.as_bytes(), &contract.validator).expect("valid")
        })
        .collect();
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let started = Instant::now();
    // Each thread times its own solves; several at once show the cost with every core busy,
    // as it is inside a loaded server.
    let mut latencies: Vec<u64> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut latencies = Vec::new();
                    while Instant::now() < deadline {
                        for case in &cases {
                            let t = Instant::now();
                            std::hint::black_box(
                                head_impact::service::impact(std::hint::black_box(case)).ok(),
                            );
                            latencies.push(t.elapsed().as_nanos() as u64);
                        }
                    }
                    latencies
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a timing thread"))
            .collect()
    });
    let elapsed = started.elapsed().as_secs_f64();
    latencies.sort_unstable();
    let at = |q: f64| latencies[((latencies.len() - 1) as f64 * q).round() as usize] as f64 / 1e6;
    report(&format!(
        "| {} | {:.0} | {:.3} | {:.3} | 0 |\ncompleted {}\n",
        name,
        latencies.len() as f64 / elapsed,
        at(0.5),
        at(0.99),
        latencies.len()
    ));
}
