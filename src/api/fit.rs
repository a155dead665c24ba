//! `POST /fit`: the contact law identified from a measured force pulse (see
//! [`crate::service::fit`]).

use super::documented::PostErrors;
use super::extract::JsonBody;
use super::negotiate::JSON;
use super::represent::answer_or_problem;
use super::state::{AppState, Started};
use crate::contract::fit::{FitRequest, FitResponse};
use crate::contract::Problem;
use crate::engine::permits::on_solver_pool;
use crate::service::cancel::Cancel;
use axum::extract::State;
use axum::response::Response;
use axum::Extension;
use std::time::Instant;

/// The share of `server.request_timeout_ms`, from the request's arrival, after which a fit's
/// search (and its profile intervals) stops and answers its best point: the rest is left for
/// the fitted answer, its serialization and its sending, so that a slow fit answers 200
/// rather than 408.
const TIME_SHARE: f64 = 0.8;

/// Fits contact fields of a scenario to a measured force pulse.
#[utoipa::path(
    post,
    path = "/fit",
    tag = "impact",
    operation_id = "fit",
    request_body(content = FitRequest, content_type = "application/json",
        description = "The scenario (head, impactor, contact; SI units), the contact fields to fit (their given values are the starts and may be omitted), the measured pulse (arrays or CSV) and optionally head_mass."),
    responses(
        (status = 200, description = "The fitted parameters with standard errors, 95 % intervals, correlation and identifiability, the goodness of fit, how the search ended (`converged: false` is still a 200, with the best point found: after the evaluation budget, or at the time limit, 80 % of server.request_timeout_ms from the request's arrival) and the fitted scenario's /impact answer at the measured times.",
            body = FitResponse, content_type = "application/json",
            headers(("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 422, description = "A rule is violated (`invalid-request`, every field listed: lengths of time and force, too few samples, times not increasing or negative, non-finite values, an unknown or repeated `fit` name, an all-zero pulse), or the solver declines every starting point (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn fit(
    State(state): State<AppState>,
    started: Option<Extension<Started>>,
    body: Result<JsonBody, Problem>,
) -> Response {
    let contract = &state.contract();
    let started = started.map_or_else(Instant::now, |Extension(Started(at))| at);
    let deadline = started + state.request_timeout().mul_f64(TIME_SHARE);
    let answered = match body.and_then(|JsonBody(bytes)| {
        FitRequest::from_json_slice(&bytes, &contract.validator, contract.limits.max_times)
            .map_err(Problem::from)
    }) {
        Ok(case) => {
            let cancel = Cancel::new().with_deadline(deadline);
            on_solver_pool(state.engine(), "fit", cancel, move |cancel| {
                crate::service::fit::fit(&case, cancel).map_err(Problem::from)
            })
            .await
        }
        Err(problem) => Err(problem),
    };
    answer_or_problem(JSON, answered)
}
