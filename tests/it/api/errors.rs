//! Every error answer is an RFC 9457 problem with the right status; none is a 5xx.

use crate::common::{
    assert_problem, assert_problem_body, case_body, edited_case, error_fields, read_response,
    spawn_app, spawn_app_with,
};
use head_impact::math::Rng;
use serde_json::{json, Value};
use std::time::Duration;

#[tokio::test]
async fn malformed_json_is_400() {
    let app = spawn_app().await;
    for body in [
        "{",
        "",
        "nul",
        "[1,",
        "{\"head\": }",
        "{} trailing",
        "\u{feff}{}",
    ] {
        let response = app.post_impact(body).await;
        let problem = assert_problem(response, 400).await;
        assert_eq!(
            problem["type"], "urn:head-impact:problem:malformed-json",
            "{body:?}"
        );
    }
}

#[tokio::test]
async fn missing_or_wrong_content_type_is_415() {
    let app = spawn_app().await;
    let url = format!("{}/impact", app.address);
    let none = app
        .client
        .post(&url)
        .body(case_body(0))
        .send()
        .await
        .unwrap();
    assert_problem(none, 415).await;
    for content_type in [
        "text/plain",
        "application/x-www-form-urlencoded",
        "application/jsonx",
    ] {
        let response = app
            .client
            .post(&url)
            .header("content-type", content_type)
            .body(case_body(0))
            .send()
            .await
            .unwrap();
        let problem = assert_problem(response, 415).await;
        assert_eq!(
            problem["type"],
            "urn:head-impact:problem:unsupported-media-type"
        );
    }
}

#[tokio::test]
async fn every_violated_rule_is_listed_in_one_422() {
    let app = spawn_app().await;
    let body = edited_case(|r| {
        r["head"]["thickness"] = json!(0.09); // >= radius 0.08
        r["contact"]["gamma"] = json!(1.5);
        r["impactor"]["colour"] = json!("red"); // unknown field
        r["extra"] = json!(true); // unknown top-level field
        r["output"] = json!({ "samples": 1 });
    });
    let problem = assert_problem(app.post_impact(body).await, 422).await;
    assert_eq!(problem["type"], "urn:head-impact:problem:invalid-request");
    for e in problem["errors"].as_array().unwrap() {
        assert!(e["message"].as_str().is_some_and(|m| !m.is_empty()));
    }
    let fields = error_fields(&problem);
    for field in [
        "head.thickness",
        "contact.gamma",
        "impactor.colour",
        "extra",
        "output.samples",
    ] {
        assert!(fields.contains(&field), "{field} missing from {fields:?}");
    }
}

#[tokio::test]
async fn valid_json_of_the_wrong_shape_is_422() {
    let app = spawn_app().await;
    for body in ["[]", "1", "null", "{}", "\"head\"", "{\"head\": []}"] {
        assert_problem(app.post_impact(body).await, 422).await;
    }
}

#[tokio::test]
async fn body_over_the_limit_is_413() {
    let app = spawn_app_with(|s| s.server.body_limit_bytes = 1024).await;
    // Valid JSON, padded past the limit with whitespace: the size alone decides.
    let body = format!("{}{}", case_body(0), " ".repeat(2048));
    let problem = assert_problem(app.post_impact(body).await, 413).await;
    assert_eq!(problem["type"], "urn:head-impact:problem:payload-too-large");
    // Below the limit the same request is fine.
    assert_eq!(app.post_impact(case_body(0)).await.status(), 200);

    // A chunked body declares no length: the limit applies while reading.
    let chunk = " ".repeat(1500);
    let head = "POST /impact HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n\
                transfer-encoding: chunked\r\nconnection: close\r\n\r\n";
    let body = format!("{:x}\r\n{chunk}\r\n0\r\n\r\n", chunk.len());
    let mut stream = app.raw(head, body.as_bytes()).await;
    let (status, head, body) = read_response(&mut stream).await;
    assert_eq!(status, 413);
    assert!(head.contains("content-type: application/problem+json"));
    assert_problem_body(&serde_json::from_slice(&body).unwrap(), 413);
}

