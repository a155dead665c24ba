//! `solve`: the solver alone for the first reference case (poles, cut rule, summary and the
//! force history on a uniform grid over the contact), with 256 and 4096 samples: the figures
//! of the solver issue. `impact`: the whole computation behind POST /impact for the same
//! requests, severity block and response assembly included (serialization excluded), and
//! `impact/256+sensitivities` with the sensitivities block as well. `solve/256-rigid` and
//! `impact/256-rigid`: the same for README's whole-impact example (`"model": "rigid"`, a 5 kg
//! impactor at 5 m/s on a 4.5 kg head), to compare with `solve/256` and `impact/256`.
//! `parse`: one POST /impact body (the first reference case) to its validated computation:
//! the JSON parse, the check against the published schema and the domain's rules.
//! `serialize/256`: the answer of `impact/256` to the exact bytes of its 200 body, as the
//! service writes it (`head_impact::engine::permits::answer_of`'s encoding).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use head_impact::contract::Request;
use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::domain::ImpactCase;
use head_impact::solver::Solution;
use std::hint::black_box;

fn request(samples: usize) -> ImpactCase {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut body = root["cases"][0]["request"].clone();
    body["output"] = serde_json::json!({ "samples": samples });
    ImpactRequest::validate(&body, &Contract::new(Limits::default()).validator)
        .expect("valid request")
}

/// README's whole-impact example with 256 samples.
fn rigid_request() -> ImpactCase {
    let rigid = serde_json::json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 4e5, "e_inf": 8e5, "gamma": 0.5, "tau_eps": 1e-3},
        "output": {"samples": 256}});
    ImpactRequest::validate(&rigid, &Contract::new(Limits::default()).validator)
        .expect("valid request")
}

/// Poles, cut rule, summary and `samples` forces over the contact: what the solver issue asks.
fn solve_only(request: &ImpactCase, samples: usize) -> Vec<f64> {
    let solution = Solution::new(request.scenario()).expect("solves");
    let summary = solution.summary().expect("summary");
    let end = summary.contact_duration.unwrap_or(summary.horizon);
    solution.force_on_grid(
        end / (samples - 1) as f64,
        samples,
        summary.contact_duration,
    )
}

fn solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve");
    for samples in [256, 4096] {
        let req = request(samples);
        group.bench_with_input(BenchmarkId::from_parameter(samples), &req, |b, req| {
            b.iter(|| solve_only(black_box(req), samples))
        });
    }
    let rigid = rigid_request();
    group.bench_function("256-rigid", |b| {
        b.iter(|| solve_only(black_box(&rigid), 256))
    });
    group.finish();
    let mut group = c.benchmark_group("impact");
    for samples in [256, 4096] {
        let req = request(samples);
        group.bench_with_input(BenchmarkId::from_parameter(samples), &req, |b, req| {
            b.iter(|| head_impact::service::impact(black_box(req)).expect("solves"))
        });
    }
    // The same 256-sample request with the sensitivities block (issue 14: aim at most 3x
    // impact/256).
    let req = request(256).with_sensitivities(true);
    group.bench_function("256+sensitivities", |b| {
        b.iter(|| head_impact::service::impact(black_box(&req)).expect("solves"))
    });
    let req = rigid_request();
    group.bench_function("256-rigid", |b| {
        b.iter(|| head_impact::service::impact(black_box(&req)).expect("solves"))
    });
    group.finish();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let body = serde_json::to_vec(&root["cases"][0]["request"]).expect("JSON");
    let contract = Contract::new(Limits::default());
    c.bench_function("parse", |b| {
        b.iter(|| {
            ImpactRequest::from_json_slice(black_box(&body), &contract.validator).expect("valid")
        })
    });

    let response = head_impact::service::impact(&request(256)).expect("solves");
    c.bench_function("serialize/256", |b| {
        b.iter(|| black_box(&response).to_json().expect("serializes"))
    });
}

criterion_group!(benches, solve);
criterion_main!(benches);
