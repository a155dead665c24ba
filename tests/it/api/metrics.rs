//! /metrics counts what happened.

use crate::common::{case_body, metric_in, spawn_app};

#[tokio::test]
async fn requests_cache_and_solver_are_counted() {
    let app = spawn_app().await;
    for _ in 0..3 {
        assert_eq!(app.post_impact(case_body(0)).await.status(), 200);
    }
    assert_eq!(app.post_impact("{}").await.status(), 422);
    assert_eq!(app.get("/health").await.status(), 200);
    assert_eq!(app.get("/no/such/path").await.status(), 404);

    let response = app.get("/metrics").await;
    assert_eq!(response.status(), 200);
    assert!(response.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/plain; version=0.0.4"));
    let text = response.text().await.unwrap();
    let m = |series: &str| metric_in(&text, series);
    let ok = r#"route="/impact",method="POST",status="200""#;
    assert_eq!(m(&format!("head_impact_http_requests_total{{{ok}}}")), 3.0);
    assert_eq!(
        m(&format!(
            "head_impact_http_request_duration_seconds_count{{{ok}}}"
        )),
        3.0
    );
    assert_eq!(
        m(&format!(
            r#"head_impact_http_request_duration_seconds_bucket{{{ok},le="+Inf"}}"#
        )),
        3.0
    );
    assert!(
        m(&format!(
            "head_impact_http_request_duration_seconds_sum{{{ok}}}"
        )) > 0.0
    );
    assert_eq!(
        m(r#"head_impact_http_requests_total{route="/impact",method="POST",status="422"}"#),
        1.0
    );
    assert_eq!(
        m(r#"head_impact_http_requests_total{route="/health",method="GET",status="200"}"#),
        1.0
    );
    assert_eq!(
        m(r#"head_impact_http_requests_total{route="unmatched",method="GET",status="404"}"#),
        1.0
    );
    assert_eq!(m("head_impact_cache_hits_total"), 2.0);
    assert_eq!(m("head_impact_cache_misses_total"), 1.0);
    assert_eq!(m("head_impact_cache_entries"), 1.0);
    assert!(m("head_impact_cache_weighted_bytes") > 10_000.0);
    assert_eq!(m("head_impact_solver_runs_total"), 1.0);
    assert_eq!(m("head_impact_solver_duration_seconds_count"), 1.0);
    assert!(m("head_impact_solver_duration_seconds_sum") > 0.0);
    // Every line is a comment or `series value`.
    for line in text.lines() {
        assert!(
            line.starts_with('#')
                || line
                    .rsplit_once(' ')
                    .is_some_and(|(_, v)| v.parse::<f64>().is_ok()),
            "{line}"
        );
    }
}

/// Issue 30 row 8: before, every method a client made up was a label value of its own: 500
/// made-up methods added 11,500 series, and 30 KB methods made /metrics gigabytes long.
#[tokio::test]
async fn made_up_methods_are_counted_under_one_other_label() {
    let app = spawn_app().await;
    // /metrics's own series exist before the baseline is taken.
    app.get("/metrics").await;
    let before = app.get("/metrics").await.text().await.unwrap().len();
    let long = "Q".repeat(30 * 1024);
    let methods: Vec<String> = (0..50)
        .map(|i| format!("MADEUP{i}"))
        .chain([long.clone()])
        .collect();
    for method in &methods {
        let method = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        let response = app
            .client
            .request(method, format!("{}/health", app.address))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), 405);
    }
    let text = app.get("/metrics").await.text().await.unwrap();
    assert!(!text.contains("MADEUP"), "a made-up method is a label");
    assert!(!text.contains(&long[..64]), "the 30 KB method is a label");
    assert!(
        text.len() < before + 8 * 1024,
        "/metrics grew from {before} to {} bytes",
        text.len()
    );
    assert_eq!(
        metric_in(
            &text,
            r#"head_impact_http_requests_total{route="/health",method="other",status="405"}"#
        ),
        methods.len() as f64
    );
}
