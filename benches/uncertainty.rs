//! `uncertainty`: the whole computation behind `POST /impact/uncertainty` without HTTP
//! ([`head_impact::engine::uncertainty::answer`]: parse and validate, draw 10,000
//! Latin hypercube samples of three fields and validate each, cache look-ups, chunks of solves
//! on the blocking pool under the solver permits, cache inserts, the statistics and the JSON
//! answer) for the first reference case with the three distributions, on a fresh
//! state (empty cache) per iteration.
//!
//! `cargo bench --bench uncertainty`

use bytes::Bytes;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use head_impact::config::Settings;
use head_impact::engine::uncertainty;
use head_impact::engine::Encoding;
use head_impact::engine::Engine;
use serde_json::{json, Value};

/// Samples of one request.
const SAMPLES: usize = 10_000;

/// The first reference case with gamma, tau_eps and the impact velocity uncertain.
fn body() -> Bytes {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: Value = serde_json::from_str(&text).expect("JSON");
    let body = json!({
        "base": root["cases"][0]["request"].clone(),
        "vary": {
            "contact.gamma": {"normal": {"mean": 0.6, "sd": 0.05}},
            "contact.tau_eps": {"lognormal": {"median": 1e-6, "gsd": 1.5}},
            "impactor.velocity": {"uniform": {"min": 3, "max": 5}}
        },
        "samples": SAMPLES,
        "seed": 7
    });
    Bytes::from(serde_json::to_vec(&body).expect("serializes"))
}

fn uncertainty(c: &mut Criterion) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let body = body();
    let settings = Settings::default();
    // Every sample solves: a failure here would make the figure meaningless.
    let (answer, _) = runtime
        .block_on(uncertainty::answer(
            &Engine::new(&settings),
            body.clone(),
            Encoding::Json,
        ))
        .expect("a valid request");
    let answer: Value = serde_json::from_slice(&answer).expect("JSON answer");
    assert_eq!(answer["solved"], SAMPLES);

    let mut group = c.benchmark_group("uncertainty");
    group.sample_size(10);
    group.bench_function("10000x3", |b| {
        b.iter_batched(
            || Engine::new(&settings),
            |state| {
                runtime
                    .block_on(uncertainty::answer(&state, body.clone(), Encoding::Json))
                    .expect("solves")
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, uncertainty);
criterion_main!(benches);
