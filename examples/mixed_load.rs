//! Mixed closed-loop load for `scripts/soak.sh`: valid and invalid, cached and uncached,
//! single, batch and sweep requests at once, with the server's memory watched.
//!
//! `cargo run --release --example mixed_load -- URL SECONDS CONNECTIONS SERVER_PID`
//!
//! Each of CONNECTIONS workers sends one request at a time on its own keep-alive connection,
//! drawing the kind of each request from a fixed mix (see `KINDS`). The server's resident set
//! (VmRSS of /proc/SERVER_PID/status) is sampled every 100 ms; its peak (VmHWM) is read at the
//! end. Prints Markdown tables: per kind the answers by status, then the latency percentiles,
//! connection errors and memory. Exits 1 if any answer is a 5xx other than 503, if any
//! connection fails, or if an answer does not have the status its kind expects.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

const CASES: &str = include_str!("../tests/data/impact_cases.json");

/// Kinds of request and their share of the mix (per 100).
const KINDS: [(&str, u32); 8] = [
    ("cached", 30),
    ("distinct", 25),
    ("large", 5),
    ("invalid", 10),
    ("malformed", 5),
    ("batch", 10),
    ("sweep", 5),
    ("health", 10),
];

struct Bodies {
    cases: Vec<serde_json::Value>,
    /// Makes each run's distinct bodies new to a server that served an earlier run.
    offset: f64,
}

impl Bodies {
    fn distinct(&self, n: u64, samples: u64) -> String {
        let mut request = self.cases[(n % 2) as usize].clone();
        request["impactor"]["velocity"] = serde_json::json!(3.0 + self.offset + n as f64 * 1e-7);
        request["output"] = serde_json::json!({ "samples": samples });
        request.to_string()
    }
}

/// The request of `kind` number `n`, and the statuses that are right for it.
fn request(
    client: &reqwest::Client,
    base: &str,
    bodies: &Bodies,
    kind: &str,
    n: u64,
) -> (reqwest::RequestBuilder, &'static [u16]) {
    let post = |path: &str, body: String| {
        client
            .post(format!("{base}{path}"))
            .header("content-type", "application/json")
            .body(body)
    };
    match kind {
        "cached" => (
            post("/impact", bodies.cases[(n % 3) as usize].to_string()),
            &[200, 503],
        ),
        "distinct" => (post("/impact", bodies.distinct(n, 256)), &[200, 503]),
        "large" => (post("/impact", bodies.distinct(n, 16_384)), &[200, 503]),
        "invalid" => {
            let mut request = bodies.cases[0].clone();
            request["head"]["thickness"] = serde_json::json!(1.0);
            request["contact"]["gamma"] = serde_json::json!(n as f64 + 2.0);
            (post("/impact", request.to_string()), &[422, 503])
        }
        "malformed" => {
            let body = bodies.cases[0].to_string();
            let cut = body.len() / 2 + (n as usize % 40);
            (post("/impact", body[..cut].to_owned()), &[400, 503])
        }
        "batch" => {
            let items: Vec<String> = (0..10).map(|i| bodies.distinct(n * 10 + i, 128)).collect();
            (
                post("/impact/batch", format!("[{}]", items.join(","))),
                &[200, 503],
            )
        }
        "sweep" => {
            let base_request = bodies.distinct(n, 128);
            let body = format!(
                r#"{{"base": {base_request}, "parameter": "contact.gamma",
                    "range": {{"min": 0.3, "max": 0.9, "points": 5}}}}"#
            );
            (post("/impact/sweep", body), &[200, 503])
        }
        "health" => (client.get(format!("{base}/health")), &[200]),
        other => unreachable!("{other}"),
    }
}

