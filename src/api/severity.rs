//! `POST /severity`: head injury criteria of any acceleration pulse. Not cached.

use super::documented::PostErrors;
use super::extract::JsonBody;
use super::negotiate::JSON;
use super::represent::answer_or_problem;
use super::state::AppState;
use crate::contract::answer::SeverityResponse;
use crate::contract::severity::SeverityRequest;
use crate::contract::Problem;
use crate::contract::Request;
use crate::engine::permits::on_solver_pool;
use crate::service::cancel::Cancel;
use axum::extract::State;
use axum::response::Response;

/// Head injury criteria of any acceleration pulse.
///
/// HIC15 and HIC36 (exact on the piecewise-linear interpolant of the samples), the Gadd
/// Severity Index, the 3 ms clips, the peak, and AIS risk from published HIC15 curves; after
/// the SAE J211 CFC filter when `cfc` is given.
#[utoipa::path(
    post,
    path = "/severity",
    tag = "severity",
    operation_id = "severity",
    request_body(content = SeverityRequest, content_type = "application/json",
        description = "Times (s) and either accelerations (g or m/s2) or forces (N) with a mass (kg)."),
    responses(
        (status = 200, description = "The criteria.",
            body = SeverityResponse, content_type = "application/json",
            headers(("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 422, description = "The JSON breaks rules of the contract, every violation listed in `errors` (`invalid-request`): non-finite values, times not strictly increasing, length mismatch, fewer than 2 or more than limits.max_samples samples, mass <= 0, unknown unit or CFC class, non-uniform sampling or too low a sampling rate for the filter, unknown fields; criteria that overflow the floating-point range (accelerations far beyond any physical pulse).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn severity(State(state): State<AppState>, body: Result<JsonBody, Problem>) -> Response {
    // A long record costs milliseconds of CPU: parsed and evaluated on the solver pool.
    let evaluated = match body {
        Ok(JsonBody(bytes)) => {
            let parser = state.clone();
            on_solver_pool(state.engine(), "severity", Cancel::new(), move |_| {
                let request =
                    SeverityRequest::from_json_slice(&bytes, &parser.contract().validator)?;
                crate::service::severity::severity(&request)
            })
            .await
        }
        Err(problem) => Err(problem),
    };
    answer_or_problem(JSON, evaluated)
}
