//! `POST /fit` and `head-impact fit`: the contact law's parameters identified from a measured
//! force pulse by Levenberg-Marquardt, with their uncertainty (see [`crate::contract::fit`]).
//!
//! # Method
//!
//! Residuals r_i = (F(t_i; theta) - y_i) / sigma_i (sigma_i = 1 when no sigma is given). The
//! search runs in unbounded coordinates z that keep the contract's bounds by construction:
//!
//! ```text
//! e_inf = e^z                 (e0 fixed: e_inf = e0 / logistic(z))
//! e0    = e_inf logistic(z)   (0 < e0 <= e_inf)
//! gamma = logistic(z)         (0 < gamma < 1)
//! tau_eps = e^z,  radius = R_min logistic(z)   (R_min: the smaller shell radius)
//! ```
//!
//! The Jacobian dF/dtheta is exact ([`crate::solver::derivative`]); dtheta/dz is analytic.
//! Steps solve (J^T J + lambda diag J^T J) dz = -J^T r (Cholesky, nalgebra), lambda by
//! Nielsen's rule. A field whose start is omitted is started from a small grid (gamma in
//! 0.3, 0.6, 0.9; tau_eps in decades around 1/Omega; e_inf from the initial slope
//! F'(0+) = e_inf (V02 - V01); e0 at 0.3 and 0.8 of e_inf; radius at 0.3, 0.6, 0.9 of R_min);
//! the three starts of lowest cost are refined and the best end point is kept. A refinement
//! from given starts that ends in a degenerate corner (a logistic coordinate beyond 15) or
//! does not converge is followed by one from the grid's best start, unless a sigma was given
//! and the end point's chi-square is below its 0.999 quantile: then the corner explains the
//! data to within their noise, and is the answer (a parameter the data cannot fix runs off to
//! its bound, which `identifiable` reports). A fit evaluates the residuals and Jacobian at most
//! [`MAX_EVALUATIONS`] times over all its starts; when that is spent, the best point so far
//! is the answer with `converged: false`.
//!
//! # Uncertainty
//!
//! At the end point, with u the per-field scale (ln of e0, e_inf, tau_eps; logit of gamma and
//! of radius / R_min) and J_u = dr/du: C_u = (J_u^T J_u)^-1 s^2, s^2 = 1 when sigma is given,
//! else sum r_i^2 / (n - p). standard_error = |dtheta/du| sqrt(C_u,ii) (the delta method);
//! the correlation is C_u's. The covariance interval u +- t_{0.975, n-p} sqrt(C_u,ii), mapped
//! back, is where the search for the profile-likelihood interval starts: at each end the field
//! is held and the other fitted fields re-fitted, until the cost has risen by t^2 s^2 / 2
//! (`profile_interval`; these re-fits come on top of [`MAX_EVALUATIONS`], and all of one
//! fit's together stop where the fit's evaluations reach twice it). Under 1 % noise,
//! over 100 scenarios, the covariance intervals covered the truth for 77 to 95 % of the
//! identifiable pairs depending on the test's seeds; the profile ones for 87 to 100 %
//! (docs/fit.md).
//!
//! A parameter is identifiable, and its interval is the profile's, when J_u (columns scaled to
//! unit length) has no singular value below 1e-9 of the largest with a component of that
//! parameter above 0.1, the covariance interval's half-width in u is below ln 10 (within a
//! factor 10 either way), and the profile's ends are found, each within ln 10 in u, before the
//! evaluations run out. Otherwise the covariance interval is given, and `identifiable` is
//! false.

use super::impact::impact;
use crate::contract::answer::ImpactResponse;
use crate::contract::fit::{FitCase, FitField, FitRequest, FitResponse, FittedParameter};
use crate::contract::impact::ContactParameters;
use crate::contract::{Contract, Problem};
use crate::domain::{Contact, ImpactCase, OutputSpec, Scenario};
use crate::service::sampling::inverse_normal_cdf;
use crate::solver::derivative::Parameter;
use crate::solver::{Solution, SolveError};
use nalgebra::{DMatrix, DVector};

/// Iterations of one refinement at most.
const MAX_ITERATIONS: usize = 200;
/// Evaluations (residuals and Jacobian) of one fit's search at most, over all its starts; its
/// profile intervals may take as many again. The bound on a fit's time: each evaluation is
/// one solve and one pass over the measured times.
pub const MAX_EVALUATIONS: usize = 300;
/// Largest change of one search coordinate in one step.
const MAX_STEP: f64 = 2.0;
/// A logistic coordinate beyond this is at its bound (e0 / e_inf or gamma within 3e-7 of 0
/// or 1): the search ran into a degenerate corner, and the grid is tried as well.
const SATURATED: f64 = 15.0;
/// Starts refined when some starts are omitted.
const REFINED_STARTS: usize = 3;
/// Starts refined when the grid is tried after a given start ended in a corner.
const RETRY_STARTS: usize = 1;

