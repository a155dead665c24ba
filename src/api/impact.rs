//! `POST /impact` (JSON), `POST /impact/svg` (the plot) and `POST /impact/csv` (the history):
//! one computation, three representations. The answer is cached on the validated parameter
//! set (numbers compared by value, field order and formatting irrelevant); the plot and the
//! CSV are drawn from the cached typed answer, so four formats of one request cost one solve.

use super::cache_status::with_cache_status;
use super::documented::{NotAcceptable, PostErrors};
use super::extract::JsonBody;
use super::negotiate::{self, vary_on_accept, CSV, JSON, SVG};
use super::represent;
use super::state::AppState;
use crate::contract::answer::ImpactResponse;
use crate::contract::{ImpactRequest, Problem};
use crate::engine::{Answer, Tier};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

/// Computes the contact force of one impact.
///
/// The answer is cached on the validated parameter set; `Cache-Status` says whether this
/// answer came from the cache, and from which tier (this replica's memory, or the Redis
/// shared by the replicas when the service has one). `Accept: image/svg+xml` or `text/csv` here answers as
/// `POST /impact/svg` or `POST /impact/csv` do (q-values honoured; JSON when absent, `*/*` or
/// tied); this document lists JSON only, so that generated clients get one type.
#[utoipa::path(
    post,
    path = "/impact",
    tag = "impact",
    operation_id = "impact",
    request_body(
        content = ImpactRequest,
        content_type = "application/json",
        description = "The impact scenario and output options (SI units)."
    ),
    responses(
        (status = 200, description = "The contact force history and its summary figures.",
            body = ImpactResponse, content_type = "application/json",
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("Cache-Status" = String, description = "RFC 9211: `head-impact; hit; detail=memory` (served from this replica's memory), `head-impact; hit; detail=redis` (from the Redis shared by the replicas, cache.redis_url) or `head-impact; fwd=miss` (computed for this request)."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 422, description = "The JSON breaks rules of the contract, every violation listed in `errors` (`invalid-request`, unknown fields and repeated names included); or the solver cannot give a trustworthy answer for these parameters (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        NotAcceptable,
        PostErrors,
    )
)]
pub async fn impact(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<JsonBody, Problem>,
) -> Response {
    match negotiate::choose(&headers, negotiate::IMPACT) {
        Ok(media) => vary_on_accept(represented(&state, body, media).await),
        Err(problem) => vary_on_accept(with_cache_status(problem.into_response(), Tier::Miss)),
    }
}

/// The plot of the contact force history of one impact.
///
/// The same computation (and cache entry) as `POST /impact`: time in ns/us/ms/s and force in
/// N/kN/MN by magnitude, the peak and the contact end marked.
#[utoipa::path(
    post,
    path = "/impact/svg",
    tag = "impact",
    operation_id = "impact_svg",
    request_body(content = ImpactRequest, content_type = "application/json",
        description = "The impact scenario and output options (SI units)."),
    responses(
        (status = 200, description = "The SVG plot of the force history.",
            body = String, content_type = "image/svg+xml",
            example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>")),
        (status = 422, description = "As for POST /impact (`invalid-request`, `solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn impact_svg(
    State(state): State<AppState>,
    body: Result<JsonBody, Problem>,
) -> Response {
    represented(&state, body, SVG).await
}

/// The contact force history of one impact as CSV.
///
/// The same computation (and cache entry) as `POST /impact`: `time,force` lines (s, N, the
/// JSON's numbers; RFC 4180: header line, CRLF line ends).
#[utoipa::path(
    post,
    path = "/impact/csv",
    tag = "impact",
    operation_id = "impact_csv",
    request_body(content = ImpactRequest, content_type = "application/json",
        description = "The impact scenario and output options (SI units)."),
    responses(
        (status = 200, description = "The force history as CSV.",
            body = String, content_type = "text/csv",
            example = json!("time,force\r\n0.0,0.0\r\n5.85353020518062e-7,8099.151928216747\r\n")),
        (status = 422, description = "As for POST /impact (`invalid-request`, `solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn impact_csv(
    State(state): State<AppState>,
    body: Result<JsonBody, Problem>,
) -> Response {
    represented(&state, body, CSV).await
}

/// The answer in `media`, with its `Cache-Status`.
async fn represented(
    state: &AppState,
    body: Result<JsonBody, Problem>,
    media: &'static str,
) -> Response {
    let answer = match body {
        Ok(JsonBody(bytes)) => crate::engine::impact::answer(state.engine(), bytes).await,
        Err(problem) => Err(problem),
    };
    let (response, tier) = match answer {
        Ok((Answer::Solved(solved), tier)) => {
            let rendered = if media == JSON {
                Ok(solved.body.clone())
            } else {
                crate::engine::render::impact(represent::encoding_of(media), solved).await
            };
            (
                match rendered {
                    Ok(bytes) => represent::answer_in(media, bytes),
                    Err(problem) => problem.into_response(),
                },
                tier,
            )
        }
        Ok((Answer::Refused(detail), tier)) => (
            Problem::solver_refused(detail.as_ref()).into_response(),
            tier,
        ),
        Err(problem) => (problem.into_response(), Tier::Miss),
    };
    with_cache_status(response, tier)
}
