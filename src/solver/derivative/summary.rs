//! The derivatives of the summary figures, from G, G', G'' and their theta-gradients at the
//! peak t_p and at the end of the contact T, where F' = 0 and F = 0:
//!
//! ```text
//! d peak = dF(t_p),   d t_p = -dF'(t_p) / F''(t_p),   d T = -dF(T) / F'(T),   d impulse = int_0^T dF dt
//! ```
//!
//! Without an end of contact the impulse is over [0, 200 / Omega], whose moving end adds
//! F(200 / Omega) d(200 / Omega).

use super::chain::Tangent;
use super::dual::THETA;
use super::force::ForceDerivatives;
use crate::domain::Field as Parameter;
use crate::solver::decay::decay;
use crate::solver::solution::{Jet, NEGLIGIBLE_DECAY};
use crate::solver::summary::Summary;

/// The derivatives of the summary figures along one parameter, per unit of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SummaryDerivatives {
    /// d peak_force (N): dF at the time of the peak (where F' = 0).
    pub peak_force: f64,
    /// d time_of_peak (s): -dF' / F'' there.
    pub time_of_peak: f64,
    /// d contact_duration (s): -dF / F' at the end; `None` when the contact does not end.
    pub contact_duration: Option<f64>,
    /// d impulse (N s): the integral of dF over the contact (F vanishes at its end).
    pub impulse: f64,
}

/// The parameter-independent part of the derivatives at one time ([`ForceDerivatives::probe`]).
struct Probe {
    t: f64,
    jet: Jet,
    gradient: [[f64; THETA]; 3],
    integral: f64,
}

impl ForceDerivatives<'_> {
    /// dG/dtheta, dG'/dtheta and d(int_0^tau G)/dtheta at scaled time tau > 0.
    fn theta_jet(&self, tau: f64) -> [[f64; THETA]; 3] {
        let mut out = [[0.0; THETA]; 3];
        for pole in &self.poles {
            let e = (pole.q * tau).exp() * pole.weight;
            let (q, r) = (pole.q, pole.residue);
            // int_0^tau e^{q s} ds = (e^{q tau} - 1) / q.
            let grown = ((pole.q * tau).exp() - 1.0) / q * pole.weight;
            for (k, (&dr, &dq)) in pole.dresidue.iter().zip(&pole.dq).enumerate() {
                out[0][k] += ((dr + r * tau * dq) * e).re;
                out[1][k] += ((dr * q + r * dq + r * q * tau * dq) * e).re;
                out[2][k] += (dr * grown + r * (e * tau - grown) / q * dq).re;
            }
        }
        let s = &self.solution.cut.s;
        let active = s.partition_point(|&s| s * tau <= NEGLIGIBLE_DECAY);
        for (j, (s, dc)) in s.iter().zip(&self.cut).enumerate() {
            let e = if j < active { decay(s * tau) } else { 0.0 };
            for (k, &d) in dc.iter().enumerate() {
                out[0][k] += d * e;
                out[1][k] -= d * s * e;
                out[2][k] += d * (1.0 - e) / s;
            }
        }
        out
    }

    /// What the derivatives at time t > 0 need whatever the parameter: G's jet, the rows of
    /// [`Self::theta_jet`] and the integral of G from 0 (the expensive part: a pass over the
    /// terms and nodes; each parameter then costs a few dot products of length 9).
    fn probe(&self, t: f64) -> Probe {
        let tau = t * self.solution.omega;
        Probe {
            t,
            jet: self.solution.jet(tau),
            gradient: self.theta_jet(tau),
            integral: self.solution.integral_between(0.0, tau),
        }
    }

    /// Derivatives along `tangent` at a probe's time: (dF, dF', d int_0^t F dt), in N, N/s and
    /// N s per unit of the parameter.
    fn at(&self, tangent: &Tangent, probe: &Probe) -> [f64; 3] {
        let solution = self.solution;
        let omega = solution.omega;
        let e0 = solution.force_scale * omega;
        let (t, jet, gradient) = (probe.t, probe.jet, &probe.gradient);
        let relative = tangent.e0 / e0 - tangent.omega / omega;
        let force = solution.force_scale
            * (relative * jet.value + tangent.along(&gradient[0]) + jet.slope * t * tangent.omega);
        let rate = tangent.e0 * jet.slope
            + e0 * (tangent.along(&gradient[1]) + jet.curvature * t * tangent.omega);
        // int_0^t F = (E0 / Omega^2) H(Omega t).
        let scale = e0 / (omega * omega);
        let integral = scale
            * ((tangent.e0 / e0 - 2.0 * tangent.omega / omega) * probe.integral
                + tangent.along(&gradient[2])
                + jet.value * t * tangent.omega);
        [force, rate, integral]
    }

    /// The derivatives of the summary figures along each of `parameters` (see
    /// [`SummaryDerivatives`]); `None` where the force has no derivative along one.
    pub fn summaries(
        &self,
        parameters: &[Parameter],
        summary: &Summary,
    ) -> Vec<Option<SummaryDerivatives>> {
        let solution = self.solution;
        let omega = solution.omega;
        let e0 = solution.force_scale * omega;
        let peak = self.probe(summary.time_of_peak);
        let curvature = e0 * omega * peak.jet.curvature;
        let end = self.probe(summary.contact_duration.unwrap_or(summary.horizon));
        let end_slope = e0 * end.jet.slope;
        parameters
            .iter()
            .map(|&parameter| {
                let tangent = self.tangent(parameter)?;
                let [d_peak, d_rate, _] = self.at(&tangent, &peak);
                let [d_force, _, d_integral] = self.at(&tangent, &end);
                let (contact_duration, impulse) = match summary.contact_duration {
                    Some(_) => (Some(-d_force / end_slope), d_integral),
                    None => {
                        // Over [0, horizon], horizon = 200 / Omega.
                        let horizon = summary.horizon;
                        let d_horizon = -horizon / omega * tangent.omega;
                        (None, d_integral + solution.model_force(horizon) * d_horizon)
                    }
                };
                Some(SummaryDerivatives {
                    peak_force: d_peak,
                    time_of_peak: -d_rate / curvature,
                    contact_duration,
                    impulse,
                })
            })
            .collect()
    }

    /// d/dp of int_{t1}^{t2} F dt with the ends fixed (N s per unit of the parameter), for
    /// each of `parameters`; `None` where the force has no derivative along one.
    pub fn integrals(&self, parameters: &[Parameter], t1: f64, t2: f64) -> Vec<Option<f64>> {
        let probe = |t: f64| (t > 0.0).then(|| self.probe(t));
        let (first, second) = (probe(t1), probe(t2));
        let at = |tangent: &Tangent, probe: &Option<Probe>| {
            probe.as_ref().map_or(0.0, |p| self.at(tangent, p)[2])
        };
        parameters
            .iter()
            .map(|&parameter| {
                let tangent = self.tangent(parameter)?;
                Some(at(&tangent, &second) - at(&tangent, &first))
            })
            .collect()
    }
}