/// The fitted contact fields as values, in a fixed order: radius, e0, e_inf, gamma, tau_eps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Values {
    radius: f64,
    e0: f64,
    e_inf: f64,
    gamma: f64,
    tau_eps: f64,
}

impl Values {
    fn of(contact: &Contact) -> Self {
        Self {
            radius: contact.radius(),
            e0: contact.e0(),
            e_inf: contact.e_inf(),
            gamma: contact.gamma(),
            tau_eps: contact.tau_eps(),
        }
    }
    fn get(&self, field: FitField) -> f64 {
        match field {
            FitField::Radius => self.radius,
            FitField::E0 => self.e0,
            FitField::EInf => self.e_inf,
            FitField::Gamma => self.gamma,
            FitField::TauEps => self.tau_eps,
        }
    }
    fn set(&mut self, field: FitField, value: f64) {
        match field {
            FitField::Radius => self.radius = value,
            FitField::E0 => self.e0 = value,
            FitField::EInf => self.e_inf = value,
            FitField::Gamma => self.gamma = value,
            FitField::TauEps => self.tau_eps = value,
        }
    }
}

fn logistic(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// The map between the search coordinates z (one per fitted field, in `fit` order) and the
/// contact values.
struct Map {
    fit: Vec<FitField>,
    fixed: Values,
    /// The smaller shell radius.
    r_max: f64,
}

impl Map {
    fn has(&self, field: FitField) -> bool {
        self.fit.contains(&field)
    }

    /// Values and dvalue_f/dz_j (rows in the order of `fit`, columns of z).
    fn values(&self, z: &[f64]) -> (Values, Vec<Vec<f64>>) {
        let p = self.fit.len();
        let index = |f: FitField| self.fit.iter().position(|&g| g == f);
        let mut v = self.fixed;
        let mut d = vec![vec![0.0; p]; p];
        if let Some(i) = index(FitField::Radius) {
            let l = logistic(z[i]);
            v.radius = self.r_max * l;
            d[i][i] = v.radius * (1.0 - l);
        }
        if let Some(i) = index(FitField::Gamma) {
            let l = logistic(z[i]);
            v.gamma = l;
            d[i][i] = l * (1.0 - l);
        }
        if let Some(i) = index(FitField::TauEps) {
            v.tau_eps = z[i].exp();
            d[i][i] = v.tau_eps;
        }
        match (index(FitField::E0), index(FitField::EInf)) {
            (Some(i), Some(j)) => {
                v.e_inf = z[j].exp();
                d[j][j] = v.e_inf;
                let l = logistic(z[i]);
                v.e0 = v.e_inf * l;
                d[i][i] = v.e0 * (1.0 - l);
                d[i][j] = v.e0;
            }
            (Some(i), None) => {
                let l = logistic(z[i]);
                v.e0 = v.e_inf * l;
                d[i][i] = v.e0 * (1.0 - l);
            }
            (None, Some(j)) => {
                let l = logistic(z[j]);
                v.e_inf = v.e0 / l;
                d[j][j] = -v.e_inf * (1.0 - l);
            }
            (None, None) => {}
        }
        (v, d)
    }

    /// z of values (the inverse of [`Map::values`]).
    fn coordinates(&self, v: &Values) -> Vec<f64> {
        self.fit
            .iter()
            .map(|&f| match f {
                FitField::Radius => logit(v.radius / self.r_max),
                FitField::Gamma => logit(v.gamma),
                FitField::TauEps => v.tau_eps.ln(),
                FitField::EInf if self.has(FitField::E0) => v.e_inf.ln(),
                FitField::EInf => logit(v.e0 / v.e_inf),
                FitField::E0 => logit(v.e0 / v.e_inf),
            })
            .collect()
    }
}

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
struct Search<'a> {
    case: &'a FitCase,
    map: Map,
    weights: &'a [f64],
    /// Evaluations allowed: [`MAX_EVALUATIONS`] for a fit's search; for one re-fit of a
    /// profile, [`PROFILE_EVALUATIONS`] or what is left of the fit's share for profiles.
    budget: usize,
    /// Evaluations so far, against `budget`.
    evaluations: std::cell::Cell<usize>,
}

