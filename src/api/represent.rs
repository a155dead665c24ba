//! The SVG and CSV representations of the JSON answers, drawn by [`crate::plot`].

use super::batch::{SweepPointAnswer, SweepResponse};
use super::locus::LocusResponse;
use super::negotiate::{CSV, CSV_CONTENT_TYPE, JSON, SVG};
use super::problem::Problem;
use super::routes::{json_answer, parse_off_the_workers};
use crate::model::response::History;
use crate::plot;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use serde::Deserialize;

/// What the plot and the CSV of POST /impact read back from its cached JSON body.
#[derive(Deserialize)]
struct Plotted {
    peak_force: f64,
    time_of_peak: f64,
    contact_duration: Option<f64>,
    history: History,
}

/// A 200 answer with `body` in `media` (one of [`super::negotiate`]'s types).
pub fn answer_in(media: &'static str, body: Bytes) -> Response {
    let content_type = match media {
        JSON => return json_answer(Ok(body)),
        CSV => CSV_CONTENT_TYPE,
        _ => SVG,
    };
    (
        [(header::CONTENT_TYPE, HeaderValue::from_static(content_type))],
        body,
    )
        .into_response()
}

/// The 200 answer of POST /impact in `media`, from the exact JSON body (as cached): the body
/// itself for JSON, else the plot or the CSV drawn from it (off the async workers if large).
pub async fn impact(media: &'static str, json: Bytes) -> Response {
    if media == JSON {
        return answer_in(JSON, json);
    }
    let rendered = parse_off_the_workers(json, move |json| {
        let plotted: Plotted = serde_json::from_slice(json).map_err(|e| {
            tracing::error!(error = %e, "cannot read back an /impact answer");
            Problem::internal()
        })?;
        let History { time, force } = &plotted.history;
        if media == CSV {
            return Ok(Bytes::from(plot::force_history_csv(time, force)));
        }
        let svg = plot::force_history_svg(&plot::ForceHistoryPlot {
            time,
            force,
            peak_force: plotted.peak_force,
            time_of_peak: plotted.time_of_peak,
            contact_duration: plotted.contact_duration,
        })
        .map_err(internal)?;
        Ok(Bytes::from(svg))
    })
    .await;
    match rendered {
        Ok(body) => answer_in(media, body),
        Err(problem) => problem.into_response(),
    }
}

/// The SVG plot of a sweep answer (which holds every point's history).
///
/// # Errors
/// 500 if the plot cannot be drawn (a bug).
pub fn sweep_svg(answer: &SweepResponse) -> Result<Bytes, Problem> {
    let curves = answer
        .points
        .iter()
        .map(|point| match point {
            SweepPointAnswer::Solved { value, result } => plot::SweepCurve {
                value: *value,
                history: result
                    .history
                    .as_ref()
                    .map(|h| (h.time.as_slice(), h.force.as_slice())),
            },
            SweepPointAnswer::Failed { value, .. } => plot::SweepCurve {
                value: *value,
                history: None,
            },
        })
        .collect();
    let svg = plot::sweep_svg(&plot::SweepPlot {
        parameter: &answer.parameter,
        curves,
    })
    .map_err(internal)?;
    Ok(Bytes::from(svg))
}

/// The SVG plot of a root-locus answer.
///
/// # Errors
/// 500 if the plot cannot be drawn (a bug).
pub fn locus_svg(answer: &LocusResponse) -> Result<Bytes, Problem> {
    let branches: Vec<Vec<plot::LocusBranchPoint>> = answer
        .branches
        .iter()
        .map(|branch| {
            branch
                .iter()
                .map(|p| plot::LocusBranchPoint {
                    value: p.value,
                    re: p.re,
                    im: p.im,
                })
                .collect()
        })
        .collect();
    let aperiodic: Vec<(f64, f64)> = answer
        .aperiodic_intervals
        .iter()
        .map(|i| (i.from, i.to))
        .collect();
    let svg = plot::locus_svg(&plot::LocusPlot {
        parameter: answer.parameter,
        parameter_unit: if answer.parameter == "tau_eps" {
            "s"
        } else {
            ""
        },
        pole_unit: answer.pole_unit,
        branches: &branches,
        aperiodic: &aperiodic,
    })
    .map_err(internal)?;
    Ok(Bytes::from(svg))
}

fn internal(error: plot::PlotError) -> Problem {
    tracing::error!(error = %error, "plot failed");
    Problem::internal()
}
