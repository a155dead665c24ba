//! `POST /impact` and `head-impact solve`: the contact force of one validated computation, its
//! summary figures and the severity block.

use super::contact_pulse;
use crate::contract::answer::{
    AntipodeArrivalResponse, ComplexNumber, CriteriaResponse, History, ImpactResponse,
    ImpactSeverity, Separation,
};
use crate::contract::Request;
use crate::contract::{Contract, ImpactRequest, Problem};
use crate::domain::{Bodies, ImpactCase, OutputSpec, Scenario};
use crate::solver::{self, SolveError};

/// Parses, validates and solves one request body: the exact bytes of a 200 answer of
/// `POST /impact`, or the problem it would answer. This is `head-impact solve`.
///
/// # Errors
/// The [`Problem`] of a malformed (400) or invalid (422) body, or of a solver refusal (422).
pub fn solve_body(body: &[u8], contract: &Contract) -> Result<Vec<u8>, Problem> {
    let request = ImpactRequest::from_json_slice(body, &contract.validator)?;
    let response = impact(&request)?;
    response.to_json().map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the answer");
        Problem::internal()
    })
}

/// Solves one validated request and assembles its answer.
///
/// # Errors
/// [`SolveError`] when the solver cannot guarantee a finite, accurate answer for these
/// parameters (for example a double pole, or an accuracy self-check that fails).
pub fn impact(request: &ImpactCase) -> Result<ImpactResponse, SolveError> {
    let scenario = request.scenario();
    let solution = solver::Solution::new(scenario)?;
    let summary = solution.summary()?;
    // A summary answer (`"history": false`) computes no history: the severity criteria take
    // their own resampling.
    let history = request
        .history()
        .then(|| history(request, &solution, &summary))
        .transpose()?;
    // The default history is the resampling the severity criteria start from.
    let resampled = history
        .as_ref()
        .filter(|_| {
            matches!(
                request.output(),
                OutputSpec::Grid { samples, t_end: None } if *samples == contact_pulse::RESAMPLING
            )
        })
        .map(|h| &h.force[..]);
    let severity = impact_severity(request, &solution, &summary, resampled)?;
    if let Some(figure) = severity.first_non_finite() {
        return Err(SolveError::NonFinite(figure));
    }
    let poles = solution
        .poles()
        .iter()
        .map(|p| ComplexNumber { re: p.re, im: p.im })
        .collect();
    Ok(ImpactResponse {
        peak_force: summary.peak_force,
        time_of_peak: summary.time_of_peak,
        contact_duration: summary.contact_duration,
        impulse: summary.impulse,
        horizon: summary.horizon,
        history,
        derived: scenario.derived().into(),
        poles,
        sensitivities: request.sensitivities().then(|| {
            super::sensitivities::sensitivities(
                scenario,
                &solution,
                &summary,
                &severity.rigid_head_acceleration.hic15,
                request.head_mass().kilograms(),
            )
        }),
        separation: separation(scenario, &summary),
        warnings: super::warnings::warnings(scenario, &summary),
        severity,
    })
}

/// The rigid bodies after the contact ends: v1 = V01 + I / M1, v2 = V02 - I / M2 and
/// e = (v1 - v2) / (V02 - V01).
fn separation(scenario: &Scenario, summary: &solver::Summary) -> Option<Separation> {
    let Bodies::Rigid { head, impactor } = scenario.bodies() else {
        return None;
    };
    summary.contact_duration?;
    let head_velocity = head.velocity() + summary.impulse / head.mass();
    let impactor_velocity = impactor.velocity() - summary.impulse / impactor.mass();
    Some(Separation {
        restitution: (head_velocity - impactor_velocity) / (impactor.velocity() - head.velocity()),
        head_velocity,
        impactor_velocity,
    })
}

/// The force history at the request's output times.
fn history(
    request: &ImpactCase,
    solution: &solver::Solution,
    summary: &solver::Summary,
) -> Result<History, SolveError> {
    let (time, force) = match request.output() {
        OutputSpec::Grid { samples, t_end } => {
            let end = t_end.unwrap_or(summary.contact_duration.unwrap_or(summary.horizon));
            let step = end / (*samples as f64 - 1.0);
            let time: Vec<f64> = (0..*samples)
                .map(|k| {
                    if k + 1 == *samples {
                        end
                    } else {
                        k as f64 * step
                    }
                })
                .collect();
            let force = solution.force_on_grid(step, *samples, summary.contact_duration);
            (time, force)
        }
        OutputSpec::Times(times) => {
            let force = times
                .iter()
                .map(|&t| solution.contact_force(t, summary.contact_duration))
                .collect();
            (times.clone(), force)
        }
    };
    if force.iter().any(|f: &f64| !f.is_finite()) {
        return Err(SolveError::NonFinite("force history"));
    }
    Ok(History { time, force })
}

/// The `severity` block of `POST /impact`: criteria of a = F / head_mass on the continuous
/// force, the peak contact pressure, the antipode arrival times and the velocity change.
fn impact_severity(
    request: &ImpactCase,
    solution: &solver::Solution,
    summary: &solver::Summary,
    resampled: Option<&[f64]>,
) -> Result<ImpactSeverity, SolveError> {
    let head_mass = request.head_mass().kilograms();
    let scenario = request.scenario();
    let criteria = contact_pulse::rigid_head_criteria(solution, summary, head_mass, resampled)?;
    let r0 = scenario.contact().radius();
    let antipode_arrival =
        scenario
            .shells()
            .zip(scenario.shells_derived())
            .map(|((shell, _), derived)| {
                let radius = shell.radius();
                AntipodeArrivalResponse {
                    longitudinal: std::f64::consts::PI * radius
                        / derived.head.longitudinal_wave_speed,
                    transverse: std::f64::consts::PI * radius / derived.head.transverse_wave_speed,
                }
            });
    Ok(ImpactSeverity {
        head_mass,
        peak_contact_pressure: summary.peak_force / (std::f64::consts::PI * r0 * r0),
        rigid_head_acceleration: CriteriaResponse::from(&criteria),
        antipode_arrival,
        head_velocity_change: summary.impulse / head_mass,
    })
}
