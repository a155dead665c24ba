//! POST /impact/batch over HTTP: order, per-item problems, byte equality with /impact, the
//! ndjson stream, the shared cache and the size limit.

use crate::common::{
    assert_problem, assert_problem_body, batch_inputs_json, case_body, cases, spawn_app,
    spawn_app_with,
};
use serde_json::{json, Value};

const HITS: &str = "head_impact_cache_hits_total";
const RUNS: &str = "head_impact_solver_runs_total";

/// Reference cases, a case with gamma 1.5, one with an unknown field, and the solver's own
/// variations: a mix of valid and invalid items.
fn mixed_items() -> Vec<Value> {
    let mut items: Vec<Value> = cases().iter().map(|c| c["request"].clone()).collect();
    let mut bad_gamma = items[0].clone();
    bad_gamma["contact"]["gamma"] = json!(1.5);
    items.insert(1, bad_gamma);
    let mut unknown = items[0].clone();
    unknown["colour"] = json!("red");
    items.push(unknown);
    items.push(json!("not an object"));
    let mut faster = items[0].clone();
    faster["impactor"]["velocity"] = json!(5.0);
    items.push(faster);
    items
}

#[tokio::test]
async fn items_come_back_in_order_each_with_its_result_or_problem() {
    let app = spawn_app().await;
    let items = mixed_items();
    let response = app
        .post_batch(Value::from(items.clone()).to_string(), None)
        .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    let answer: Vec<Value> = response.json().await.unwrap();
    assert_eq!(answer.len(), items.len());
    for (i, (item, request)) in answer.iter().zip(&items).enumerate() {
        assert_eq!(item["index"], i);
        let single = app.post_impact(request.to_string()).await;
        let status = single.status().as_u16();
        let single: Value = single.json().await.unwrap();
        if status == 200 {
            assert_eq!(item["result"], single, "item {i}");
            assert!(item.get("problem").is_none());
        } else {
            assert_problem_body(&item["problem"], status);
            assert_eq!(item["problem"], single, "item {i}");
            assert!(item.get("result").is_none());
        }
    }
    // The invalid items name their fields as /impact does.
    assert_eq!(answer[1]["problem"]["errors"][0]["field"], "contact.gamma");
    let unknown = &answer[items.len() - 3]["problem"]["errors"][0]["field"];
    assert_eq!(unknown, "colour");
    assert_eq!(
        answer[items.len() - 2]["problem"]["errors"][0]["field"],
        "request body"
    );
}

#[tokio::test]
async fn a_result_is_byte_for_byte_the_impact_answer() {
    let app = spawn_app().await;
    let body = format!("[{},{}]", case_body(1), case_body(2));
    let batch = app.post_batch(body, None).await.bytes().await.unwrap();
    // Fresh server: the /impact answers below are computed again, not cached by the batch.
    let fresh = spawn_app().await;
    let mut expected = Vec::from(&b"["[..]);
    for (i, case) in [1, 2].into_iter().enumerate() {
        let single = fresh.post_impact(case_body(case)).await;
        assert_eq!(single.headers()["cache-status"], "head-impact; fwd=miss");
        if i > 0 {
            expected.push(b',');
        }
        let inputs = batch_inputs_json(&case_body(case));
        expected.extend_from_slice(
            format!("{{\"index\":{i},\"inputs\":{inputs},\"result\":").as_bytes(),
        );
        expected.extend_from_slice(&single.bytes().await.unwrap());
        expected.push(b'}');
    }
    expected.push(b']');
    assert_eq!(
        String::from_utf8_lossy(&batch),
        String::from_utf8_lossy(&expected)
    );
}

