//! `POST /root-locus` (JSON) and `POST /root-locus/svg` (the poles in the complex plane).

use super::documented::{NotAcceptable, PostErrors};
use super::extract::JsonBody;
use super::negotiate::{self, SVG};
use super::represent;
use super::state::AppState;
use crate::contract::locus::{LocusRequest, LocusResponse};
use crate::contract::Problem;
use crate::contract::Request;
use crate::engine::permits::encoded_on_solver_pool;
use crate::service::cancel::Cancel;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use bytes::Bytes;

/// The poles of F_bar along a sweep of tau_eps or zeta.
///
/// `Accept: image/svg+xml` answers as `POST /root-locus/svg` does.
#[utoipa::path(
    post,
    path = "/root-locus",
    tag = "impact",
    operation_id = "root_locus",
    request_body(content = LocusRequest, content_type = "application/json",
        description = "Either a scenario (head, impactor, contact; its tau_eps may be left out) with a tau_eps range (s), or the dimensionless equal-body form (b_star, xi, gamma) with a zeta range; both log-spaced."),
    responses(
        (status = 200, description = "The poles at each value, their branches and the aperiodic intervals.",
            body = LocusResponse, content_type = "application/json",
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 422, description = "A rule is violated (`invalid-request`, every field listed), or the poles cannot be located at some value (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        NotAcceptable,
        PostErrors,
    )
)]
pub async fn root_locus(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<JsonBody, Problem>,
) -> Response {
    let response = match negotiate::choose(&headers, negotiate::PLOTTED) {
        Ok(media) => answered(&state, body, media).await,
        Err(problem) => problem.into_response(),
    };
    negotiate::vary_on_accept(response)
}

/// The root locus in the complex plane (the paper's Figs. 5-6 style).
///
/// One line per branch, its start and end marked, poles at values inside an aperiodic
/// interval marked and every interval named in the legend.
#[utoipa::path(
    post,
    path = "/root-locus/svg",
    tag = "impact",
    operation_id = "root_locus_svg",
    request_body(content = LocusRequest, content_type = "application/json",
        description = "As for POST /root-locus."),
    responses(
        (status = 200, description = "The SVG plot of the locus.",
            body = String, content_type = "image/svg+xml",
            example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>")),
        (status = 422, description = "As for POST /root-locus.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn root_locus_svg(
    State(state): State<AppState>,
    body: Result<JsonBody, Problem>,
) -> Response {
    answered(&state, body, SVG).await
}

async fn answered(
    state: &AppState,
    body: Result<JsonBody, Problem>,
    media: &'static str,
) -> Response {
    represent::answer_or_problem(media, answer(state, body, media).await)
}

/// Parses the body, then does the work (and draws the plot for SVG) on the blocking pool
/// under the solver concurrency limit.
async fn answer(
    state: &AppState,
    body: Result<JsonBody, Problem>,
    media: &'static str,
) -> Result<Bytes, Problem> {
    let JsonBody(bytes) = body?;
    let request = LocusRequest::from_json_slice(&bytes, &state.contract().validator)?;
    encoded_on_solver_pool(state.engine(), "root-locus", Cancel::new(), move |cancel| {
        let locus: LocusResponse =
            crate::service::locus::root_locus(&request, cancel).map_err(Problem::from)?;
        if media == SVG {
            return crate::engine::render::locus_svg(&locus);
        }
        serde_json::to_vec(&locus).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, "cannot serialize the locus");
            Problem::internal()
        })
    })
    .await
}