/// kB of a `/proc/PID/status` line such as `VmRSS:   12345 kB`.
fn status_kb(pid: u32, key: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find(|l| l.starts_with(key))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

#[derive(Default)]
struct Tally {
    /// (kind, status) -> count; status 0 is a connection error.
    answers: BTreeMap<(&'static str, u16), u64>,
    unexpected: u64,
    latencies_us: Vec<u64>,
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: mixed_load URL SECONDS CONNECTIONS SERVER_PID");
        std::process::exit(2);
    }
    let base = args[1].trim_end_matches('/').to_owned();
    let seconds: f64 = args[2].parse().expect("SECONDS");
    let connections: u64 = args[3].parse().expect("CONNECTIONS");
    let pid: u32 = args[4].parse().expect("SERVER_PID");
    let reference: serde_json::Value = serde_json::from_str(CASES).unwrap();
    let bodies = Arc::new(Bodies {
        cases: reference["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["request"].clone())
            .collect(),
        offset: SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap()
            .subsec_nanos() as f64
            * 1e-12,
    });
    let rss_start = status_kb(pid, "VmRSS:").expect("the server's /proc status");
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let rss_samples = Arc::new(Mutex::new(Vec::new()));
    let sampler = {
        let rss_samples = rss_samples.clone();
        tokio::spawn(async move {
            while Instant::now() < deadline {
                if let Some(kb) = status_kb(pid, "VmRSS:") {
                    rss_samples.lock().unwrap().push(kb);
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        })
    };
    let started = Instant::now();
    let mut workers = Vec::new();
    for worker in 0..connections {
        let client = reqwest::Client::builder()
            .pool_max_idle_per_host(1)
            .timeout(Duration::from_secs(60))
            .build()
            .unwrap();
        let (base, bodies) = (base.clone(), bodies.clone());
        workers.push(tokio::spawn(async move {
            let mut tally = Tally::default();
            let mut n = worker * 1_000_000_000;
            let total: u32 = KINDS.iter().map(|k| k.1).sum();
            while Instant::now() < deadline {
                n += 1;
                // A fixed permutation of the mix, different per worker.
                let mut pick = ((n.wrapping_mul(2_654_435_761) >> 7) % total as u64) as u32;
                let kind = KINDS
                    .iter()
                    .find(|(_, share)| {
                        if pick < *share {
                            true
                        } else {
                            pick -= share;
                            false
                        }
                    })
                    .unwrap()
                    .0;
                let (builder, expected) = request(&client, &base, &bodies, kind, n);
                let t = Instant::now();
                let status = match builder.send().await {
                    Ok(response) => {
                        let status = response.status().as_u16();
                        match response.bytes().await {
                            Ok(_) => status,
                            Err(_) => 0,
                        }
                    }
                    Err(_) => 0,
                };
                tally.latencies_us.push(t.elapsed().as_micros() as u64);
                *tally.answers.entry((kind, status)).or_default() += 1;
                if !expected.contains(&status) {
                    tally.unexpected += 1;
                }
            }
            tally
        }));
    }
    let mut all = Tally::default();
    for w in workers {
        let t = w.await.unwrap();
        for (k, v) in t.answers {
            *all.answers.entry(k).or_default() += v;
        }
        all.unexpected += t.unexpected;
        all.latencies_us.extend(t.latencies_us);
    }
    let elapsed = started.elapsed().as_secs_f64();
    sampler.await.unwrap();
    let rss_peak = status_kb(pid, "VmHWM:").expect("the server's /proc status");
    let rss_end = status_kb(pid, "VmRSS:").unwrap_or(0);
    let rss_sampled_max = rss_samples
        .lock()
        .unwrap()
        .iter()
        .copied()
        .max()
        .unwrap_or(0);

    all.latencies_us.sort_unstable();
    let quantile = |q: f64| {
        let v = &all.latencies_us;
        v[((v.len() as f64 - 1.0) * q).round() as usize] as f64 / 1000.0
    };
    let count = |pred: &dyn Fn(u16) -> bool| -> u64 {
        all.answers
            .iter()
            .filter(|((_, s), _)| pred(*s))
            .map(|(_, n)| n)
            .sum()
    };
    let server_errors = count(&|s| s >= 500 && s != 503);
    let shed = count(&|s| s == 503);
    let connection_errors = count(&|s| s == 0);
    let requests = all.latencies_us.len() as u64;

    println!("| kind | share | answers by status |");
    println!("|---|---:|---|");
    for (kind, share) in KINDS {
        let statuses: Vec<String> = all
            .answers
            .iter()
            .filter(|((k, _), _)| *k == kind)
            .map(|((_, s), n)| format!("{s}: {n}"))
            .collect();
        println!("| {kind} | {share} % | {} |", statuses.join(", "));
    }
    println!();
    println!("| figure | value |");
    println!("|---|---:|");
    println!("| connections | {connections} |");
    println!("| duration | {elapsed:.1} s |");
    println!(
        "| requests | {requests} ({:.0}/s) |",
        requests as f64 / elapsed
    );
    println!("| 5xx other than 503 | {server_errors} |");
    println!("| 503 (shed) | {shed} |");
    println!("| connection errors | {connection_errors} |");
    println!("| unexpected statuses | {} |", all.unexpected);
    println!(
        "| latency p50 / p90 / p99 / max | {:.2} / {:.2} / {:.2} / {:.2} ms |",
        quantile(0.5),
        quantile(0.9),
        quantile(0.99),
        quantile(1.0)
    );
    println!(
        "| server RSS at start | {:.1} MiB |",
        rss_start as f64 / 1024.0
    );
    println!(
        "| server RSS peak (VmHWM; max of 100 ms samples) | {:.1} MiB ({:.1} MiB) |",
        rss_peak as f64 / 1024.0,
        rss_sampled_max as f64 / 1024.0
    );
    println!("| server RSS at end | {:.1} MiB |", rss_end as f64 / 1024.0);
    eprintln!("peak_rss_kb={rss_peak}");
    if server_errors > 0 || connection_errors > 0 || all.unexpected > 0 {
        eprintln!("FAILED: 5xx, connection errors or unexpected statuses");
        std::process::exit(1);
    }
}
