//! The answers drawn as SVG plots or written as CSV from their typed form ([`crate::plot`]),
//! their failures made problems. Which encoding a caller wants is its own business
//! ([`Encoding`]): HTTP negotiates it, the command line takes it from a flag.

use super::cache::Solved;
use crate::contract::answer::History;
use crate::contract::locus::LocusResponse;
use crate::contract::many::{SweepPointAnswer, SweepResponse};
use crate::contract::Problem;
use crate::plot;
use bytes::Bytes;
use std::sync::Arc;

/// How an answer is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// JSON, the contract's own form.
    Json,
    /// An SVG plot.
    Svg,
    /// CSV (RFC 4180).
    Csv,
}

/// The plot or the CSV of a solved /impact computation, drawn from its typed answer (off the
/// async workers: a long history takes milliseconds).
///
/// # Errors
/// 500 if the plot cannot be drawn (a bug).
pub async fn impact(encoding: Encoding, solved: Arc<Solved>) -> Result<Bytes, Problem> {
    tokio::task::spawn_blocking(move || {
        let answer = &solved.response;
        let Some(History { time, force }) = &answer.history else {
            return Err(Problem::invalid(vec![crate::domain::FieldError::new(
                "history",
                "is false, but this answer is the force history (svg, csv)",
            )]));
        };
        if encoding == Encoding::Csv {
            return Ok(Bytes::from(plot::force_history_csv(time, force)));
        }
        let svg = plot::force_history_svg(&plot::ForceHistoryPlot {
            time,
            force,
            peak_force: answer.peak_force,
            time_of_peak: answer.time_of_peak,
            contact_duration: answer.contact_duration,
        })
        .map_err(internal)?;
        Ok(Bytes::from(svg))
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "drawing task failed");
        Problem::internal()
    })?
}

/// The SVG plot of a sweep answer (which holds every point's history); `unit` is the swept
/// field's.
///
/// # Errors
/// 500 if the plot cannot be drawn (a bug).
pub fn sweep_svg(answer: &SweepResponse, unit: &str) -> Result<Bytes, Problem> {
    let curves = answer
        .points
        .iter()
        .map(|point| match point {
            SweepPointAnswer::Solved(solved) => plot::SweepCurve {
                value: solved.value,
                history: solved
                    .result
                    .history
                    .as_ref()
                    .map(|h| (h.time.as_slice(), h.force.as_slice())),
            },
            SweepPointAnswer::Failed(failed) => plot::SweepCurve {
                value: failed.value,
                history: None,
            },
        })
        .collect();
    let svg = plot::sweep_svg(&plot::SweepPlot {
        parameter: &answer.parameter,
        parameter_unit: unit,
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
