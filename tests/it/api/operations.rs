//! Health, request ids, compression, CORS.

use crate::common::{case_body, spawn_app, spawn_app_with};
use serde_json::{json, Value};

#[tokio::test]
async fn health_answers_status_and_version() {
    let app = spawn_app().await;
    let response = app.get("/health").await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    let body: Value = response.json().await.unwrap();
    assert_eq!(
        body,
        json!({ "status": "ok", "version": env!("CARGO_PKG_VERSION") })
    );
}

#[tokio::test]
async fn request_ids_are_generated_and_propagated() {
    let app = spawn_app().await;
    let generated = app.get("/health").await;
    let id = generated.headers()["x-request-id"].to_str().unwrap();
    assert_eq!(id.len(), 36, "a UUID: {id}");
    let other = app.get("/health").await;
    assert_ne!(other.headers()["x-request-id"].to_str().unwrap(), id);
    let given = app
        .client
        .post(format!("{}/impact", app.address))
        .header("content-type", "application/json")
        .header("x-request-id", "pipeline-run-42")
        .body("{")
        .send()
        .await
        .unwrap();
    assert_eq!(given.headers()["x-request-id"], "pipeline-run-42");
}

#[tokio::test]
async fn answers_are_gzipped_only_when_asked() {
    let app = spawn_app().await;
    let plain = app.post_impact(case_body(0)).await;
    assert!(plain.headers().get("content-encoding").is_none());
    let plain = plain.bytes().await.unwrap();
    let zipped = app
        .client
        .post(format!("{}/impact", app.address))
        .header("content-type", "application/json")
        .header("accept-encoding", "gzip")
        .body(case_body(0))
        .send()
        .await
        .unwrap();
    assert_eq!(zipped.headers()["content-encoding"], "gzip");
    let zipped = zipped.bytes().await.unwrap();
    assert_eq!(&zipped[..2], &[0x1f, 0x8b], "gzip magic");
    assert!(zipped.len() < plain.len());
}

#[tokio::test]
async fn cors_is_off_by_default_and_configurable() {
    let app = spawn_app().await;
    let response = app
        .client
        .get(format!("{}/health", app.address))
        .header("origin", "https://app.example")
        .send()
        .await
        .unwrap();
    assert!(response
        .headers()
        .get("access-control-allow-origin")
        .is_none());

    let app = spawn_app_with(|s| s.cors.allowed_origins = vec!["https://app.example".into()]).await;
    let preflight = app
        .client
        .request(reqwest::Method::OPTIONS, format!("{}/impact", app.address))
        .header("origin", "https://app.example")
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "content-type")
        .send()
        .await
        .unwrap();
    assert!(preflight.status().is_success());
    assert_eq!(
        preflight.headers()["access-control-allow-origin"],
        "https://app.example"
    );
    let foreign = app
        .client
        .get(format!("{}/health", app.address))
        .header("origin", "https://evil.example")
        .send()
        .await
        .unwrap();
    assert!(foreign
        .headers()
        .get("access-control-allow-origin")
        .is_none());
}

/// Issue 30 row 11: an `x-request-id` is echoed and logged only if it is at most 128 bytes of
/// printable ASCII; any other is replaced by a fresh UUID (before, a 64 KB id came back whole).
#[tokio::test]
async fn unusable_request_ids_are_replaced_by_a_fresh_uuid() {
    let app = spawn_app().await;
    let answer_id = |value: axum::http::HeaderValue| {
        let request = app
            .client
            .get(format!("{}/health", app.address))
            .header("x-request-id", value);
        async move {
            let response = request.send().await.unwrap();
            assert_eq!(response.status(), 200);
            response.headers()["x-request-id"].as_bytes().to_vec()
        }
    };
    let is_uuid = |id: &[u8]| {
        id.len() == 36
            && id.iter().enumerate().all(|(i, &b)| {
                if matches!(i, 8 | 13 | 18 | 23) {
                    b == b'-'
                } else {
                    b.is_ascii_hexdigit()
                }
            })
    };
    let longest = "a".repeat(128);
    for kept in ["abc-123", longest.as_str(), "!~"] {
        let id = answer_id(kept.parse().unwrap()).await;
        assert_eq!(id, kept.as_bytes(), "a usable id is echoed");
    }
    let replaced = [
        "b".repeat(64 * 1024).into_bytes(),
        "c".repeat(129).into_bytes(),
        b"abc 123".to_vec(),
        b"abc\xff\xfe".to_vec(),
        b"tab\there".to_vec(),
    ];
    for sent in replaced {
        let id = answer_id(axum::http::HeaderValue::from_bytes(&sent).unwrap()).await;
        assert!(
            is_uuid(&id),
            "{:?}... answered with {:?}",
            String::from_utf8_lossy(&sent[..sent.len().min(16)]),
            String::from_utf8_lossy(&id[..id.len().min(64)])
        );
    }
}