#[tokio::test]
async fn unknown_route_is_404_and_wrong_method_is_405() {
    let app = spawn_app().await;
    for path in ["/nope", "/impact/x", "/docs/no-such-file.css"] {
        let problem = assert_problem(app.get(path).await, 404).await;
        assert_eq!(
            problem["type"], "urn:head-impact:problem:not-found",
            "{path}"
        );
    }
    let response = app.get("/impact").await;
    assert_eq!(response.headers()["allow"], "POST");
    assert_eq!(response.headers()["cache-status"], "head-impact; fwd=miss");
    let problem = assert_problem(response, 405).await;
    assert_eq!(
        problem["type"],
        "urn:head-impact:problem:method-not-allowed"
    );
    let response = app
        .client
        .post(format!("{}/health", app.address))
        .send()
        .await
        .unwrap();
    assert_problem(response, 405).await;
    let response = app
        .client
        .delete(format!("{}/impact", app.address))
        .send()
        .await
        .unwrap();
    assert_problem(response, 405).await;
}

/// A request whose body never arrives holds its slot until the request timeout.
const STALLED_HEAD: &str = "POST /impact HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n\
                            content-length: 100000\r\nconnection: close\r\n\r\n";

#[tokio::test]
async fn too_many_requests_in_flight_is_503_with_retry_after() {
    let app = spawn_app_with(|s| {
        s.server.max_in_flight = 1;
        s.server.request_timeout_ms = 2000;
    })
    .await;
    let mut stalled = app.raw(STALLED_HEAD, b"{").await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    let response = app.post_impact(case_body(0)).await;
    assert_eq!(response.headers()["retry-after"], "1");
    assert_eq!(response.headers()["cache-status"], "head-impact; fwd=miss");
    let problem = assert_problem(response, 503).await;
    assert_eq!(problem["type"], "urn:head-impact:problem:overloaded");
    // The stalled request times out (408) and frees its slot.
    let (status, _, _) = read_response(&mut stalled).await;
    assert_eq!(status, 408);
    assert_eq!(app.post_impact(case_body(0)).await.status(), 200);
    assert_eq!(app.metric("head_impact_overloaded_total").await, 1.0);
    // Liveness is not shed.
    assert_eq!(app.get("/health").await.status(), 200);
}

#[tokio::test]
async fn a_request_over_the_timeout_is_408() {
    let app = spawn_app_with(|s| s.server.request_timeout_ms = 300).await;
    let started = std::time::Instant::now();
    let mut stalled = app.raw(STALLED_HEAD, b"{\"head\":").await;
    let (status, head, body) = read_response(&mut stalled).await;
    assert_eq!(status, 408);
    assert!(started.elapsed() >= Duration::from_millis(300));
    assert!(head.contains("content-type: application/problem+json"));
    assert!(head.contains("cache-status: head-impact; fwd=miss"));
    let problem: Value = serde_json::from_slice(&body).unwrap();
    assert_problem_body(&problem, 408);
    assert_eq!(problem["type"], "urn:head-impact:problem:timeout");
    assert_eq!(app.metric("head_impact_timeouts_total").await, 1.0);
}

#[tokio::test]
async fn mangled_bodies_never_yield_a_5xx() {
    let app = spawn_app().await;
    let original = case_body(0).into_bytes();
    let noise = b"{}[],:\"0123456789.eE+-nul\\ \x00\xff";
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    for round in 0..300 {
        let mut body = original.clone();
        for _ in 0..=rng.below(4) {
            match rng.below(3) {
                0 => body.truncate(rng.below(body.len() + 1)),
                1 if !body.is_empty() => {
                    let i = rng.below(body.len());
                    body[i] = noise[rng.below(noise.len())];
                }
                _ => {
                    let i = rng.below(body.len() + 1);
                    body.insert(i, noise[rng.below(noise.len())]);
                }
            }
        }
        let response = app
            .client
            .post(format!("{}/impact", app.address))
            .header("content-type", "application/json")
            .body(body.clone())
            .send()
            .await
            .unwrap();
        let status = response.status().as_u16();
        assert!(
            matches!(status, 200 | 400 | 422),
            "round {round}: {status} for {:?}",
            String::from_utf8_lossy(&body)
        );
        if status != 200 {
            assert_problem(response, status).await;
        }
    }
    assert_eq!(app.get("/health").await.status(), 200);
}
