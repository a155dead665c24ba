//! Uncertainty propagation: a Latin hypercube of scenarios drawn from the request's
//! distributions, every sample solved through the response cache ([`super::jobs`]), the
//! answers reduced to their figures as they arrive and summarised.

use super::cache::Tier;
use super::core::Engine;
use super::jobs::{solve_jobs, ItemAnswer, ItemReport, TierOfAll};
use super::render::Encoding;
use crate::contract::uncertainty::{UncertaintyRequest, UncertaintyResponse};
use crate::contract::Problem;
use crate::contract::Request;
use crate::plot::{histograms_svg, Histogram};
use crate::service::cancel::Cancel;
use crate::service::uncertainty::{risk_levels, SampleFigures};
use bytes::Bytes;
use tokio::sync::mpsc;

/// The whole computation behind `POST /impact/uncertainty` with this engine's cache and permits:
/// the answer of `body` in `encoding` (JSON, or the SVG histograms; CSV is answered as JSON) and the cache tier that answered every
/// valid sample ([`Tier::Miss`] if any was solved). The benchmark `benches/uncertainty.rs` measures it.
///
/// # Errors
/// The problem of the whole request.
pub async fn answer(
    engine: &Engine,
    body: Bytes,
    encoding: Encoding,
) -> Result<(Bytes, Tier), Problem> {
    let parser = engine.clone();
    // Dropping this future stops the drawing at its next sample (the solving stops by itself).
    let cancel = Cancel::new();
    let _cancel_on_drop = cancel.on_drop();
    // Drawing validates every sample: milliseconds per thousand, off the async workers.
    let (case, mut draws) = tokio::task::spawn_blocking(move || {
        let validator = &parser.contract().validator;
        let case = UncertaintyRequest::from_json_slice(&body, validator).map_err(Problem::from)?;
        let draws = crate::service::uncertainty::draw(&case, validator, &cancel)
            .map_err(Problem::invalid)?;
        Ok::<_, Problem>((case, draws))
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "uncertainty sampling task failed");
        Problem::internal()
    })??;
    let jobs = std::mem::take(&mut draws.jobs);
    let count = jobs.len();
    // Each answer is reduced to its figures as it arrives: the answers themselves stay only
    // in the cache (within its memory budget).
    let (sink, mut reports) = mpsc::unbounded_channel();
    let mut figures: Vec<Option<SampleFigures>> = vec![None; count];
    let mut levels: Option<Vec<(String, String)>> = None;
    let mut tier = TierOfAll::default();
    let collect = async {
        while let Some(report) = reports.recv().await {
            let report: ItemReport = report;
            if let ItemAnswer::Solved(solved) = &report.answer {
                levels.get_or_insert_with(|| risk_levels(&solved.response));
                if let Some(slot) = figures.get_mut(report.index) {
                    *slot = Some(SampleFigures::of(&solved.response));
                }
            }
            tier.add(&report);
        }
    };
    tokio::join!(solve_jobs(engine, jobs, sink, None), collect);
    let hit = tier.tier();
    let body = tokio::task::spawn_blocking(move || {
        let levels = levels.unwrap_or_default();
        let summary = crate::service::uncertainty::summarise(&case, &draws, &figures, &levels);
        if encoding != Encoding::Svg {
            return json(&summary.response);
        }
        let svg = histograms_svg(
            &format!(
                "{} samples of {} varied field(s), seed {}",
                summary.response.samples,
                case.varied.len(),
                case.seed
            ),
            &[
                Histogram {
                    name: "peak force",
                    values: &summary.peak_force,
                    force: true,
                },
                Histogram {
                    name: "HIC15",
                    values: &summary.hic15,
                    force: false,
                },
            ],
        )
        .map_err(|e| {
            tracing::error!(error = %e, "plot failed");
            Problem::internal()
        })?;
        Ok(Bytes::from(svg))
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "uncertainty assembly task failed");
        Problem::internal()
    })??;
    Ok((body, hit))
}

fn json(answer: &UncertaintyResponse) -> Result<Bytes, Problem> {
    serde_json::to_vec(answer).map(Bytes::from).map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the uncertainty answer");
        Problem::internal()
    })
}
