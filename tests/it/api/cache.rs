//! The response cache: canonical keys, Cache-Status, budget, TTL, in-flight de-duplication.

use crate::common::{case_body, edited_case, spawn_app, spawn_app_with};
use serde_json::json;
use std::time::Duration;

const RUNS: &str = "head_impact_solver_runs_total";

#[tokio::test]
async fn a_repeat_is_a_hit_with_the_same_bytes() {
    let app = spawn_app().await;
    let first = app.post_impact(case_body(0)).await;
    assert_eq!(first.status(), 200);
    assert_eq!(first.headers()["cache-status"], "head-impact; fwd=miss");
    let first = first.bytes().await.unwrap();
    let second = app.post_impact(case_body(0)).await;
    assert_eq!(
        second.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(second.bytes().await.unwrap(), first);
    assert_eq!(app.metric(RUNS).await, 1.0);
}

#[tokio::test]
async fn a_reordered_reformatted_body_is_the_same_key() {
    let app = spawn_app().await;
    let compact = app.post_impact(case_body(0)).await.bytes().await.unwrap();
    // Members in another order, other whitespace, and numbers spelt differently:
    // 1900 / 1.9e3, 0.0 / 0 / -0.0, 3.0 / 3e0, 6500000000.0 / 6.5e9.
    let reformatted = r#"
    {
      "contact": { "tau_eps": 1E-6, "gamma": 0.60, "e_inf": 5.69e9, "e0": 5025e6, "radius": 1.2e-2 },
      "impactor": { "velocity": 3e0, "poisson_ratio": 0.22, "youngs_modulus": 6.5e9,
                    "density": 1.9e3, "thickness": 0.0070, "radius": 0.08 },
      "head": { "velocity": -0.0, "poisson_ratio": 22e-2, "youngs_modulus": 6500000000,
                "density": 1900.0, "thickness": 7e-3, "radius": 8e-2 }
    }"#;
    let response = app.post_impact(reformatted).await;
    assert_eq!(response.status(), 200);
    assert_eq!(
        response.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(response.bytes().await.unwrap(), compact);
    // An explicit default output is the same parameter set too.
    let explicit = edited_case(|r| r["output"] = json!({ "samples": 256 }));
    let response = app.post_impact(explicit).await;
    assert_eq!(
        response.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(app.metric(RUNS).await, 1.0);
    assert_eq!(app.metric("head_impact_cache_hits_total").await, 2.0);
    assert_eq!(app.metric("head_impact_cache_misses_total").await, 1.0);
}

#[tokio::test]
async fn output_options_and_parameters_are_part_of_the_key() {
    let app = spawn_app().await;
    app.post_impact(case_body(0)).await;
    for body in [
        edited_case(|r| r["output"] = json!({ "samples": 64 })),
        edited_case(|r| r["output"] = json!({ "times": [1e-7] })),
        edited_case(|r| r["impactor"]["velocity"] = json!(3.000001)),
    ] {
        let response = app.post_impact(body).await;
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["cache-status"], "head-impact; fwd=miss");
    }
    assert_eq!(app.metric(RUNS).await, 4.0);
    assert_eq!(app.metric("head_impact_cache_entries").await, 4.0);
}

#[tokio::test]
async fn concurrent_identical_requests_compute_once() {
    let app = spawn_app().await;
    let body = case_body(1);
    let url = format!("{}/impact", app.address);
    let handles: Vec<_> = (0..24)
        .map(|_| {
            let request = app
                .client
                .post(&url)
                .header("content-type", "application/json")
                .body(body.clone());
            tokio::spawn(async move {
                let response = request.send().await.unwrap();
                assert_eq!(response.status(), 200);
                response.bytes().await.unwrap()
            })
        })
        .collect();
    let mut bodies = Vec::new();
    for handle in handles {
        bodies.push(handle.await.unwrap());
    }
    assert!(bodies.windows(2).all(|w| w[0] == w[1]));
    assert_eq!(
        app.metric(RUNS).await,
        1.0,
        "24 identical requests, one solve"
    );
    let hits = app.metric("head_impact_cache_hits_total").await;
    let misses = app.metric("head_impact_cache_misses_total").await;
    assert_eq!(hits + misses, 24.0);
}

#[tokio::test]
async fn the_memory_budget_bounds_the_cache() {
    // One answer is about 11 kB: a 4 kB budget holds none of them.
    let app = spawn_app_with(|s| s.cache.max_bytes = 4096).await;
    app.post_impact(case_body(0)).await;
    assert_eq!(app.metric("head_impact_cache_entries").await, 0.0);
    let again = app.post_impact(case_body(0)).await;
    assert_eq!(again.headers()["cache-status"], "head-impact; fwd=miss");
    assert_eq!(app.metric(RUNS).await, 2.0);
    assert!(app.metric("head_impact_cache_weighted_bytes").await <= 4096.0);
}

#[tokio::test]
async fn entries_expire_after_the_ttl() {
    let app = spawn_app_with(|s| s.cache.ttl_seconds = 1).await;
    app.post_impact(case_body(2)).await;
    let soon = app.post_impact(case_body(2)).await;
    assert_eq!(
        soon.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    tokio::time::sleep(Duration::from_millis(1300)).await;
    let later = app.post_impact(case_body(2)).await;
    assert_eq!(later.headers()["cache-status"], "head-impact; fwd=miss");
    assert_eq!(app.metric(RUNS).await, 2.0);
}

#[tokio::test]
async fn every_impact_answer_carries_cache_status() {
    let app = spawn_app().await;
    for body in [case_body(0), "{".to_owned(), "{}".to_owned(), case_body(0)] {
        let response = app.post_impact(body).await;
        let value = response.headers()["cache-status"]
            .to_str()
            .unwrap()
            .to_owned();
        assert!(
            value == "head-impact; hit; detail=memory" || value == "head-impact; fwd=miss",
            "{value}"
        );
    }
}

/// Issue 30 row 12: `output.times` entries of -0.0 and 0.0 are one time and one cache entry, so
/// -0.0 is read as 0.0: whichever a client sends first, no answer shows -0 (before, the
/// second client got the first one's sign in `history.time` and the CSV).
#[tokio::test]
async fn minus_zero_in_output_times_is_read_as_zero_whichever_comes_first() {
    let times = |zero: f64| edited_case(|r| r["output"] = json!({"times": [zero, 1e-6]}));
    assert!(times(-0.0).contains("-0.0"), "the request carries -0.0");
    for order in [[-0.0, 0.0], [0.0, -0.0]] {
        let app = spawn_app().await;
        let mut answers = Vec::new();
        for zero in order {
            let json = app.post_impact(times(zero)).await;
            assert_eq!(json.status(), 200);
            let json: serde_json::Value = json.json().await.unwrap();
            let first = json["history"]["time"][0].as_f64().unwrap();
            assert!(
                first == 0.0 && first.is_sign_positive(),
                "{order:?}: {first}"
            );
            answers.push(json["history"]["time"].to_string());
            let csv = app
                .post_json("/impact/csv", times(zero))
                .await
                .text()
                .await
                .unwrap();
            let first_row = csv.lines().nth(1).unwrap();
            assert!(!first_row.starts_with('-'), "{order:?}: {first_row}");
            answers.push(csv);
        }
        assert_eq!(answers[0], answers[2], "{order:?}");
        assert_eq!(answers[1], answers[3], "{order:?}");
    }
}
