//! The entry points of a fit: parse and validate a body, search from the starts (and from the
//! grid after a given start ends in a corner), and build the answer.

use super::levenberg_marquardt::Refined;
use super::map::{Map, Values};
use super::multistart::{refine_from, starts, REFINED_STARTS, RETRY_STARTS};
use super::search::{Search, MAX_EVALUATIONS};
use super::uncertainty::uncertainty;
use crate::contract::answer::ImpactResponse;
use crate::contract::fit::{FitCase, FitRequest, FitResponse, FittedParameter};
use crate::contract::impact::ContactParameters;
use crate::contract::{Contract, Problem};
use crate::domain::{Contact, ImpactCase, OutputSpec};
use crate::math::chi_square_quantile;
use crate::service::cancel::Cancel;
use crate::service::impact::impact;
use crate::solver::SolveError;

/// A logistic coordinate beyond this is at its bound (e0 / e_inf or gamma within 3e-7 of 0
/// or 1): the search ran into a degenerate corner, and the grid is tried as well.
const SATURATED: f64 = 15.0;

/// An end point that leaves more than this share of the data's spread about their mean
/// unexplained (R^2 below 0.99) is a poor fit: the grid is tried as well.
const POOR_FIT: f64 = 0.01;

/// Parses, validates and fits one request body: the exact bytes of a 200 answer of
/// `POST /fit`, or the problem it would answer. This is `head-impact fit`.
///
/// # Errors
/// The [`Problem`] of a malformed (400) or invalid (422) body, or of a solver refusal (422).
pub fn fit_body(body: &[u8], contract: &Contract) -> Result<Vec<u8>, Problem> {
    let case = FitRequest::from_json_slice(body, &contract.validator, contract.limits.max_times)?;
    let response = fit(&case, &Cancel::new())?;
    serde_json::to_vec(&response).map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the answer");
        Problem::internal()
    })
}

/// Fits a validated request. The search and the profile intervals stop at `cancel`'s
/// deadline, if it has one: the answer is then the best point so far, `converged: false`
/// ([`super::TIME_LIMIT`]). Once `cancel` is cancelled the fit stops at its next evaluation.
///
/// # Errors
/// [`SolveError`] when the solver declines every starting point, or the fitted scenario's
/// answer cannot be computed; [`SolveError::Cancelled`] once cancelled.
pub fn fit(case: &FitCase, cancel: &Cancel) -> Result<FitResponse, SolveError> {
    let base = case.case.scenario();
    let map = Map {
        fit: case.fit.clone(),
        fixed: Values::of(base.contact()),
        // The rigid model has no shell radius: the contact radius is not fitted there.
        r_max: base.shells().map_or(f64::MAX, |(head, impactor)| {
            head.radius().min(impactor.radius())
        }),
    };
    let weights: Vec<f64> = match &case.sigma {
        Some(sigma) => sigma.iter().map(|s| 1.0 / s).collect(),
        None => vec![1.0; case.time.len()],
    };
    let problem = Search {
        case,
        map,
        weights: &weights,
        budget: MAX_EVALUATIONS,
        enough: 0.0,
        evaluations: std::cell::Cell::new(0),
        cancel,
        slowest: &std::cell::Cell::new(std::time::Duration::ZERO),
    };
    let mut best = refine_from(&problem, starts(case, &problem.map), REFINED_STARTS);
    // From given starts, an end in a degenerate corner, a poor fit or no convergence: try the
    // grid too.
    // A corner is the answer, not a trap, when the end point explains the data to within the
    // stated noise: its chi-square is below its 0.999 quantile.
    let dof = (case.time.len() - case.fit.len()) as f64;
    let within_noise = |r: &Refined| {
        case.sigma.is_some() && 2.0 * r.evaluation.cost <= chi_square_quantile(0.999, dof)
    };
    // The weighted spread of the data about their mean: an end point that leaves more than
    // POOR_FIT of it unexplained (beyond the noise, with sigma) is a false minimum to escape.
    let spread: f64 = {
        let mean = case.force.iter().sum::<f64>() / case.force.len() as f64;
        case.force
            .iter()
            .zip(&weights)
            .map(|(y, w)| (w * (y - mean)).powi(2))
            .sum()
    };
    let suspect = |r: &Refined| {
        let z = problem.map.coordinates(&r.evaluation.values);
        let poor = 2.0 * r.evaluation.cost > POOR_FIT * spread;
        let saturated =
            problem.map.fit.iter().zip(&z).any(|(&f, z)| {
                problem.map.is_logistic(f) && (z.abs() > SATURATED || !z.is_finite())
            });
        !r.converged || (!within_noise(r) && (poor || saturated))
    };
    if case.given.iter().all(|g| *g)
        && !problem.out_of_time()
        && best.as_ref().is_none_or(|(r, _)| suspect(r))
    {
        let mut all_omitted = case.clone();
        all_omitted.given = vec![false; case.fit.len()];
        if let Some((other, iterations)) =
            refine_from(&problem, starts(&all_omitted, &problem.map), RETRY_STARTS)
        {
            best = Some(match best {
                Some((mine, mine_iterations)) if mine.evaluation.cost <= other.evaluation.cost => {
                    (mine, mine_iterations + iterations)
                }
                Some((_, mine_iterations)) => (other, mine_iterations + iterations),
                None => (other, iterations),
            });
        }
    }
    if cancel.is_cancelled() {
        return Err(SolveError::Cancelled);
    }
    let (best, iterations) = best.ok_or(SolveError::Accuracy(
        "contact force at every starting point of the fit",
    ))?;
    answer(case, &problem, best, iterations)
}