#[tokio::test]
async fn the_ndjson_stream_yields_every_index_once() {
    let app = spawn_app().await;
    // Distinct scenarios, enough for several chunks on every worker.
    let items: Vec<Value> = (0..40)
        .map(|k| {
            let mut item = cases()[0]["request"].clone();
            item["impactor"]["velocity"] = json!(1.0 + 0.05 * k as f64);
            if k % 7 == 3 {
                item["contact"]["gamma"] = json!(-1);
            }
            item
        })
        .collect();
    let json_answer: Vec<Value> = app
        .post_batch(Value::from(items.clone()).to_string(), None)
        .await
        .json()
        .await
        .unwrap();
    let response = app
        .post_batch(
            Value::from(items.clone()).to_string(),
            Some("application/x-ndjson"),
        )
        .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/x-ndjson");
    let text = response.text().await.unwrap();
    assert!(text.ends_with('\n'));
    let mut seen = vec![0; items.len()];
    for line in text.lines() {
        let item: Value = serde_json::from_str(line).expect("each line is one JSON object");
        let index = item["index"].as_u64().unwrap() as usize;
        seen[index] += 1;
        assert_eq!(item, json_answer[index], "line of item {index}");
        assert_eq!(
            item.get("problem").is_some(),
            index % 7 == 3,
            "item {index}"
        );
    }
    assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
}

#[tokio::test]
async fn the_stream_is_chosen_by_accept_quality() {
    let app = spawn_app().await;
    let body = format!("[{}]", case_body(0));
    for (accept, media) in [
        (
            "application/json, application/x-ndjson;q=0.5",
            "application/json",
        ),
        (
            "application/x-ndjson, application/json;q=0.9",
            "application/x-ndjson",
        ),
        ("application/x-ndjson;q=0", "application/json"),
        ("*/*", "application/json"),
    ] {
        let response = app.post_batch(body.clone(), Some(accept)).await;
        assert_eq!(response.headers()["content-type"], media, "{accept}");
    }
}

#[tokio::test]
async fn the_batch_shares_the_impact_cache() {
    let app = spawn_app().await;
    // An /impact answer is a batch hit ...
    app.post_impact(case_body(0)).await;
    let body = format!("[{},{},{}]", case_body(0), case_body(1), case_body(1));
    let first = app.post_batch(body.clone(), None).await;
    assert_eq!(first.headers()["cache-status"], "head-impact; fwd=miss");
    assert_eq!(app.metric(HITS).await, 1.0);
    // ... a duplicate inside the batch is solved once ...
    assert_eq!(app.metric(RUNS).await, 2.0);
    // ... a repeated batch is all hits, with the same bytes ...
    let first = first.bytes().await.unwrap();
    let second = app.post_batch(body, None).await;
    assert_eq!(
        second.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(second.bytes().await.unwrap(), first);
    assert_eq!(app.metric(RUNS).await, 2.0);
    assert_eq!(app.metric(HITS).await, 4.0);
    // ... and a batch answer serves /impact.
    let single = app.post_impact(case_body(1)).await;
    assert_eq!(
        single.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
}

#[tokio::test]
async fn an_oversized_or_malformed_batch_is_a_problem_naming_the_body() {
    let app = spawn_app_with(|s| s.limits.max_batch = 3).await;
    let four = format!("[{0},{0},{0},{0}]", case_body(0));
    let problem = assert_problem(app.post_batch(four, None).await, 422).await;
    assert_eq!(problem["errors"][0]["field"], "request body");
    assert!(problem["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("at most 3"));
    let object = assert_problem(app.post_batch(case_body(0), None).await, 422).await;
    assert_eq!(object["errors"][0]["field"], "request body");
    assert_problem(app.post_batch("[", None).await, 400).await;
    // An empty batch is a valid, empty answer.
    let empty = app.post_batch("[]", None).await;
    assert_eq!(empty.status(), 200);
    assert_eq!(empty.text().await.unwrap(), "[]");

    let small = spawn_app_with(|s| s.server.body_limit_bytes = 1024).await;
    let big = format!("[{0},{0},{0},{0},{0}]", case_body(0));
    assert_problem(small.post_batch(big, None).await, 413).await;
    let plain = small
        .client
        .post(format!("{}/impact/batch", small.address))
        .header("content-type", "text/plain")
        .body("[]")
        .send()
        .await
        .unwrap();
    assert_problem(plain, 415).await;
}
