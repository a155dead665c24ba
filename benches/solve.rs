//! `solve`: the whole computation behind POST /impact (poles, cut rule, summary and history)
//! for the first reference case, with 256 and 4096 samples.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use head_impact::model::{ImpactRequest, Limits};
use std::hint::black_box;

fn request(samples: usize) -> ImpactRequest {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut body = root["cases"][0]["request"].clone();
    body["output"] = serde_json::json!({ "samples": samples });
    ImpactRequest::from_json_value(&body, &Limits::default()).expect("valid request")
}

fn solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve");
    for samples in [256, 4096] {
        let req = request(samples);
        group.bench_with_input(BenchmarkId::from_parameter(samples), &req, |b, req| {
            b.iter(|| head_impact::impact(black_box(req)).expect("solves"))
        });
    }
    group.finish();
}

criterion_group!(benches, solve);
criterion_main!(benches);