/// The answer of the best end point.
fn answer(
    case: &FitCase,
    problem: &Search<'_>,
    best: Refined,
    iterations: usize,
) -> Result<FitResponse, SolveError> {
    let values = best.evaluation.values;
    let fitted = fitted_answer(case, &values)?;
    let uncertainty = uncertainty(problem, &best.evaluation);
    if problem.cancel.is_cancelled() {
        return Err(SolveError::Cancelled);
    }
    let n = case.time.len();
    let p = case.fit.len();
    let dof = n - p;
    // The fitted answer is at the measured times, with its history.
    let force = fitted.history.as_ref().map_or(&[][..], |h| &h.force[..]);
    let residual: Vec<f64> = force.iter().zip(&case.force).map(|(f, y)| f - y).collect();
    let ssr: f64 = residual.iter().map(|r| r * r).sum();
    let mean = case.force.iter().sum::<f64>() / n as f64;
    let sst: f64 = case.force.iter().map(|y| (y - mean) * (y - mean)).sum();
    let parameters = case
        .fit
        .iter()
        .enumerate()
        .map(|(i, &field)| FittedParameter {
            name: field,
            value: values.get(field),
            standard_error: uncertainty.standard_error[i],
            interval_95: uncertainty.interval[i],
            identifiable: uncertainty.identifiable[i],
            reason: uncertainty.reason[i].clone(),
        })
        .collect();
    Ok(FitResponse {
        parameters,
        correlation: uncertainty.correlation,
        residual_rms: (ssr / n as f64).sqrt(),
        r_squared: 1.0 - ssr / sst,
        degrees_of_freedom: dof,
        iterations,
        converged: best.converged,
        termination: best.termination.to_owned(),
        contact: ContactParameters {
            radius: values.radius,
            e0: values.e0,
            e_inf: values.e_inf,
            gamma: values.gamma,
            tau_eps: values.tau_eps,
        },
        fitted,
    })
}

/// The `/impact` answer of the fitted scenario at the measured times.
fn fitted_answer(case: &FitCase, v: &Values) -> Result<ImpactResponse, SolveError> {
    let base = case.case.scenario();
    let contact = Contact::new(v.radius, v.e0, v.e_inf, v.gamma, v.tau_eps)
        .map_err(|_| SolveError::NonFinite("fitted contact law"))?;
    let scenario = base
        .with_contact(contact)
        .map_err(|_| SolveError::NonFinite("fitted scenario"))?;
    let request = ImpactCase::new(scenario, OutputSpec::Times(case.time.clone()))
        .with_head_mass(case.case.head_mass());
    impact(&request)
}