/// One evaluation: residuals, and the Jacobian dF/dvalue (columns in `fit` order, unweighted).
struct Evaluation {
    values: Values,
    residuals: DVector<f64>,
    /// d r / d value (weighted).
    jacobian: DMatrix<f64>,
    cost: f64,
}

impl Search<'_> {
    fn exhausted(&self) -> bool {
        self.evaluations.get() >= self.budget
    }

    fn scenario(&self, v: &Values) -> Option<Scenario> {
        let base = self.case.case.scenario();
        let contact = Contact::new(v.radius, v.e0, v.e_inf, v.gamma, v.tau_eps).ok()?;
        Scenario::new(*base.head(), *base.impactor(), contact).ok()
    }

    /// Residuals and Jacobian at values `v`; `None` where the solver declines.
    fn evaluate(&self, v: Values) -> Option<Evaluation> {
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
    fn at(&self, z: &[f64]) -> Option<(Evaluation, DMatrix<f64>)> {
        let (values, d) = self.map.values(z);
        let evaluation = self.evaluate(values)?;
        let p = z.len();
        let m = DMatrix::from_fn(p, p, |i, j| d[i][j]);
        let jz = &evaluation.jacobian * m;
        Some((evaluation, jz))
    }
}

/// How one refinement ended.
struct Refined {
    evaluation: Evaluation,
    iterations: usize,
    converged: bool,
    termination: &'static str,
}

/// Levenberg-Marquardt from z.
fn refine(problem: &Search<'_>, start: Vec<f64>) -> Option<Refined> {
    let mut z = start;
    let (mut current, mut jz) = problem.at(&z)?;
    let p = z.len();
    let mut lambda: Option<f64> = None;
    let mut nu = 2.0;
    for iteration in 1..=MAX_ITERATIONS {
        if problem.exhausted() {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: false,
                termination: "the evaluation budget of the fit was spent",
            });
        }
        let a = jz.transpose() * &jz;
        let g = jz.transpose() * &current.residuals;
        let scale = a.diagonal().max().max(f64::MIN_POSITIVE);
        let lam = *lambda.get_or_insert(1e-3 * scale);
        if current.cost == 0.0 || g.amax() == 0.0 {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: true,
                termination: "the residuals vanish",
            });
        }
        let mut damped = a.clone();
        for i in 0..p {
            damped[(i, i)] += lam * a[(i, i)].max(1e-12 * scale);
        }
        let Some(cholesky) = damped.cholesky() else {
            lambda = Some(lam * nu);
            nu *= 2.0;
            continue;
        };
        let mut step = cholesky.solve(&(-&g));
        // At most a factor e^2 per step in any coordinate: a far jump lands in a degenerate
        // region (e0 -> 0, gamma -> 0) more often than near the minimum.
        let longest = step.amax();
        if longest > MAX_STEP {
            step *= MAX_STEP / longest;
        }
        let size = z.iter().map(|v| v.abs()).fold(1.0f64, f64::max);
        if step.amax() <= 1e-12 * size {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: true,
                termination: "the step fell below 1e-12 of the parameters",
            });
        }
        let trial: Vec<f64> = z.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
        let predicted = -(step.dot(&g) + 0.5 * step.dot(&(&a * &step)));
        match problem.at(&trial) {
            Some((next, next_jz)) if next.cost < current.cost => {
                let actual = current.cost - next.cost;
                let rho = if predicted > 0.0 {
                    actual / predicted
                } else {
                    1.0
                };
                lambda = Some(lam * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3)));
                nu = 2.0;
                let small = actual <= 1e-15 * current.cost;
                let small_step = step.amax() <= 1e-10 * size;
                z = trial;
                current = next;
                jz = next_jz;
                if small && small_step {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: true,
                        termination: "the cost stopped decreasing (relative change below 1e-15)",
                    });
                }
            }
            _ => {
                // A failed step that promised nothing above rounding: a minimum, without
                // raising lambda a dozen more times (ten evaluations of the benchmark's 115).
                if predicted <= 1e-12 * current.cost.max(f64::MIN_POSITIVE) {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: true,
                        termination: "no step decreases the cost further (a minimum to rounding)",
                    });
                }
                lambda = Some(lam * nu);
                nu *= 2.0;
                if lam > 1e20 * scale.max(1.0) {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: false,
                        termination: "no step decreases the cost (the search stalled)",
                    });
                }
            }
        }
    }
    Some(Refined {
        evaluation: current,
        iterations: MAX_ITERATIONS,
        converged: false,
        termination: "the iteration limit (200) was reached",
    })
}

