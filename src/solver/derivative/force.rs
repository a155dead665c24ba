//! The derivatives of the contact force at given times. Along one field, with the tangents
//! dtheta, dOmega and dE0 (`chain`), the poles' dq and dR (`coefficients`) and the cut
//! weights' dc:
//!
//! ```text
//! dF = (E0/Omega) [ (dE0/E0 - dOmega/Omega) G + sum_i dG/dtheta_i dtheta_i + G'(tau) t dOmega ]
//! dG/dtheta = sum_k w_k Re((dR_k + R_k tau dq_k) e^{q_k tau}) + sum_j dc_j e^{-s_j tau}
//! ```

use super::chain::{theta_of, Tangent};
use super::coefficients::Coefficients;
use super::dual::{Dual, B1, B2, GAMMA, THETA, XI, ZERO};
use crate::domain::Field as Parameter;
use crate::domain::Scenario;
use crate::solver::decay::decay;
use crate::solver::solution::{Jet, Solution, NEGLIGIBLE_DECAY};
use num_complex::Complex64;

/// The derivatives of one pole term.
#[derive(Debug, Clone)]
pub(super) struct PoleDerivative {
    pub(super) q: Complex64,
    pub(super) residue: Complex64,
    pub(super) weight: f64,
    pub(super) dq: [Complex64; THETA],
    pub(super) dresidue: [Complex64; THETA],
}

/// Exact derivatives of a solution's contact force with respect to the request fields.
#[derive(Debug, Clone)]
pub struct ForceDerivatives<'a> {
    pub(super) solution: &'a Solution,
    pub(super) poles: Vec<PoleDerivative>,
    /// dc_j / dtheta for the cut rule's coefficients.
    pub(super) cut: Vec<[f64; THETA]>,
    /// Tangents of every parameter, in [`Parameter::ALL`]'s order; `None` where the force has no
    /// derivative.
    tangents: Vec<Option<Tangent>>,
}

impl Solution {
    /// The exact derivatives of this solution's force; `scenario` must be the one solved.
    pub fn derivatives<'a>(&'a self, scenario: &Scenario) -> ForceDerivatives<'a> {
        let (values, _, _) = theta_of(scenario, None);
        let theta = values.map(|r| r.v);
        let reduced = self.transform.b1 == self.transform.b2;
        let spring = self.transform.a == self.transform.c;
        let coefficients = Coefficients::new(&theta, reduced);
        let mut poles: Vec<PoleDerivative> = self
            .terms
            .iter()
            .map(|term| {
                let (d, d_q, _) = coefficients.at(Dual::constant(term.q));
                let mut dq = [ZERO; THETA];
                for (k, x) in dq.iter_mut().enumerate() {
                    *x = -d.d[k] / d_q.v;
                }
                let (_, d_q, m) = coefficients.at(Dual { v: term.q, d: dq });
                let residue = m / d_q;
                let mut dresidue = residue.d;
                if term.weight == 1.0 {
                    // A real pole stays real.
                    for x in &mut dresidue {
                        x.im = 0.0;
                    }
                    for x in &mut dq {
                        x.im = 0.0;
                    }
                }
                PoleDerivative {
                    q: term.q,
                    residue: term.residue,
                    weight: term.weight,
                    dq,
                    dresidue,
                }
            })
            .collect();
        if reduced && self.transform.b1 > 0.0 {
            // The pole q = -b of the antisymmetric derivative, on the cut (`coefficients`;
            // rigid bodies, b = 0, have no such change).
            let mut dresidue = [ZERO; THETA];
            dresidue[B2] = Complex64::new(coefficients.antisymmetric_residue(), 0.0);
            poles.push(PoleDerivative {
                q: Complex64::new(-self.transform.b1, 0.0),
                residue: ZERO,
                weight: 1.0,
                dq: [ZERO; THETA],
                dresidue,
            });
        }
        let mut cut: Vec<[f64; THETA]> = self
            .cut
            .s
            .iter()
            .zip(&self.cut.c)
            .map(|(&s, &c)| {
                let h = coefficients.cut_density(s.ln());
                let mut out = [0.0; THETA];
                if h.v.re != 0.0 {
                    for (k, x) in out.iter_mut().enumerate() {
                        *x = c * h.d[k].re / h.v.re;
                    }
                }
                out
            })
            .collect();
        for window in &self.cut.windows {
            for (node, row) in coefficients.window_derivative(window) {
                // The rule's nodes are ascending.
                if let Ok(j) = self.cut.s.binary_search_by(|s| s.total_cmp(&node)) {
                    cut[j] = row;
                }
            }
        }
        let tangents = Parameter::ALL
            .iter()
            .map(|&p| {
                scenario.get(p)?;
                let (theta, omega, e0) = theta_of(scenario, Some(p));
                let mut tangent = Tangent {
                    theta: theta.map(|r| r.d),
                    omega: omega.d,
                    e0: e0.d,
                };
                if reduced {
                    // (db1, db2) = the common change (B1) plus the antisymmetric one (B2).
                    let (d1, d2) = (tangent.theta[B1], tangent.theta[B2]);
                    tangent.theta[B1] = 0.5 * (d1 + d2);
                    tangent.theta[B2] = 0.5 * (d1 - d2);
                }
                let bound = (tangent.theta[GAMMA] != 0.0 && theta[GAMMA].v == 1.0)
                    || (tangent.theta[XI] != 0.0 && spring);
                (!bound && tangent.theta.iter().all(|v| v.is_finite())).then_some(tangent)
            })
            .collect();
        ForceDerivatives {
            solution: self,
            poles,
            cut,
            tangents,
        }
    }
}

