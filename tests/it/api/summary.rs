//! Summary answers (`"history": false`): the figures, derived quantities, poles, severity and
//! sensitivities of the full answer, without the history, under a cache key of their own, on
//! every route that answers /impact requests.

use crate::common::{assert_problem, case_body, error_fields, spawn_app};
use serde_json::{json, Value};

fn rigid() -> Value {
    json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 400000.0, "e_inf": 800000.0, "gamma": 0.5,
            "tau_eps": 0.001}})
}

fn without_history(mut answer: Value) -> Value {
    answer.as_object_mut().unwrap().remove("history");
    answer
}

#[tokio::test]
async fn a_summary_is_the_full_answer_without_its_history() {
    let app = spawn_app().await;
    let shells: Value = serde_json::from_str(&case_body(1)).unwrap();
    let mut with_sensitivities = rigid();
    with_sensitivities["sensitivities"] = json!(true);
    for request in [shells, rigid(), with_sensitivities] {
        let full: Value = app
            .post_impact(request.to_string())
            .await
            .json()
            .await
            .unwrap();
        assert!(full["history"].is_object());
        let mut summary_request = request.clone();
        summary_request["history"] = json!(false);
        let response = app.post_impact(summary_request.to_string()).await;
        assert_eq!(response.status(), 200);
        // Its own cache entry: not the full answer's.
        assert!(response.headers()["cache-status"]
            .to_str()
            .unwrap()
            .contains("miss"));
        let summary: Value = response.json().await.unwrap();
        assert!(summary.get("history").is_none(), "{summary}");
        assert_eq!(summary, without_history(full), "{request}");
        let again = app.post_impact(summary_request.to_string()).await;
        assert!(again.headers()["cache-status"]
            .to_str()
            .unwrap()
            .contains("hit"));
        // "history": true is the default, the same key as the full answer's.
        let mut explicit = request.clone();
        explicit["history"] = json!(true);
        let response = app.post_impact(explicit.to_string()).await;
        assert!(response.headers()["cache-status"]
            .to_str()
            .unwrap()
            .contains("hit"));
    }
}

#[tokio::test]
async fn a_summary_has_no_output_times_and_no_plot() {
    let app = spawn_app().await;
    let mut request = rigid();
    request["history"] = json!(false);
    request["output"] = json!({"samples": 64});
    let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
    assert_eq!(error_fields(&problem), ["output"]);
    request.as_object_mut().unwrap().remove("output");
    for path in ["/impact/svg", "/impact/csv"] {
        let problem = assert_problem(app.post_json(path, request.to_string()).await, 422).await;
        assert_eq!(error_fields(&problem), ["history"], "{path}");
    }
}

#[tokio::test]
async fn batches_and_sweeps_honour_it() {
    let app = spawn_app().await;
    let mut summary = rigid();
    summary["history"] = json!(false);
    let body = json!([summary, rigid()]).to_string();
    let answer: Value = app.post_batch(body, None).await.json().await.unwrap();
    assert!(answer[0]["result"].get("history").is_none());
    assert!(answer[1]["result"]["history"].is_object());
    // A sweep that answers histories gets them whatever its base says.
    let sweep = json!({"base": summary, "parameter": "head.mass", "values": [4.0, 5.0],
        "history": true});
    let answer: Value = app.post_sweep(&sweep).await.json().await.unwrap();
    for point in answer["points"].as_array().unwrap() {
        assert!(point["result"]["history"]["force"].is_array(), "{point}");
    }
}
