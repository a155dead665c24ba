//! The starts of a fit: the given values and a grid over each omitted field, and the
//! refinement of the cheapest of them.

use super::levenberg_marquardt::{refine, Refined};
use super::map::{Map, Values};
use super::search::Search;
use crate::contract::fit::{FitCase, FitField};
use crate::domain::Contact;

/// Starts refined when some starts are omitted.
pub(super) const REFINED_STARTS: usize = 3;
/// Starts refined when the grid is tried after a given start ended in a corner.
pub(super) const RETRY_STARTS: usize = 1;

/// The starting values: the given ones, and a grid over each omitted one.
pub(super) fn starts(case: &FitCase, map: &Map) -> Vec<Values> {
    let mut starts = vec![map.fixed];
    let base = case.case.scenario();
    let omitted = |f: FitField| {
        case.fit
            .iter()
            .zip(&case.given)
            .any(|(&g, &given)| g == f && !given)
    };
    let expand = |starts: Vec<Values>, field: FitField, f: &dyn Fn(&Values) -> Vec<f64>| {
        starts
            .iter()
            .flat_map(|v| {
                f(v).into_iter().map(move |x| {
                    let mut w = *v;
                    w.set(field, x);
                    w
                })
            })
            .collect::<Vec<Values>>()
    };
    if omitted(FitField::Radius) {
        starts = expand(starts, FitField::Radius, &|_| {
            [0.3, 0.6, 0.9].iter().map(|k| k * map.r_max).collect()
        });
    }
    if omitted(FitField::EInf) {
        // F'(0+) = e_inf (V02 - V01): the steepest secant from the origin over the rise.
        let (head_velocity, impactor_velocity) = base.velocities();
        let closing = impactor_velocity - head_velocity;
        let slope = case
            .time
            .iter()
            .zip(&case.force)
            .filter(|(t, _)| **t > 0.0)
            .take(5)
            .map(|(t, f)| f / t)
            .fold(0.0f64, f64::max);
        let estimate = slope / closing;
        starts = expand(starts, FitField::EInf, &|v| {
            let floor = if omitted(FitField::E0) { 0.0 } else { v.e0 };
            vec![if estimate.is_finite() && estimate > floor {
                estimate
            } else {
                2.0 * v.e0.max(floor)
            }]
        });
    }
    if omitted(FitField::E0) {
        starts = expand(starts, FitField::E0, &|v| {
            vec![0.3 * v.e_inf, 0.8 * v.e_inf]
        });
    }
    if omitted(FitField::Gamma) {
        starts = expand(starts, FitField::Gamma, &|_| vec![0.3, 0.6, 0.9]);
    }
    if omitted(FitField::TauEps) {
        starts = expand(starts, FitField::TauEps, &|v| {
            let omega = Contact::new(v.radius, v.e0, v.e_inf, v.gamma.min(1.0), 1.0)
                .ok()
                .and_then(|c| base.with_contact(c).ok())
                .map(|s| {
                    let d = s.dynamics();
                    (d.head.omega_inf_squared + d.impactor.omega_inf_squared).sqrt()
                })
                .unwrap_or(1e6);
            [0.01, 0.1, 1.0, 10.0].iter().map(|k| k / omega).collect()
        });
    }
    // The search's open bounds: gamma = 1 or e0 = e_inf is approached, not started from.
    for v in &mut starts {
        if map.has(FitField::Gamma) && v.gamma >= 1.0 {
            v.gamma = 0.999;
        }
        if (map.has(FitField::E0) || map.has(FitField::EInf)) && v.e0 >= v.e_inf {
            if map.has(FitField::E0) {
                v.e0 = 0.999 * v.e_inf;
            } else {
                v.e_inf = v.e0 / 0.999;
            }
        }
        if map.has(FitField::Radius) && v.radius >= map.r_max {
            v.radius = 0.999 * map.r_max;
        }
    }
    starts
}

/// Refines the cheapest of `candidates` (`refined` of them when there are several) and keeps
/// the best end point, with the iterations of all refinements.
pub(super) fn refine_from(
    problem: &Search<'_>,
    candidates: Vec<Values>,
    refined: usize,
) -> Option<(Refined, usize)> {
    let mut scored: Vec<(f64, Vec<f64>)> = Vec::with_capacity(candidates.len());
    for v in &candidates {
        // Past the deadline, the starts scored so far are all there is.
        if !scored.is_empty() && problem.out_of_time() {
            break;
        }
        let z = problem.map.coordinates(v);
        let (values, _) = problem.map.values(&z);
        if let Some(e) = problem.evaluate(values) {
            scored.push((e.cost, z));
        }
    }
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let count = if candidates.len() > 1 { refined } else { 1 };
    let mut best: Option<Refined> = None;
    let mut iterations = 0;
    for (_, z) in scored.into_iter().take(count) {
        if best.is_some() && problem.exhausted() {
            break;
        }
        if let Some(refined) = refine(problem, z) {
            iterations += refined.iterations;
            if best
                .as_ref()
                .is_none_or(|b| refined.evaluation.cost < b.evaluation.cost)
            {
                best = Some(refined);
            }
        }
    }
    best.map(|b| (b, iterations))
}