/// The starting values: the given ones, and a grid over each omitted one.
fn starts(case: &FitCase, map: &Map) -> Vec<Values> {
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
        let closing = base.impactor().velocity() - base.head().velocity();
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
                .and_then(|c| Scenario::new(*base.head(), *base.impactor(), c).ok())
                .map(|s| {
                    let d = s.derived();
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

/// The chi-square distribution's 0.999 quantile with `dof` degrees of freedom
/// (Wilson-Hilferty: within 2 % of tables for dof >= 3, slightly above them).
fn chi_square_999(dof: f64) -> f64 {
    let z = inverse_normal_cdf(0.999);
    let k = 2.0 / (9.0 * dof.max(1.0));
    dof * (1.0 - k + z * k.sqrt()).powi(3)
}

/// Student's t quantile at probability 0.975 with `dof` degrees of freedom (Cornish-Fisher
/// expansion about the normal quantile, exact enough for a 95 % interval when dof >= 3).
fn t_975(dof: usize) -> f64 {
    let z = inverse_normal_cdf(0.975);
    let n = dof.max(1) as f64;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * n)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n * n * n)
}

/// Parses, validates and fits one request body: the exact bytes of a 200 answer of
/// `POST /fit`, or the problem it would answer. This is `head-impact fit`.
///
/// # Errors
/// The [`Problem`] of a malformed (400) or invalid (422) body, or of a solver refusal (422).
pub fn fit_body(body: &[u8], contract: &Contract) -> Result<Vec<u8>, Problem> {
    let case = FitRequest::from_json_slice(body, &contract.validator, contract.limits.max_times)?;
    let response = fit(&case)?;
    serde_json::to_vec(&response).map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the answer");
        Problem::internal()
    })
}

