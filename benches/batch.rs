//! `batch`: the whole computation behind `POST /impact/batch` without HTTP
//! ([`head_impact::engine::batch::solve_batch`]: parse and validate the array, cache look-ups,
//! chunks of solves on the blocking pool under the solver permits, cache inserts, the JSON
//! answer) for 1000 distinct scenarios with the default 256 samples each, on a fresh state
//! (empty cache) per iteration. Criterion reports the throughput in scenarios per second.
//!
//! `cargo bench --bench batch`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use head_impact::config::Settings;
use head_impact::engine::batch::solve_batch;
use head_impact::engine::Engine;
use serde_json::{json, Value};

/// Scenarios in one batch.
const SCENARIOS: usize = 1000;

/// The first reference case with 1000 distinct impact velocities and fractional orders.
fn body() -> Vec<u8> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: Value = serde_json::from_str(&text).expect("JSON");
    let base = root["cases"][0]["request"].clone();
    let items: Vec<Value> = (0..SCENARIOS)
        .map(|k| {
            let mut item = base.clone();
            item["impactor"]["velocity"] = json!(1.0 + k as f64 * 0.004);
            item["contact"]["gamma"] = json!(0.3 + 0.6 * (k % 97) as f64 / 96.0);
            item
        })
        .collect();
    serde_json::to_vec(&items).expect("serializes")
}

fn batch(c: &mut Criterion) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let body = body();
    let settings = Settings::default();
    // Every item solves: a failure here would make the figure meaningless.
    let answer = runtime
        .block_on(solve_batch(&Engine::new(&settings), &body))
        .expect("a valid batch");
    let items: Vec<Value> = serde_json::from_slice(&answer).expect("JSON answer");
    assert_eq!(items.len(), SCENARIOS);
    assert!(items.iter().all(|item| item.get("result").is_some()));

    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(SCENARIOS as u64));
    group.sample_size(20);
    group.bench_function("1000x256", |b| {
        b.iter_batched(
            || Engine::new(&settings),
            |state| {
                runtime
                    .block_on(solve_batch(&state, &body))
                    .expect("solves")
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
