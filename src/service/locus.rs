//! `POST /root-locus`: the poles of F_bar along a log-spaced sweep of tau_eps or zeta, joined
//! into branches, with the aperiodic intervals; see [`crate::solver::locus`].

use crate::contract::locus::{AperiodicInterval, BranchPoint, LocusCase, LocusResponse, LocusStep};
use crate::contract::roots::Frequency;
use crate::service::cancel::Cancel;
use crate::solver::locus::{self, Locus, Physical};
use crate::solver::SolveError;

/// The locus of a validated request, given up at the next point once `cancel` is cancelled.
///
/// # Errors
/// [`SolveError`] when the poles cannot be counted and located at some value;
/// [`SolveError::Cancelled`] once cancelled.
pub fn root_locus(request: &LocusCase, cancel: &Cancel) -> Result<LocusResponse, SolveError> {
    let stopped = || cancel.is_cancelled();
    let (parameter, pole_unit, result): (_, _, Locus) = match request {
        LocusCase::Physical {
            scenario,
            min,
            max,
            points,
        } => (
            "tau_eps",
            "1/s",
            locus::locus(&Physical::new(scenario), *min, *max, *points, &stopped)?,
        ),
        LocusCase::Dimensionless {
            form,
            min,
            max,
            points,
        } => (
            "zeta",
            "1",
            locus::locus(form, *min, *max, *points, &stopped)?,
        ),
    };
    let frequency = |p: &num_complex::Complex64| Frequency { re: p.re, im: p.im };
    Ok(LocusResponse {
        parameter,
        pole_unit,
        branches: result
            .branches
            .iter()
            .map(|b| {
                b.points
                    .iter()
                    .map(|(k, p)| BranchPoint {
                        value: result.steps[*k].value,
                        re: p.re,
                        im: p.im,
                    })
                    .collect()
            })
            .collect(),
        aperiodic_intervals: result
            .aperiodic
            .iter()
            .map(|&(from, to)| AperiodicInterval { from, to })
            .collect(),
        steps: result
            .steps
            .iter()
            .map(|s| LocusStep {
                value: s.value,
                poles: s.poles.iter().map(frequency).collect(),
            })
            .collect(),
    })
}