/// Sum of a_j b_j in eight lane-wise partial sums, so that the loop vectorises.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut lanes = [0.0f64; LANES];
    let whole = a.len().min(b.len()) / LANES * LANES;
    for (a, b) in a[..whole]
        .chunks_exact(LANES)
        .zip(b[..whole].chunks_exact(LANES))
    {
        for lane in 0..LANES {
            lanes[lane] += a[lane] * b[lane];
        }
    }
    let tail: f64 = a[whole..].iter().zip(&b[whole..]).map(|(a, b)| a * b).sum();
    lanes.iter().sum::<f64>() + tail
}

impl ForceDerivatives<'_> {
    /// dG/dtheta at scaled time tau.
    fn theta_gradient(&self, tau: f64) -> [f64; THETA] {
        let mut out = [0.0; THETA];
        for pole in &self.poles {
            let e = (pole.q * tau).exp() * pole.weight;
            let shift = pole.residue * tau;
            for (k, o) in out.iter_mut().enumerate() {
                *o += ((pole.dresidue[k] + shift * pole.dq[k]) * e).re;
            }
        }
        let s = &self.solution.cut.s;
        let active = s.partition_point(|&s| s * tau <= NEGLIGIBLE_DECAY);
        for (s, dc) in s[..active].iter().zip(&self.cut) {
            let e = decay(s * tau);
            for (o, d) in out.iter_mut().zip(dc) {
                *o += d * e;
            }
        }
        out
    }

    /// dF(t)/dp (N per unit of p) of the model force (without the contact-end cut-off) at
    /// each time, for each parameter (outer index); `None` for a parameter where the force has
    /// no derivative (see the module's documentation).
    pub fn model_force(&self, parameters: &[Parameter], times: &[f64]) -> Vec<Option<Vec<f64>>> {
        let tangents: Vec<Option<Tangent>> = parameters.iter().map(|&p| self.tangent(p)).collect();
        let mut out: Vec<Option<Vec<f64>>> = tangents
            .iter()
            .map(|t| t.map(|_| Vec::with_capacity(times.len())))
            .collect();
        let solution = self.solution;
        let e0 = solution.force_scale * solution.omega;
        for &t in times {
            let tau = t * solution.omega;
            let (jet, gradient) = if t > 0.0 {
                (solution.jet(tau), self.theta_gradient(tau))
            } else {
                (
                    Jet {
                        value: 0.0,
                        slope: 0.0,
                        curvature: 0.0,
                    },
                    [0.0; THETA],
                )
            };
            for (tangent, column) in tangents.iter().zip(&mut out) {
                if let (Some(tangent), Some(column)) = (tangent, column) {
                    let value = (tangent.e0 / e0 - tangent.omega / solution.omega) * jet.value
                        + tangent.along(&gradient)
                        + jet.slope * t * tangent.omega;
                    column.push(value * solution.force_scale);
                }
            }
        }
        out
    }

    /// Like [`Self::model_force`], for the contact force: zero at t <= 0 and from
    /// `contact_end` on (the end moves, but F vanishes there, so F stays differentiable).
    pub fn contact_force(
        &self,
        parameters: &[Parameter],
        times: &[f64],
        contact_end: Option<f64>,
    ) -> Vec<Option<Vec<f64>>> {
        let mut out = self.model_force(parameters, times);
        if let Some(end) = contact_end {
            for column in out.iter_mut().flatten() {
                for (value, &t) in column.iter_mut().zip(times) {
                    if t >= end {
                        *value = 0.0;
                    }
                }
            }
        }
        out
    }

    /// The contact force (N, zero at t <= 0 and from `contact_end` on) at each time, and its
    /// derivative along each parameter (as [`Self::contact_force`]), in one pass over the
    /// terms per time: what a fit's residuals and Jacobian need.
    pub fn force_and_gradient(
        &self,
        parameters: &[Parameter],
        times: &[f64],
        contact_end: Option<f64>,
    ) -> (Vec<f64>, Vec<Option<Vec<f64>>>) {
        let solution = self.solution;
        let omega = solution.omega;
        let e0 = solution.force_scale * omega;
        let tangents: Vec<Option<Tangent>> = parameters.iter().map(|&p| self.tangent(p)).collect();
        let live: Vec<Tangent> = tangents.iter().flatten().copied().collect();
        let p = live.len();
        // Per parameter, its weight on each cut node: contiguous, so that the sums over the
        // nodes are dot products with one buffer of decays, which vectorise.
        let cut_columns: Vec<Vec<f64>> = live
            .iter()
            .map(|t| self.cut.iter().map(|dc| t.along(dc)).collect())
            .collect();
        let poles: Vec<(Vec<Complex64>, Vec<Complex64>)> = self
            .poles
            .iter()
            .map(|pole| {
                let along = |d: &[Complex64; THETA]| -> Vec<Complex64> {
                    live.iter().map(|t| t.along(d)).collect()
                };
                (along(&pole.dresidue), along(&pole.dq))
            })
            .collect();
        let s = &solution.cut.s;
        let c = &solution.cut.c;
        let cs: Vec<f64> = s.iter().zip(c).map(|(s, c)| s * c).collect();
        // e^{-s_j tau} at the previous time times e^{-s_j omega dt} is the next time's when the
        // times are evenly spaced (a measured pulse usually is): one multiplication per node
        // instead of an exponential, refreshed directly every REFRESH times so that rounding
        // cannot accumulate. A step within 1e-13 of the time counts as the same step: the
        // decay's relative error from that is below s_j tau 1e-13.
        const REFRESH: usize = 16;
        let mut decays = vec![0.0; s.len()];
        let mut step_decays = vec![0.0; s.len()];
        let mut step = f64::NAN;
        let mut since_refresh = REFRESH;
        let mut previous = f64::NAN;
        let mut force = Vec::with_capacity(times.len());
        let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(times.len()); p];
        let mut gradient = vec![0.0; p];
        for &t in times {
            if t <= 0.0 || contact_end.is_some_and(|end| t >= end) {
                force.push(0.0);
                for column in &mut columns {
                    column.push(0.0);
                }
                since_refresh = REFRESH;
                previous = t;
                continue;
            }
            let tau = t * omega;
            let dt = t - previous;
            previous = t;
            let (mut value, mut slope) = (0.0, 0.0);
            gradient.iter_mut().for_each(|g| *g = 0.0);
            for (pole, (dr, dq)) in self.poles.iter().zip(&poles) {
                let e = (pole.q * tau).exp() * pole.weight;
                let re = pole.residue * e;
                value += re.re;
                slope += (re * pole.q).re;
                for i in 0..p {
                    gradient[i] += ((dr[i] + pole.residue * tau * dq[i]) * e).re;
                }
            }
            let active = s.partition_point(|&s| s * tau <= NEGLIGIBLE_DECAY);
            let e = &mut decays[..active];
            let same_step = (dt - step).abs() <= 1e-13 * t;
            if since_refresh < REFRESH && same_step {
                for (e, r) in e.iter_mut().zip(&step_decays[..active]) {
                    *e *= r;
                }
                since_refresh += 1;
            } else {
                for (e, s) in e.iter_mut().zip(&s[..active]) {
                    *e = decay(s * tau);
                }
                since_refresh = 0;
                if !same_step && dt > 0.0 {
                    step = dt;
                    for (r, s) in step_decays.iter_mut().zip(s) {
                        *r = decay(s * omega * dt);
                    }
                }
            }
            value += dot(&c[..active], e);
            slope -= dot(&cs[..active], e);
            for (g, column) in gradient.iter_mut().zip(&cut_columns) {
                *g += dot(&column[..active], e);
            }
            force.push(value * solution.force_scale);
            for (i, (t_i, column)) in live.iter().zip(&mut columns).enumerate() {
                let relative = t_i.e0 / e0 - t_i.omega / omega;
                column.push(
                    solution.force_scale * (relative * value + gradient[i] + slope * t * t_i.omega),
                );
            }
        }
        let mut columns = columns.into_iter();
        let out = tangents
            .iter()
            .map(|t| t.and_then(|_| columns.next()))
            .collect();
        (force, out)
    }

    pub(super) fn tangent(&self, parameter: Parameter) -> Option<Tangent> {
        let index = Parameter::ALL.iter().position(|&p| p == parameter)?;
        self.tangents[index]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Contact, Shell};

    fn scenario(contact: [f64; 5], impactor_radius: f64) -> Scenario {
        let head = Shell::new("head", 0.1, 0.006, 1200.0, 6e9, 0.22, 0.0).unwrap();
        let impactor =
            Shell::new("impactor", impactor_radius, 0.005, 1500.0, 7e9, 0.3, 8.0).unwrap();
        let [radius, e0, e_inf, gamma, tau_eps] = contact;
        let contact = Contact::new(radius, e0, e_inf, gamma, tau_eps).unwrap();
        Scenario::new(head, impactor, contact).unwrap()
    }

    /// Central differences of the solver's model force, step `relative` of the value (or of 1
    /// for the velocities).
    fn central(s: &Scenario, p: Parameter, times: &[f64], relative: f64) -> Vec<f64> {
        let x = s.get(p).unwrap();
        let step = relative * if x == 0.0 { 1.0 } else { x.abs() };
        let up = Solution::new(&s.with(p, x + step).unwrap()).unwrap();
        let down = Solution::new(&s.with(p, x - step).unwrap()).unwrap();
        times
            .iter()
            .map(|&t| (up.model_force(t) - down.model_force(t)) / (2.0 * step))
            .collect()
    }

    fn check(s: &Scenario, parameters: &[Parameter]) {
        let solution = Solution::new(s).unwrap();
        let summary = solution.summary().unwrap();
        let end = summary.contact_duration.unwrap_or(summary.horizon);
        let times: Vec<f64> = (1..40).map(|k| end * k as f64 / 40.0).collect();
        let derivatives = solution.derivatives(s);
        let exact = derivatives.model_force(parameters, &times);
        for (&p, exact) in parameters.iter().zip(exact) {
            let exact = exact.unwrap_or_else(|| panic!("{} has no derivative", p.path()));
            let numeric = central(s, p, &times, 1e-5);
            // Scale: the derivative's largest magnitude over the pulse.
            let size = numeric.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (e, n)) in exact.iter().zip(&numeric).enumerate() {
                assert!(
                    (e - n).abs() <= 1e-6 * size,
                    "{}: t = {}: exact {e}, central {n} (size {size})",
                    p.path(),
                    times[k]
                );
            }
        }
    }

    fn check_summary(s: &Scenario) {
        let solution = Solution::new(s).unwrap();
        let summary = solution.summary().unwrap();
        let derivatives = solution
            .derivatives(s)
            .summaries(s.model().fields(), &summary);
        for (&p, exact) in s.model().fields().iter().zip(derivatives) {
            let Some(exact) = exact else {
                assert!(p == Parameter::ContactGamma && s.contact().gamma() == 1.0);
                continue;
            };
            let x = s.get(p).unwrap();
            let step = 1e-5 * if x == 0.0 { 1.0 } else { x.abs() };
            let figures = |value: f64| {
                let s = s.with(p, value).unwrap();
                let summary = Solution::new(&s).unwrap().summary().unwrap();
                [
                    summary.peak_force,
                    summary.time_of_peak,
                    summary.contact_duration.unwrap(),
                    summary.impulse,
                ]
            };
            let (up, down) = (figures(x + step), figures(x - step));
            let central: Vec<f64> = (0..4).map(|k| (up[k] - down[k]) / (2.0 * step)).collect();
            let exact = [
                exact.peak_force,
                exact.time_of_peak,
                exact.contact_duration.unwrap(),
                exact.impulse,
            ];
            let base = [
                summary.peak_force,
                summary.time_of_peak,
                summary.contact_duration.unwrap(),
                summary.impulse,
            ];
            for k in 0..4 {
                // Against the figure's own scale: elasticities, d ln y / d ln x.
                let scale = base[k] / if x == 0.0 { 1.0 } else { x.abs() };
                assert!(
                    (exact[k] - central[k]).abs() <= 1e-6 * scale.abs().max(central[k].abs()),
                    "{} figure {k}: exact {}, central {} (scale {scale})",
                    p.path(),
                    exact[k],
                    central[k]
                );
            }
        }
    }

    #[test]
    fn evenly_spaced_times_give_the_forces_of_direct_evaluation() {
        // Even steps use the decay recurrence; a change of step, an uneven stretch and the
        // contact's end switch back to direct evaluation.
        let s = scenario([0.012, 5e9, 6e9, 0.6, 1e-6], 0.08);
        let solution = Solution::new(&s).unwrap();
        let end = solution.summary().unwrap().contact_duration;
        let last = end.unwrap();
        let mut times: Vec<f64> = (0..300).map(|k| k as f64 * last / 400.0).collect();
        times.extend((0..50).map(|k| 0.75 * last + (k * k) as f64 * last / 40_000.0));
        times.extend((1..120).map(|k| 0.82 * last + k as f64 * last / 500.0));
        let peak = times
            .iter()
            .map(|&t| solution.contact_force(t, end).abs())
            .fold(0.0, f64::max);
        let (force, _) =
            solution
                .derivatives(&s)
                .force_and_gradient(&[Parameter::ContactE0], &times, end);
        for (&t, f) in times.iter().zip(&force) {
            let direct = solution.contact_force(t, end);
            assert!((f - direct).abs() <= 1e-13 * peak, "{t}: {f} vs {direct}");
        }
    }

    #[test]
    fn the_one_pass_form_agrees_with_the_separate_ones() {
        let s = scenario([0.012, 5e9, 6e9, 0.6, 1e-6], 0.08);
        let solution = Solution::new(&s).unwrap();
        let end = solution.summary().unwrap().contact_duration;
        let times: Vec<f64> = (0..50).map(|k| k as f64 * 6e-8).collect();
        let derivatives = solution.derivatives(&s);
        let (force, gradient) = derivatives.force_and_gradient(s.model().fields(), &times, end);
        let separate = derivatives.contact_force(s.model().fields(), &times, end);
        for (k, &t) in times.iter().enumerate() {
            let f = solution.contact_force(t, end);
            assert!(
                (force[k] - f).abs() <= 1e-12 * f.abs().max(1.0),
                "{t}: {} vs {f}",
                force[k]
            );
        }
        for (one, other) in gradient.iter().zip(&separate) {
            let (one, other) = (one.as_ref().unwrap(), other.as_ref().unwrap());
            let size = other.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // The two sum the same terms in another order (projected per node, or per
            // component of theta and then projected); the components cancel to 1e-7 of their
            // size for some fields, so rounding differs at that level.
            for (a, b) in one.iter().zip(other) {
                assert!((a - b).abs() <= 1e-7 * size, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn summary_figures_match_central_differences() {
        check_summary(&scenario([0.012, 5e9, 6e9, 0.6, 1e-6], 0.08));
        check_summary(&scenario([0.01, 1e9, 6e9, 0.35, 3e-6], 0.08));
        check_summary(&scenario([0.012, 5e9, 6e9, 1.0, 1e-6], 0.08));
    }

    /// Equal shells (the reduced transform): every field, including the radius, density,
    /// Young's modulus, thickness and Poisson's ratio of one body alone, which move the two
    /// damping rates apart (the pole on the cut, `coefficients`).
    #[test]
    fn equal_bodies_match_central_differences_in_every_field() {
        for (contact, velocity) in [
            ([0.012, 5e9, 6e9, 0.6, 1e-6], 8.0),
            ([0.01, 1e9, 6e9, 0.35, 3e-6], 3.0),
        ] {
            let shell =
                |name: &str, v: f64| Shell::new(name, 0.08, 0.006, 1500.0, 6e9, 0.25, v).unwrap();
            let [radius, e0, e_inf, gamma, tau_eps] = contact;
            let s = Scenario::new(
                shell("head", 0.0),
                shell("impactor", velocity),
                Contact::new(radius, e0, e_inf, gamma, tau_eps).unwrap(),
            )
            .unwrap();
            let solution = Solution::new(&s).unwrap();
            assert_eq!(
                solution.transform.b1, solution.transform.b2,
                "not the reduced form"
            );
            check(&s, s.model().fields());
            check_summary(&s);
        }
    }

    #[test]
    fn fractional_contact_matches_central_differences() {
        let s = scenario([0.012, 5e9, 6e9, 0.6, 1e-6], 0.08);
        check(&s, s.model().fields());
    }

    #[test]
    fn strongly_relaxing_contact_matches_central_differences() {
        let s = scenario([0.01, 1e9, 6e9, 0.35, 3e-6], 0.08);
        check(&s, s.model().fields());
    }

    #[test]
    fn gamma_one_matches_central_differences_except_gamma() {
        let s = scenario([0.012, 5e9, 6e9, 1.0, 1e-6], 0.08);
        let solution = Solution::new(&s).unwrap();
        let all = solution
            .derivatives(&s)
            .model_force(s.model().fields(), &[1e-5]);
        let gamma = s
            .model()
            .fields()
            .iter()
            .position(|&p| p == Parameter::ContactGamma)
            .unwrap();
        assert!(all[gamma].is_none());
        let others: Vec<Parameter> = s
            .model()
            .fields()
            .iter()
            .copied()
            .filter(|&p| p != Parameter::ContactGamma)
            .collect();
        check(&s, &others);
    }

    /// A zero 7e-8 rad from the lip, near the head's damping rate (the cut rule gives it a
    /// window), which moves along the cut fast as the damping rates change: the window's rule
    /// must move with it (held fixed, it errs by 0.4 %).
    #[test]
    fn a_zero_in_a_window_at_the_lip_matches_central_differences() {
        let head = Shell::new(
            "head",
            0.0867083,
            0.0079022,
            1973.42,
            2077249918.48,
            0.2193335,
            0.69166,
        )
        .unwrap();
        let impactor = Shell::new(
            "impactor",
            0.0675938,
            0.0064177,
            2484.43,
            2486035776.44,
            0.2683455,
            2.65518,
        )
        .unwrap();
        let contact = Contact::new(
            0.0195209,
            1861209196.86,
            8505196784.44,
            0.5418938,
            1.3346778e-7,
        )
        .unwrap();
        let s = Scenario::new(head, impactor, contact).unwrap();
        let solution = Solution::new(&s).unwrap();
        assert_eq!(
            solution.cut.windows.len(),
            1,
            "the scenario no longer has a window"
        );
        check(&s, s.model().fields());
        check_summary(&s);
        // The one-pass form carries the window's rows as well.
        let times: Vec<f64> = (1..60).map(|k| 1e-7 * k as f64).collect();
        let separate = solution
            .derivatives(&s)
            .contact_force(s.model().fields(), &times, None);
        let (_, together) =
            solution
                .derivatives(&s)
                .force_and_gradient(s.model().fields(), &times, None);
        for (a, b) in separate.iter().zip(&together) {
            let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
            let size = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * size, "{x} against {y}");
            }
        }
    }
}
