//! Profile-likelihood intervals: the end of a field's interval is where the cost, with that
//! field held and the others re-fitted, has risen by t^2 s^2 / 2.

use super::levenberg_marquardt::refine;
use super::map::{from_u, to_u, Map, Values};
use super::search::{Evaluation, Search};
use crate::contract::fit::FitField;
use nalgebra::DMatrix;

/// Why a profile interval was not found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ProfileFailure {
    /// The fit's evaluations or its time ran out first.
    OutOfBudget,
    /// A re-fit of the other fields did not converge (or had no valid start).
    RefitFailed,
    /// A re-fit found a lower cost than the fit's.
    LowerCost,
    /// The cost had not risen enough within ln 10 in u, or within the points tried.
    Unbounded,
}

impl ProfileFailure {
    /// The failure in words, for the answer.
    pub(super) fn words(self) -> &'static str {
        match self {
            ProfileFailure::OutOfBudget => {
                "its profile-likelihood interval was not completed within the fit's evaluations \
                 or time"
            }
            ProfileFailure::RefitFailed => {
                "a re-fit of the other fields with it held did not converge, so its \
                 profile-likelihood interval is not known"
            }
            ProfileFailure::LowerCost => {
                "a re-fit with it held found a lower cost than the fit: the fit's end point is \
                 not the minimum"
            }
            ProfileFailure::Unbounded => {
                "its profile likelihood does not reach the 95 % level within a factor 10 either \
                 way: the data bound it only loosely"
            }
        }
    }
}

/// Evaluations all the profiles of one fit may take together, on top of the fit's own.
pub(super) const PROFILE_BUDGET: usize = 600;

/// Evaluations one re-fit of a profile may take: the other fields from a nearby start.
pub(super) const PROFILE_EVALUATIONS: usize = 30;

/// A profile's re-fit stops when the Gauss-Newton model predicts a further decrease of the
/// cost below this share of the rise sought: the rise is then known to 1e-3 of itself, well
/// inside [`PROFILE_TOLERANCE`], and a re-fit from the linearized path takes a few steps
/// instead of some twenty to reach rounding.
const PROFILE_ENOUGH: f64 = 1e-3;

/// Points of the profile tried at one end of an interval at most.
const PROFILE_POINTS: usize = 5;

/// The end of a profile interval is accepted when the square root of the cost's rise there is
/// within this fraction of the root of the rise sought (the rise itself within 2 %).
const PROFILE_TOLERANCE: f64 = 0.01;

/// The profile-likelihood interval of field `i`, as offsets in u below and above the fitted
/// value: at each end the field is held at u_i + d and the other fitted fields are re-fitted
/// (from the linearized profile path, C's column i, then from the previous point's end); d is
/// found by the secant rule on the root of the cost's rise, which is linear in d where the
/// cost is quadratic, from the covariance interval's `reach` until the rise is `rise`
/// (t^2 s^2 / 2).
///
/// # Errors
/// Why no end was found: a re-fit failed or ran out of evaluations or time, one found a lower
/// cost than the fit (the fit is not the minimum), or the end lies beyond ln 10 in u (the data
/// do not bound the field).
pub(super) fn profile_interval(
    problem: &Search<'_>,
    at: &Evaluation,
    i: usize,
    reach: f64,
    c: &DMatrix<f64>,
    rise: f64,
    limit: usize,
) -> Result<[f64; 2], ProfileFailure> {
    let fit = &problem.map.fit;
    let r_max = problem.map.r_max;
    let held = fit[i];
    let others: Vec<FitField> = fit.iter().copied().filter(|&g| g != held).collect();
    let u_held = to_u(held, at.values.get(held), r_max);
    // The cost's rise with field i held at offset `d`, the re-fit started from `start`, and
    // the re-fit's end.
    let profile_at = |d: f64, start: &Values| -> Result<(f64, Values), ProfileFailure> {
        let mut fixed = *start;
        fixed.set(held, from_u(held, u_held + d, r_max));
        // Every profile of one fit draws on the fit's own counter, up to `limit`.
        let left = limit.saturating_sub(problem.evaluations.get());
        // Past the fit's deadline, no more re-fits: the covariance interval is the answer.
        if left == 0 || problem.out_of_time() {
            return Err(ProfileFailure::OutOfBudget);
        }
        let profile = Search {
            case: problem.case,
            map: Map {
                fit: others.clone(),
                fixed,
                r_max,
            },
            weights: problem.weights,
            budget: PROFILE_EVALUATIONS.min(left),
            enough: PROFILE_ENOUGH * rise,
            evaluations: std::cell::Cell::new(0),
            cancel: problem.cancel,
            slowest: problem.slowest,
        };
        let spent = || {
            problem
                .evaluations
                .set(problem.evaluations.get() + profile.evaluations.get())
        };
        if others.is_empty() {
            let rise = profile.evaluate(fixed).map(|e| (e.cost - at.cost, fixed));
            spent();
            return rise.ok_or(ProfileFailure::RefitFailed);
        }
        // A start outside the contract's domain (e0 > e_inf on the path): the fit's own.
        let mut fallback = at.values;
        fallback.set(held, fixed.get(held));
        let z = [fixed, fallback]
            .into_iter()
            .map(|v| profile.map.coordinates(&v))
            .find(|z| z.iter().all(|x| x.is_finite()))
            .ok_or(ProfileFailure::RefitFailed)?;
        let refined = refine(&profile, z);
        spent();
        let refined = refined.ok_or(ProfileFailure::RefitFailed)?;
        // A re-fit cut short by the fit's share of evaluations, or its time, is the budget's
        // failure, not the re-fit's.
        let cut_short = profile.out_of_time()
            || (profile.budget < PROFILE_EVALUATIONS
                && profile.evaluations.get() >= profile.budget);
        match (refined.converged, cut_short) {
            (true, _) => Ok((refined.evaluation.cost - at.cost, refined.evaluation.values)),
            (false, true) => Err(ProfileFailure::OutOfBudget),
            (false, false) => Err(ProfileFailure::RefitFailed),
        }
    };
    let target = rise.sqrt();
    let mut ends = [0.0; 2];
    for (end, sign) in ends.iter_mut().zip([-1.0, 1.0]) {
        let mut path = at.values;
        for (j, &g) in fit.iter().enumerate() {
            let shift = sign * reach * c[(j, i)] / c[(i, i)];
            path.set(
                g,
                from_u(g, to_u(g, at.values.get(g), r_max) + shift, r_max),
            );
        }
        // Secant on g(d) = sqrt(rise(d)) - sqrt(rise sought), from g(0) = -sqrt(rise sought).
        let (mut d_before, mut g_before) = (0.0, -target);
        let mut d = reach;
        let mut start = path;
        let mut found = None;
        for _ in 0..PROFILE_POINTS {
            let (r, end_values) = profile_at(sign * d, &start)?;
            if r < 0.0 {
                return Err(ProfileFailure::LowerCost);
            }
            let g = r.sqrt() - target;
            if g.abs() <= PROFILE_TOLERANCE * target {
                found = Some(d);
                break;
            }
            let next = d - g * (d - d_before) / (g - g_before);
            (d_before, g_before) = (d, g);
            d = if next.is_finite() && next > 0.0 {
                next
            } else {
                2.0 * d
            };
            if d > std::f64::consts::LN_10 {
                return Err(ProfileFailure::Unbounded);
            }
            start = end_values;
        }
        *end = sign * found.ok_or(ProfileFailure::Unbounded)?;
    }
    Ok(ends)
}
