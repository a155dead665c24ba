//! The least-squares problem of one fit or profile re-fit: its data, weights and fixed
//! fields, its evaluation budget, and the residuals and Jacobian at a point.

use super::map::{Map, Values};
use crate::contract::fit::{FitCase, FitField};
use crate::domain::{Contact, Scenario};
use crate::solver::derivative::Parameter;
use crate::solver::Solution;
use nalgebra::{DMatrix, DVector};

/// Evaluations (residuals and Jacobian) of one fit's search at most, over all its starts; its
/// profile intervals may take as many again. The bound on a fit's time: each evaluation is
/// one solve and one pass over the measured times.
pub const MAX_EVALUATIONS: usize = 300;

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
    /// Evaluations so far, against `budget`.
    pub(super) evaluations: std::cell::Cell<usize>,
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
    pub(super) fn exhausted(&self) -> bool {
        self.evaluations.get() >= self.budget
    }

    fn scenario(&self, v: &Values) -> Option<Scenario> {
        let base = self.case.case.scenario();
        let contact = Contact::new(v.radius, v.e0, v.e_inf, v.gamma, v.tau_eps).ok()?;
        Scenario::new(*base.head(), *base.impactor(), contact).ok()
    }

    /// Residuals and Jacobian at values `v`; `None` where the solver declines.
    pub(super) fn evaluate(&self, v: Values) -> Option<Evaluation> {
        self.evaluations.set(self.evaluations.get() + 1);
        let scenario = self.scenario(&v)?;
        let solution = Solution::new(&scenario).ok()?;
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