/// Fits a validated request.
///
/// # Errors
/// [`SolveError`] when the solver declines every starting point, or the fitted scenario's
/// answer cannot be computed.
pub fn fit(case: &FitCase) -> Result<FitResponse, SolveError> {
    let base = case.case.scenario();
    let map = Map {
        fit: case.fit.clone(),
        fixed: Values::of(base.contact()),
        r_max: base.head().radius().min(base.impactor().radius()),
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
        evaluations: std::cell::Cell::new(0),
    };
    let mut best = refine_from(&problem, starts(case, &problem.map), REFINED_STARTS);
    // From given starts, an end in a degenerate corner (or no convergence): try the grid too.
    // A corner is the answer, not a trap, when the end point explains the data to within the
    // stated noise: its chi-square is below its 0.999 quantile.
    let dof = (case.time.len() - case.fit.len()) as f64;
    let within_noise =
        |r: &Refined| case.sigma.is_some() && 2.0 * r.evaluation.cost <= chi_square_999(dof);
    let cornered = |r: &Refined| {
        let z = problem.map.coordinates(&r.evaluation.values);
        !r.converged
            || !within_noise(r)
                && problem.map.fit.iter().zip(&z).any(|(f, z)| {
                    matches!(
                        f,
                        FitField::E0 | FitField::EInf | FitField::Gamma | FitField::Radius
                    ) && (z.abs() > SATURATED || !z.is_finite())
                })
    };
    if case.given.iter().all(|g| *g) && best.as_ref().is_none_or(|(r, _)| cornered(r)) {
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
    let (best, iterations) = best.ok_or(SolveError::Accuracy(
        "contact force at every starting point of the fit",
    ))?;
    answer(case, &problem, best, iterations)
}

/// Refines the cheapest of `candidates` (`refined` of them when there are several) and keeps
/// the best end point, with the iterations of all refinements.
fn refine_from(
    problem: &Search<'_>,
    candidates: Vec<Values>,
    refined: usize,
) -> Option<(Refined, usize)> {
    let mut scored: Vec<(f64, Vec<f64>)> = candidates
        .iter()
        .filter_map(|v| {
            let z = problem.map.coordinates(v);
            let (values, _) = problem.map.values(&z);
            problem.evaluate(values).map(|e| (e.cost, z))
        })
        .collect();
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
    let n = case.time.len();
    let p = case.fit.len();
    let dof = n - p;
    let residual: Vec<f64> = fitted
        .history
        .force
        .iter()
        .zip(&case.force)
        .map(|(f, y)| f - y)
        .collect();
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
    let scenario = Scenario::new(*base.head(), *base.impactor(), contact)
        .map_err(|_| SolveError::NonFinite("fitted scenario"))?;
    let request = ImpactCase::new(scenario, OutputSpec::Times(case.time.clone()))
        .with_head_mass(case.case.head_mass());
    impact(&request)
}

/// The per-field scale u of the uncertainty: ln of e0, e_inf, tau_eps; logit of gamma and of
/// radius / R_min.
fn to_u(f: FitField, v: f64, r_max: f64) -> f64 {
    match f {
        FitField::Gamma => logit(v),
        FitField::Radius => logit(v / r_max),
        _ => v.ln(),
    }
}

fn from_u(f: FitField, u: f64, r_max: f64) -> f64 {
    match f {
        FitField::Gamma => logistic(u),
        FitField::Radius => r_max * logistic(u),
        _ => u.exp(),
    }
}

/// Evaluations one re-fit of a profile may take: the other fields from a nearby start.
const PROFILE_EVALUATIONS: usize = 30;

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
/// (t^2 s^2 / 2). `None` where a re-fit fails, finds a lower cost than the fit (the fit is not
/// the minimum), or the end lies beyond ln 10 in u (the data do not bound the field).
fn profile_interval(
    problem: &Search<'_>,
    at: &Evaluation,
    i: usize,
    reach: f64,
    c: &DMatrix<f64>,
    rise: f64,
) -> Option<[f64; 2]> {
    let fit = &problem.map.fit;
    let r_max = problem.map.r_max;
    let held = fit[i];
    let others: Vec<FitField> = fit.iter().copied().filter(|&g| g != held).collect();
    let u_held = to_u(held, at.values.get(held), r_max);
    // The cost's rise with field i held at offset `d`, the re-fit started from `start`, and
    // the re-fit's end.
    let profile_at = |d: f64, start: &Values| -> Option<(f64, Values)> {
        let mut fixed = *start;
        fixed.set(held, from_u(held, u_held + d, r_max));
        // Every profile of one fit draws on the fit's own counter, up to twice its budget.
        let left = (2 * MAX_EVALUATIONS).saturating_sub(problem.evaluations.get());
        if left == 0 {
            return None;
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
            evaluations: std::cell::Cell::new(0),
        };
        let spent = || {
            problem
                .evaluations
                .set(problem.evaluations.get() + profile.evaluations.get())
        };
        if others.is_empty() {
            let rise = profile.evaluate(fixed).map(|e| (e.cost - at.cost, fixed));
            spent();
            return rise;
        }
        // A start outside the contract's domain (e0 > e_inf on the path): the fit's own.
        let mut fallback = at.values;
        fallback.set(held, fixed.get(held));
        let z = [fixed, fallback]
            .into_iter()
            .map(|v| profile.map.coordinates(&v))
            .find(|z| z.iter().all(|x| x.is_finite()))?;
        let refined = refine(&profile, z);
        spent();
        let refined = refined?;
        refined
            .converged
            .then_some((refined.evaluation.cost - at.cost, refined.evaluation.values))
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
                return None;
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
                return None;
            }
            start = end_values;
        }
        *end = sign * found?;
    }
    Some(ends)
}

struct Uncertainty {
    standard_error: Vec<Option<f64>>,
    interval: Vec<Option<[f64; 2]>>,
    identifiable: Vec<bool>,
    correlation: Vec<Vec<Option<f64>>>,
}

