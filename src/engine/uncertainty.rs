//! Uncertainty propagation: a Latin hypercube of scenarios drawn from the request's
//! distributions, every sample solved through the response cache ([`super::jobs`]), the
//! answers reduced to their figures as they arrive and summarised.

use super::cache::Tier;
use super::core::Engine;
use super::jobs::{solve_jobs, ItemAnswer, ItemReport, TierOfAll};
use super::render::Encoding;
use crate::contract::study::FigureTable;
use crate::contract::uncertainty::{UncertaintyRequest, UncertaintyResponse};
use crate::contract::Problem;
use crate::contract::Request;
use crate::plot::{histograms_svg, Histogram, IndexBars};
use crate::service::cancel::Cancel;
use crate::service::uncertainty::{risk_levels, SampleFigures};
use bytes::Bytes;
use tokio::sync::mpsc;

/// The whole computation behind `POST /impact/uncertainty` with this engine's cache and permits:
/// the answer of `body` in `encoding` (JSON, the SVG histograms, or the CSV table of the
/// samples in the order drawn: the varied fields, then the columns of a study's answer) and the cache tier that answered every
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
    // The CSV answer is the table of the samples, a line each, written as its answer arrives.
    let paths: Vec<String> = case.varied.iter().map(|v| v.field.path.clone()).collect();
    let table = FigureTable::new(paths.clone());
    let mut lines: Vec<Vec<u8>> = Vec::new();
    if encoding == Encoding::Csv {
        lines.resize(count, Vec::new());
    }
    let values = &draws.values;
    let collect = async {
        let mut numbers = ryu::Buffer::new();
        while let Some(report) = reports.recv().await {
            let report: ItemReport = report;
            if let ItemAnswer::Solved(solved) = &report.answer {
                levels.get_or_insert_with(|| risk_levels(&solved.response));
                if let Some(slot) = figures.get_mut(report.index) {
                    *slot = Some(SampleFigures::of(&solved.response));
                }
            }
            if let (Some(line), Some(x)) = (lines.get_mut(report.index), values.get(report.index)) {
                let cells: Vec<String> = x.iter().map(|v| numbers.format(*v).to_owned()).collect();
                let cells: Vec<&str> = cells.iter().map(String::as_str).collect();
                let answer = match &report.answer {
                    ItemAnswer::Solved(solved) => Ok(&solved.response),
                    ItemAnswer::Failed(problem) => Err(problem),
                };
                table.write_row(line, &cells, answer);
            }
            tier.add(&report);
        }
    };
    tokio::join!(solve_jobs(engine, jobs, sink, None), collect);
    let hit = tier.tier();
    if encoding == Encoding::Csv {
        let mut body = table.header_line();
        body.extend(lines.concat());
        return Ok((Bytes::from(body), hit));
    }
    let body = tokio::task::spawn_blocking(move || {
        let levels = levels.unwrap_or_default();
        let summary = crate::service::uncertainty::summarise(&case, &draws, &figures, &levels);
        if encoding != Encoding::Svg {
            return json(&summary.response);
        }
        // With Sobol' indices, those of HIC15 beside the histograms.
        let of = |key: &str| -> Vec<Option<f64>> {
            let sobol = summary.response.outputs.hic15.sobol.as_ref();
            paths
                .iter()
                .map(|f| sobol.and_then(|s| s.indices.get(f)?[key]["value"].as_f64()))
                .collect()
        };
        let (first_order, total) = (of("first_order"), of("total"));
        let bars = IndexBars {
            output: "HIC15",
            fields: &paths,
            first_order: &first_order,
            total: &total,
        };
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
            summary
                .response
                .outputs
                .hic15
                .sobol
                .is_some()
                .then_some(&bars),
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
