//! A sweep: one scenario solved for many values of one of its fields, every point through
//! the response cache ([`super::jobs`]), answered as JSON or as one plot of every history.

use super::budget::HeldAnswer;
use super::cache::Tier;
use super::core::Engine;
use super::jobs::{all_hits, solve_in_order, ItemAnswer};
use super::offload::parse_off_the_workers;
use super::render::{sweep_svg, Encoding};
use crate::contract::sweep::SweepRequest;
use crate::contract::Problem;
use crate::contract::Request;
use crate::domain::OutputSpec;
use crate::service::cancel::Cancel;
use bytes::Bytes;

/// The answer of the sweep request `body` in `encoding` (JSON, the SVG plot, or the CSV table
/// of the points' figures) and the cache tier of its points ([`all_hits`]). Every point's answer is
/// held until the sweep's is made, so the sweep is weighed as a batch of its points is
/// ([`super::batch::whole`]): at most `limits.max_answer_bytes`, twice that reserved in the
/// answer memory budget.
///
/// # Errors
/// The problem of the whole request; 422 naming the number of points (`values` or
/// `range.points`) and the base's output when the answer would be too large.
pub async fn answer(
    engine: &Engine,
    body: Bytes,
    encoding: Encoding,
) -> Result<(HeldAnswer, Tier), Problem> {
    let parser = engine.clone();
    let sweep = parse_off_the_workers(body, move |b| {
        SweepRequest::from_json_slice(b, &parser.contract().validator).map_err(Problem::from)
    })
    .await?;
    // The plot draws the histories, which every cached full answer holds; a CSV table holds
    // none.
    let svg = encoding == Encoding::Svg;
    let csv = encoding == Encoding::Csv;
    let history = (sweep.history() && !csv) || svg;
    let parameter = sweep.parameter().to_owned();
    let cases = || {
        sweep
            .points()
            .iter()
            .filter_map(|p| p.request.as_ref().ok())
    };
    let output_field = match cases().next().map(|case| case.output()) {
        Some(OutputSpec::Times(_)) => "base.output.times",
        _ => "base.output.samples",
    };
    let bytes = engine
        .contract()
        .limits
        .whole_answer(cases(), &[sweep.count_field(), output_field])
        .map_err(Problem::invalid)?;
    let held = engine
        .answer_memory()
        .reserve(bytes.saturating_mul(2))
        .await;
    let unit = engine.unit_of(&parameter).to_owned();
    let (values, jobs): (Vec<f64>, Vec<_>) = sweep
        .into_points()
        .into_iter()
        // A base's `"history": false` holds only where the sweep answers no history.
        .map(|p| {
            let request = p.request.map(|case| {
                if history {
                    case.with_history(true)
                } else {
                    case
                }
            });
            (p.value, request.map_err(Problem::invalid))
        })
        .unzip();
    let reports = solve_in_order(engine, jobs).await;
    let tier = all_hits(&reports);
    // The answer is written off the async workers; a request that ends meanwhile (a 408, the
    // client gone) stops the writing at the next point.
    let cancel = Cancel::new();
    let _cancel_on_drop = cancel.on_drop();
    let body = tokio::task::spawn_blocking(move || {
        let answers = reports.iter().map(|r| match &r.answer {
            ItemAnswer::Solved(solved) => Ok(&solved.response),
            ItemAnswer::Failed(problem) => Err(problem),
        });
        if svg {
            let answer = crate::service::sweep::sweep_answer(&parameter, history, &values, answers);
            return sweep_svg(&answer, &unit);
        }
        if csv {
            return Ok(Bytes::from(crate::service::sweep::sweep_csv(
                &parameter, &values, answers,
            )));
        }
        match crate::service::sweep::sweep_json(&parameter, history, &values, answers, &cancel) {
            Ok(Some(body)) => Ok(Bytes::from(body)),
            // Nobody is waiting for it.
            Ok(None) => Err(Problem::internal()),
            Err(e) => {
                tracing::error!(error = %e, "cannot serialize the sweep answer");
                Err(Problem::internal())
            }
        }
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "sweep assembly task failed");
        Problem::internal()
    })??;
    Ok((HeldAnswer { body, held }, tier))
}
