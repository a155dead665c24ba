//! The least-squares problem of one fit or profile re-fit: its data, weights and fixed
//! fields, its evaluation budget, and the residuals and Jacobian at a point.

use super::map::{Map, Values};
use crate::contract::fit::{FitCase, FitField};
use crate::domain::{Contact, Scenario};
use crate::service::cancel::Cancel;
use crate::solver::derivative::Parameter;
use crate::solver::Solution;
use nalgebra::{DMatrix, DVector};
use std::time::{Duration, Instant};

/// Evaluations (residuals and Jacobian) of one fit's search at most, over all its starts; its
/// profile intervals take at most [`super::profile::PROFILE_BUDGET`] more. The bound on a
/// fit's time: each evaluation is one solve and one pass over the measured times.
pub const MAX_EVALUATIONS: usize = 3000;

/// The search stops this many of its slowest evaluations before its deadline: what is left
/// to do then (the evaluation under way, the start of a refinement, the fitted answer) ends
/// before the deadline itself.
const TAIL_EVALUATIONS: u32 = 3;

/// How a search ends at its deadline (`converged: false`, the best point so far).
pub const TIME_LIMIT: &str = "the time limit of the fit was reached";
/// How a search ends when its evaluations are spent.
const BUDGET_SPENT: &str = "the evaluation budget of the fit was spent";
/// How a cancelled search ends (never answered).
const CANCELLED: &str = "the fit was cancelled";

/// The solver's derivative parameter of a fitted field.
fn parameter(field: FitField) -> Parameter {
    match field {
        FitField::Radius => Parameter::ContactRadius,
        FitField::E0 => Parameter::ContactE0,
        FitField::EInf => Parameter::ContactEInf,
        FitField::Gamma => Parameter::ContactGamma,
        FitField::TauEps => Parameter::ContactTauEps,
    }
}

/// The problem: data, weights and the fixed part of the scenario.
pub(super) struct Search<'a> {
    pub(super) case: &'a FitCase,
    pub(super) map: Map,
    pub(super) weights: &'a [f64],
    /// Evaluations allowed: [`MAX_EVALUATIONS`] for a fit's search; for one re-fit of a
    /// profile, [`super::profile::PROFILE_EVALUATIONS`] or what is left of the fit's share for profiles.
    pub(super) budget: usize,
    /// A refinement has converged when the decrease of the cost that the Gauss-Newton model
    /// still predicts is at most this: 0 for a fit (a minimum to rounding); for a profile's
    /// re-fit a small share of the rise it measures, which needs no more.
    pub(super) enough: f64,
    /// Evaluations so far, against `budget`.
    pub(super) evaluations: std::cell::Cell<usize>,
    /// The fit's cancellation and deadline.
    pub(super) cancel: &'a Cancel,
    /// The slowest evaluation of the fit so far (shared by its profile re-fits).
    pub(super) slowest: &'a std::cell::Cell<Duration>,
}

/// One evaluation: residuals, and the Jacobian dr/dvalue (columns in `fit` order).
pub(super) struct Evaluation {
    pub(super) values: Values,
    pub(super) residuals: DVector<f64>,
    /// d r / d value (weighted).
    pub(super) jacobian: DMatrix<f64>,
    pub(super) cost: f64,
}

impl Search<'_> {
    /// Why the search must stop now, if it must: cancelled, its evaluations spent, or its
    /// deadline passed.
    pub(super) fn stop(&self) -> Option<&'static str> {
        if self.cancel.is_cancelled() {
            Some(CANCELLED)
        } else if self.evaluations.get() >= self.budget {
            Some(BUDGET_SPENT)
        } else if self.late() {
            Some(TIME_LIMIT)
        } else {
            None
        }
    }

    pub(super) fn exhausted(&self) -> bool {
        self.stop().is_some()
    }

    /// Whether the fit is cancelled or past its deadline (its evaluation count aside).
    pub(super) fn out_of_time(&self) -> bool {
        self.cancel.is_cancelled() || self.late()
    }

    /// Whether the deadline is less than [`TAIL_EVALUATIONS`] of the slowest evaluation away.
    fn late(&self) -> bool {
        self.cancel
            .deadline()
            .is_some_and(|at| Instant::now() + self.slowest.get() * TAIL_EVALUATIONS >= at)
    }

    fn scenario(&self, v: &Values) -> Option<Scenario> {
        let base = self.case.case.scenario();
        let contact = Contact::new(v.radius, v.e0, v.e_inf, v.gamma, v.tau_eps).ok()?;
        base.with_contact(contact).ok()
    }

    /// Residuals and Jacobian at values `v`; `None` where the solver declines, or once the
    /// fit is cancelled.
    pub(super) fn evaluate(&self, v: Values) -> Option<Evaluation> {
        if self.cancel.is_cancelled() {
            return None;
        }
        self.evaluations.set(self.evaluations.get() + 1);
        let started = Instant::now();
        let evaluation = self.evaluate_at(v);
        self.slowest.set(self.slowest.get().max(started.elapsed()));
        evaluation
    }

    fn evaluate_at(&self, v: Values) -> Option<Evaluation> {
        let scenario = self.scenario(&v)?;
        let solution = Solution::new(&scenario).ok()?;
        if self.cancel.is_cancelled() {
            return None;
        }
        let end = solution.summary().ok()?.contact_duration;
        let times = &self.case.time;
        let n = times.len();
        let parameters: Vec<Parameter> = self.map.fit.iter().map(|&f| parameter(f)).collect();
        let (force, columns) =
            solution
                .derivatives(&scenario)
                .force_and_gradient(&parameters, times, end);
        let mut jacobian = DMatrix::zeros(n, parameters.len());
        for (j, column) in columns.into_iter().enumerate() {
            let column = column?;
            for (i, value) in column.into_iter().enumerate() {
                jacobian[(i, j)] = value * self.weights[i];
            }
        }
        let residuals = DVector::from_iterator(
            n,
            force
                .iter()
                .enumerate()
                .map(|(i, f)| (f - self.case.force[i]) * self.weights[i]),
        );
        if !residuals
            .iter()
            .chain(jacobian.iter())
            .all(|x| x.is_finite())
        {
            return None;
        }
        Some(Evaluation {
            values: v,
            cost: 0.5 * residuals.norm_squared(),
            residuals,
            jacobian,
        })
    }

    /// Residuals and dr/dz at z.
    pub(super) fn at(&self, z: &[f64]) -> Option<(Evaluation, DMatrix<f64>)> {
        let (values, d) = self.map.values(z);
        let evaluation = self.evaluate(values)?;
        let p = z.len();
        let m = DMatrix::from_fn(p, p, |i, j| d[i][j]);
        let jz = &evaluation.jacobian * m;
        Some((evaluation, jz))
    }
}
