//! A sweep: one scenario solved for many values of one of its fields, every point through
//! the response cache ([`super::jobs`]), answered as JSON or as one plot of every history.

use super::cache::Tier;
use super::core::Engine;
use super::jobs::{all_hits, solve_in_order, ItemAnswer};
use super::offload::parse_off_the_workers;
use super::render::{sweep_svg, Encoding};
use crate::contract::sweep::SweepRequest;
use crate::contract::Problem;
use crate::contract::Request;
use bytes::Bytes;

/// The answer of the sweep request `body` in `encoding` (JSON, or the SVG plot; CSV is
/// answered as JSON) and the cache tier of its points ([`all_hits`]).
///
/// # Errors
/// The problem of the whole request.
pub async fn answer(
    engine: &Engine,
    body: Bytes,
    encoding: Encoding,
) -> Result<(Bytes, Tier), Problem> {
    let parser = engine.clone();
    let sweep = parse_off_the_workers(body, move |b| {
        SweepRequest::from_json_slice(b, &parser.contract().validator).map_err(Problem::from)
    })
    .await?;
    // The plot draws the histories, which every cached answer holds anyway.
    let svg = encoding == Encoding::Svg;
    let history = sweep.history() || svg;
    let parameter = sweep.parameter().to_owned();
    let unit = engine.unit_of(&parameter).to_owned();
    let (values, jobs): (Vec<f64>, Vec<_>) = sweep
        .into_points()
        .into_iter()
        .map(|p| (p.value, p.request.map_err(Problem::invalid)))
        .unzip();
    let reports = solve_in_order(engine, jobs).await;
    let tier = all_hits(&reports);
    let body = tokio::task::spawn_blocking(move || {
        let answers = reports.iter().map(|r| match &r.answer {
            ItemAnswer::Solved(solved) => Ok(&solved.response),
            ItemAnswer::Failed(problem) => Err(problem),
        });
        let answer = crate::service::sweep::sweep_answer(&parameter, history, &values, answers);
        if svg {
            return sweep_svg(&answer, &unit);
        }
        serde_json::to_vec(&answer).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, "cannot serialize the sweep answer");
            Problem::internal()
        })
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "sweep assembly task failed");
        Problem::internal()
    })??;
    Ok((body, tier))
}
