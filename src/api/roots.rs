//! `POST /roots`: the zeros of f_hat of a scenario (see [`crate::service::roots`]).

use super::documented::PostErrors;
use super::extract::JsonBody;
use super::negotiate::JSON;
use super::represent::answer_or_problem;
use super::state::AppState;
use crate::contract::roots::RootsResponse;
use crate::contract::{Problem, Request, ScenarioRequest};
use crate::engine::permits::on_solver_pool;
use crate::service::cancel::Cancel;
use axum::extract::State;
use axum::response::Response;

/// The zeros of f_hat for a scenario.
#[utoipa::path(
    post,
    path = "/roots",
    tag = "impact",
    operation_id = "roots",
    request_body(content = ScenarioRequest, content_type = "application/json",
        description = "The scenario of POST /impact (head, impactor, contact; SI units), without output or head_mass."),
    responses(
        (status = 200, description = "The zeros of f_hat on the principal sheet, their residues, their count and their limits.",
            body = RootsResponse, content_type = "application/json",
            headers(("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 422, description = "A rule is violated (`invalid-request`, every field listed, `output` and `head_mass` included), or the zeros cannot be counted and located for these parameters (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn roots(State(state): State<AppState>, body: Result<JsonBody, Problem>) -> Response {
    let answered = match body.and_then(|JsonBody(bytes)| parse(&bytes, &state)) {
        Ok(scenario) => {
            on_solver_pool(state.engine(), "roots", Cancel::new(), move |_| {
                crate::service::roots::roots(&scenario).map_err(Problem::from)
            })
            .await
        }
        Err(problem) => Err(problem),
    };
    answer_or_problem(JSON, answered)
}

fn parse(bytes: &[u8], state: &AppState) -> Result<crate::domain::Scenario, Problem> {
    ScenarioRequest::from_json_slice(bytes, &state.contract().validator).map_err(Problem::from)
}
