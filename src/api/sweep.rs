//! `POST /impact/sweep` (JSON), `POST /impact/sweep/svg` (every point's history in one plot)
//! and `POST /impact/sweep/csv` (the table of the points' figures): one scenario for many
//! values of one of its fields.
//!
//! Each point is the `base` request with the swept field set to the point's value, validated
//! and solved exactly as `POST /impact` would (through the same cache, so a repeated point is a
//! hit), in parallel on every free solver permit.

use super::cache_status::with_cache_status;
use super::documented::{NotAcceptable, PostErrors};
use super::extract::JsonBody;
use super::negotiate::{self, CSV, SVG};
use super::represent;
use super::state::AppState;
use crate::contract::many::SweepResponse;
use crate::contract::sweep::SweepRequest;
use crate::contract::Problem;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

/// Solves one scenario for many values of one of its fields.
///
/// A value the contract rejects fails only its own point, with the problem `POST /impact`
/// would answer (its `errors` name the field, e.g. `contact.gamma`). Faults of the sweep
/// itself, or of the base on any other field (an error every point shares), are a 422 for the
/// whole request. `Accept: image/svg+xml` answers as `POST /impact/sweep/svg` does, `Accept:
/// text/csv` as `POST /impact/sweep/csv`.
#[utoipa::path(
    post,
    path = "/impact/sweep",
    tag = "impact",
    operation_id = "impact_sweep",
    request_body(content = SweepRequest, content_type = "application/json",
        description = "A base /impact request, the swept field and its values (a list or a range)."),
    responses(
        (status = 200, description = "One entry per value, in order: `result` (the summary figures, and the history if asked) or `problem` (why that point has no answer).",
            body = SweepResponse, content_type = "application/json",
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("Cache-Status" = String, description = "`head-impact; hit; detail=memory` when every valid point was served from the cache (`detail=redis` when some came from the Redis shared by the replicas), `head-impact; fwd=miss` otherwise."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 422, description = "The sweep breaks rules of the contract, every violation in `errors` (`invalid-request`): `parameter` not a numeric field, neither or both of `values` and `range`, a non-number in `values`, more than limits.max_sweep_points points, an answer that would take more than limits.max_answer_bytes (16 KiB + 50 bytes a history sample a point; `values` or `range.points` and `base.output.samples`), `range` invalid, `history` not a boolean, unknown fields, or a fault of the base on another field than the swept one (`base.head.thickness`, ...).",
            body = Problem, content_type = "application/problem+json"),
        NotAcceptable,
        PostErrors,
    )
)]
pub async fn sweep(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<JsonBody, Problem>,
) -> Response {
    let response = match negotiate::choose(&headers, negotiate::SWEPT) {
        Ok(media) => answered(&state, body, media).await,
        Err(problem) => problem.into_response(),
    };
    negotiate::vary_on_accept(response)
}

/// The force history of every point of a sweep, one curve per value (the paper's Fig. 7
/// style).
///
/// The legend names the field and each value with its unit; points without an answer are
/// listed as such.
#[utoipa::path(
    post,
    path = "/impact/sweep/svg",
    tag = "impact",
    operation_id = "impact_sweep_svg",
    request_body(content = SweepRequest, content_type = "application/json",
        description = "A base /impact request, the swept field and its values (a list or a range)."),
    responses(
        (status = 200, description = "The SVG plot of every point's force history.",
            body = String, content_type = "image/svg+xml",
            example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>")),
        (status = 422, description = "As for POST /impact/sweep.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn sweep_svg(State(state): State<AppState>, body: Result<JsonBody, Problem>) -> Response {
    answered(&state, body, SVG).await
}

/// The figures of every point of a sweep as a CSV table.
///
/// One line per value, in order: the swept field's value (its column named by the field's
/// path), then the figure columns of `POST /impact/study` (peak force ... the AIS risks),
/// `warnings` and `problem` (empty, or why that point has no figures). A sweep's `history` is
/// not answered in the table.
#[utoipa::path(
    post,
    path = "/impact/sweep/csv",
    tag = "impact",
    operation_id = "impact_sweep_csv",
    request_body(content = SweepRequest, content_type = "application/json",
        description = "A base /impact request, the swept field and its values (a list or a range)."),
    responses(
        (status = 200, description = "The table of the points' figures (`text/csv; charset=utf-8; header=present`), the columns of POST /impact/study's answer after the swept field's.",
            body = String, content_type = "text/csv",
            example = json!("contact.gamma,peak_force,time_of_peak,...,warnings,problem\n0.6,10632.696509931726,1.0976193061460783e-6,...,shock_stage_only,\n")),
        (status = 422, description = "As for POST /impact/sweep.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn sweep_csv(State(state): State<AppState>, body: Result<JsonBody, Problem>) -> Response {
    answered(&state, body, CSV).await
}

async fn answered(
    state: &AppState,
    body: Result<JsonBody, Problem>,
    media: &'static str,
) -> Response {
    let answer = match body {
        Ok(JsonBody(bytes)) => {
            crate::engine::sweep::answer(state.engine(), bytes, represent::encoding_of(media)).await
        }
        Err(problem) => Err(problem),
    };
    match answer {
        Ok((answer, tier)) => with_cache_status(represent::answer_held(media, answer), tier),
        Err(problem) => problem.into_response(),
    }
}
