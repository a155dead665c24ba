//! `POST /impact/uncertainty` (JSON) and `POST /impact/uncertainty/svg` (histograms of peak
//! force and HIC15): the distribution of the summary figures when fields of one scenario are
//! uncertain.
//!
//! The samples are drawn off the async workers ([`crate::service::uncertainty::draw`]), then
//! solved as the points of a sweep are: through the response cache of `POST /impact` (a
//! repeated request is all hits), in chunks on every free solver permit.

use super::cache_status::with_cache_status;
use super::documented::{NotAcceptable, PostErrors};
use super::extract::JsonBody;
use super::negotiate::{self, CSV, SVG};
use super::represent;
use super::state::AppState;
use crate::contract::uncertainty::{UncertaintyRequest, UncertaintyResponse};
use crate::contract::Problem;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

/// The statistics of the summary figures when fields of a scenario follow distributions.
///
/// `samples` points of a Latin hypercube over the varied fields (seeded: the same request
/// answers the same bytes), each the base with the drawn values, solved as `POST /impact`
/// would. A draw outside a field's range comes from the distribution truncated to the range
/// (counted in `truncated`); a draw that breaks a rule between fields is drawn again (counted
/// in `redrawn`). With `indices: "sobol"` the samples are a Saltelli design instead, and each
/// output gains Sobol' first-order and total indices. `Accept: image/svg+xml` answers as
/// `POST /impact/uncertainty/svg` does, `Accept: text/csv` as `POST /impact/uncertainty/csv`.
#[utoipa::path(
    post,
    path = "/impact/uncertainty",
    tag = "impact",
    operation_id = "impact_uncertainty",
    request_body(content = UncertaintyRequest, content_type = "application/json",
        description = "A base /impact request, the distributions of the varied fields, the number of samples and the seed."),
    responses(
        (status = 200, description = "Mean, standard deviation, standard error of the mean, percentiles 5, 25, 50, 75, 95 and the rank correlation with each varied field, of each summary figure and risk probability; the counts of solved, failed, truncated and redrawn samples.",
            body = UncertaintyResponse, content_type = "application/json",
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("Cache-Status" = String, description = "`head-impact; hit; detail=memory` when every valid sample was served from the cache (`detail=redis` when some came from Redis), `head-impact; fwd=miss` otherwise."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 422, description = "The request breaks rules of the contract, every violation in `errors` (`invalid-request`): a `vary` key not a numeric field, `vary` empty, a distribution's parameter out of range (`vary.contact.gamma.normal.sd`), a distribution with no probability within its field's range, `samples` beyond 2 to limits.max_uncertainty_samples, `seed` not an integer from 0 to 4294967295, unknown fields, or a fault of the base on a field it does not vary (`base.head.thickness`, ...).",
            body = Problem, content_type = "application/problem+json"),
        NotAcceptable,
        PostErrors,
    )
)]
pub async fn uncertainty(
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

/// Histograms of the peak force and the HIC15 of the samples (and with Sobol' indices, the
/// indices of HIC15 as bars).
#[utoipa::path(
    post,
    path = "/impact/uncertainty/svg",
    tag = "impact",
    operation_id = "impact_uncertainty_svg",
    request_body(content = UncertaintyRequest, content_type = "application/json",
        description = "A base /impact request, the distributions of the varied fields, the number of samples and the seed."),
    responses(
        (status = 200, description = "The SVG histograms of peak force and HIC15 over the solved samples; with `indices: \"sobol\"` also a bar chart of HIC15's first-order and total Sobol' indices for each varied field.",
            body = String, content_type = "image/svg+xml",
            example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>")),
        (status = 422, description = "As for POST /impact/uncertainty.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn uncertainty_svg(
    State(state): State<AppState>,
    body: Result<JsonBody, Problem>,
) -> Response {
    answered(&state, body, SVG).await
}

/// The samples as a table, one line each in the order drawn.
#[utoipa::path(
    post,
    path = "/impact/uncertainty/csv",
    tag = "impact",
    operation_id = "impact_uncertainty_csv",
    request_body(content = UncertaintyRequest, content_type = "application/json",
        description = "A base /impact request, the distributions of the varied fields, the number of samples and the seed."),
    responses(
        (status = 200, description = "The table of the samples (`text/csv; charset=utf-8; header=present`): the varied fields in their units, then the columns of POST /impact/study's answer, a line a sample in the order drawn; with `indices: \"sobol\"` each block of d + 2 lines is A, A with each varied field in turn taken from B, and B (the layout SALib's `sobol.analyze` reads).",
            body = String, content_type = "text/csv",
            example = json!("impactor.velocity,contact.gamma,peak_force,...,warnings,problem\n3.27,0.61,8812.4,...,,\n")),
        (status = 422, description = "As for POST /impact/uncertainty.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn uncertainty_csv(
    State(state): State<AppState>,
    body: Result<JsonBody, Problem>,
) -> Response {
    answered(&state, body, CSV).await
}

async fn answered(
    state: &AppState,
    body: Result<JsonBody, Problem>,
    media: &'static str,
) -> Response {
    let result = match body {
        Ok(JsonBody(bytes)) => {
            crate::engine::uncertainty::answer(state.engine(), bytes, represent::encoding_of(media))
                .await
        }
        Err(problem) => Err(problem),
    };
    match result {
        Ok((bytes, hit)) => with_cache_status(represent::answer_in(media, bytes), hit),
        Err(problem) => problem.into_response(),
    }
}
