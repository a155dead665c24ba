//! `GET /health`, `GET /metrics`, `GET /openapi.json`, and the 404 of every other path.

use super::state::AppState;
use crate::contract::answer::Health;
use crate::contract::Problem;
use axum::extract::State;
use axum::http::{header, HeaderValue, Uri};
use axum::response::{IntoResponse, Response};

/// Liveness: answers while the process serves.
#[utoipa::path(
    get,
    path = "/health",
    tag = "operations",
    operation_id = "health",
    responses(
        (status = 200, description = "The service is up.", body = Health, content_type = "application/json"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn health(State(state): State<AppState>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        state.inner.health.clone(),
    )
        .into_response()
}

/// Prometheus metrics (text exposition format 0.0.4).
#[utoipa::path(
    get,
    path = "/metrics",
    tag = "operations",
    operation_id = "metrics",
    responses(
        (status = 200, description = "Request counts and latency histograms per route, method and status; cache hits, misses, entries and bytes; solver runs and time.",
            body = String, content_type = "text/plain; version=0.0.4"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn metrics(State(state): State<AppState>) -> Response {
    let gauges = state.engine().cache().gauges().await;
    let now = state.load_gauges();
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
        )],
        state.metrics().render(gauges, now),
    )
        .into_response()
}

/// This OpenAPI 3.1 document (the committed `openapi/openapi.json`).
#[utoipa::path(
    get,
    path = "/openapi.json",
    tag = "operations",
    operation_id = "openapi",
    responses(
        (status = 200, description = "The OpenAPI document.", body = Object, content_type = "application/json"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn openapi(State(state): State<AppState>) -> Response {
    // Made once by `router::app`, before the router serves anything.
    let Some(document) = state.inner.openapi.get() else {
        tracing::error!("the OpenAPI document was not made before serving");
        return Problem::internal().into_response();
    };
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        document.clone(),
    )
        .into_response()
}

/// 404 for every unknown path.
pub async fn not_found(uri: Uri) -> Problem {
    Problem::not_found(uri.path())
}