/// Covariance, intervals and identifiability at the end point (see the module's notes).
fn uncertainty(problem: &Search<'_>, at: &Evaluation) -> Uncertainty {
    let fit = &problem.map.fit;
    let p = fit.len();
    let n = at.residuals.len();
    let r_max = problem.map.r_max;
    // dvalue/du per field; the map to u and back is `to_u` and `from_u`.
    let value = |f: FitField| at.values.get(f);
    let slope = |f: FitField| match f {
        FitField::Gamma => value(f) * (1.0 - value(f)),
        FitField::Radius => value(f) * (1.0 - value(f) / r_max),
        _ => value(f),
    };
    let back = |f: FitField, u: f64| from_u(f, u, r_max);
    let ju = DMatrix::from_fn(n, p, |i, j| at.jacobian[(i, j)] * slope(fit[j]));
    let dof = n - p;
    let s2 = if problem.case.sigma.is_some() {
        1.0
    } else {
        2.0 * at.cost / dof as f64
    };
    // Column scaling for the rank test.
    let norms: Vec<f64> = (0..p).map(|j| ju.column(j).norm()).collect();
    let singular_of: Vec<bool> = norms.iter().map(|v| v.is_nan() || *v <= 0.0).collect();
    let scaled = DMatrix::from_fn(n, p, |i, j| {
        if norms[j] > 0.0 {
            ju[(i, j)] / norms[j]
        } else {
            0.0
        }
    });
    let svd = scaled.svd(true, true);
    let mut rank_deficient = vec![false; p];
    if let Some(vt) = &svd.v_t {
        let largest = svd.singular_values.max();
        for (k, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma.is_nan() || sigma <= 1e-9 * largest {
                for (j, flag) in rank_deficient.iter_mut().enumerate() {
                    if vt[(k, j)].abs() > 0.1 {
                        *flag = true;
                    }
                }
            }
        }
    }
    // C_u = (J_u^T J_u)^-1 s^2 by the pseudo-inverse of the scaled SVD.
    let covariance = svd.pseudo_inverse(1e-12).ok().map(|pinv| {
        let scaled_cov = &pinv * pinv.transpose();
        DMatrix::from_fn(p, p, |i, j| {
            if norms[i] > 0.0 && norms[j] > 0.0 {
                scaled_cov[(i, j)] / (norms[i] * norms[j]) * s2
            } else {
                f64::NAN
            }
        })
    });
    let t = t_975(dof);
    let mut out = Uncertainty {
        standard_error: vec![None; p],
        interval: vec![None; p],
        identifiable: vec![false; p],
        correlation: vec![vec![None; p]; p],
    };
    let Some(c) = covariance else {
        return out;
    };
    for (i, &f) in fit.iter().enumerate() {
        let singular = rank_deficient[i] || singular_of[i];
        let se_u = c[(i, i)].sqrt();
        if singular || !se_u.is_finite() {
            continue;
        }
        let u = to_u(f, value(f), r_max);
        out.standard_error[i] = Some(slope(f).abs() * se_u);
        let (low, high) = (back(f, u - t * se_u), back(f, u + t * se_u));
        if low.is_finite() && high.is_finite() {
            out.interval[i] = Some([low.min(high), low.max(high)]);
            let profile = (t * se_u < std::f64::consts::LN_10)
                .then(|| profile_interval(problem, at, i, t * se_u, &c, 0.5 * t * t * s2))
                .flatten();
            if let Some([below, above]) = profile {
                let (low, high) = (back(f, u + below), back(f, u + above));
                out.interval[i] = Some([low.min(high), low.max(high)]);
                out.identifiable[i] = true;
            }
        }
        for j in 0..p {
            let r = c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt();
            out.correlation[i][j] =
                (r.is_finite() && !rank_deficient[j]).then_some(r.clamp(-1.0, 1.0));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_t_quantile_matches_tables() {
        // Student's t, 0.975: 10 -> 2.228139, 30 -> 2.042272, 200 -> 1.971896.
        for (dof, expected) in [(10, 2.228139), (30, 2.042272), (200, 1.971896)] {
            assert!(
                (t_975(dof) - expected).abs() < 2e-3,
                "{dof}: {}",
                t_975(dof)
            );
        }
    }

    #[test]
    fn the_chi_square_quantile_matches_tables() {
        // chi-square, 0.999: 3 -> 16.266, 10 -> 29.588, 30 -> 59.703, 100 -> 149.449.
        for (dof, expected) in [
            (3.0, 16.266),
            (10.0, 29.588),
            (30.0, 59.703),
            (100.0, 149.449),
        ] {
            let q = chi_square_999(dof);
            assert!((q / expected - 1.0).abs() < 2e-2, "{dof}: {q}");
        }
    }

    #[test]
    fn the_map_inverts_and_keeps_bounds() {
        let map = Map {
            fit: vec![
                FitField::E0,
                FitField::EInf,
                FitField::Gamma,
                FitField::TauEps,
            ],
            fixed: Values {
                radius: 0.01,
                e0: 5e9,
                e_inf: 6e9,
                gamma: 0.6,
                tau_eps: 1e-6,
            },
            r_max: 0.08,
        };
        let z = map.coordinates(&map.fixed);
        let (v, _) = map.values(&z);
        for f in &map.fit {
            assert!((v.get(*f) / map.fixed.get(*f) - 1.0).abs() < 1e-12);
        }
        let (far, _) = map.values(&[40.0, 3.0, 40.0, -50.0]);
        assert!(far.e0 <= far.e_inf && far.gamma <= 1.0 && far.tau_eps > 0.0);
    }
}
