//! `fit`: the whole computation behind `POST /fit` without HTTP
//! ([`head_impact::service::fit::fit_body`]: parse and validate, Levenberg-Marquardt with the
//! exact Jacobian, the covariance and the fitted scenario's /impact answer) for the first
//! reference case: a four-parameter fit (e0, e_inf, gamma, tau_eps) to 256 samples of its own
//! pulse with 1 % noise, from a start off by a factor 2 (gamma by 0.2).
//!
//! `cargo bench --bench fit`

use criterion::{criterion_group, criterion_main, Criterion};
use head_impact::contract::{Contract, Limits};
use serde_json::{json, Value};

fn body(contract: &Contract) -> Vec<u8> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/impact_cases.json"
    ))
    .expect("reference file");
    let root: Value = serde_json::from_str(&text).expect("JSON");
    let mut scenario = root["cases"][0]["request"].clone();
    scenario.as_object_mut().expect("object").remove("output");
    let first: Value = serde_json::from_slice(
        &head_impact::service::impact::solve_body(scenario.to_string().as_bytes(), contract)
            .expect("solves"),
    )
    .expect("JSON");
    let end = first["contact_duration"]
        .as_f64()
        .expect("the contact ends");
    let peak = first["peak_force"].as_f64().expect("peak");
    let time: Vec<f64> = (0..256).map(|k| 1.2 * end * k as f64 / 255.0).collect();
    let mut request = scenario.clone();
    request["output"] = json!({ "times": time });
    let answer: Value = serde_json::from_slice(
        &head_impact::service::impact::solve_body(request.to_string().as_bytes(), contract)
            .expect("solves"),
    )
    .expect("JSON");
    // Deterministic noise of 1 % of the peak (a fixed sequence, roughly normal).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let force: Vec<f64> = answer["history"]["force"]
        .as_array()
        .expect("history")
        .iter()
        .map(|f| {
            let noise: f64 = (0..12).map(|_| unit()).sum::<f64>() - 6.0;
            f.as_f64().expect("number") + 0.01 * peak * noise
        })
        .collect();
    let mut fit = scenario;
    let c = &mut fit["contact"];
    let get = |c: &Value, name: &str| c[name].as_f64().expect("number");
    let gamma = get(c, "gamma");
    c["e0"] = json!(get(c, "e0") / 2.0);
    c["e_inf"] = json!(get(c, "e_inf") * 2.0);
    c["tau_eps"] = json!(get(c, "tau_eps") * 2.0);
    c["gamma"] = json!(if gamma > 0.7 {
        gamma - 0.2
    } else {
        gamma + 0.2
    });
    fit["fit"] = json!(["e0", "e_inf", "gamma", "tau_eps"]);
    fit["measured"] = json!({"time": time, "force": force, "sigma": 0.01 * peak});
    serde_json::to_vec(&fit).expect("serializes")
}

fn fit(c: &mut Criterion) {
    let contract = Contract::new(Limits::default());
    let body = body(&contract);
    let answer = head_impact::service::fit::fit_body(&body, &contract).expect("fits");
    let answer: Value = serde_json::from_slice(&answer).expect("JSON");
    assert_eq!(answer["converged"], true, "the benchmarked fit converges");
    c.bench_function("fit/4-parameters-256-samples", |b| {
        b.iter(|| head_impact::service::fit::fit_body(&body, &contract).expect("fits"))
    });
}

criterion_group!(benches, fit);
criterion_main!(benches);
