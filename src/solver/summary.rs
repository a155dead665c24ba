//! The summary figures of the contact: the peak force and its time, the contact duration and
//! the impulse.
//!
//! A scan of G on an even grid up to the horizon tau = 200 finds the first sample with G <= 0
//! after tau = 0 and the largest sample before it; safeguarded Newton iterations refine them,
//! on G for the end of the contact T and on G' for the peak. The impulse is
//!
//! ```text
//! int_0^T F dt = (E0 / Omega^2) int_0^{Omega T} G(tau) dtau
//! ```

use super::error::SolveError;
use super::solution::Solution;

/// Summary figures of the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Largest force on [0, contact_duration] (N).
    pub peak_force: f64,
    /// Time of the peak (s).
    pub time_of_peak: f64,
    /// First zero crossing after t = 0 (s), if within the horizon.
    pub contact_duration: Option<f64>,
    /// Integral of F over the contact (N s).
    pub impulse: f64,
    /// Time up to which the end of the contact was sought (s).
    pub horizon: f64,
}

/// Horizon in scaled time.
const HORIZON: f64 = 200.0;

impl Solution {
    /// Summary figures: peak, its time, the contact duration and the impulse.
    ///
    /// # Errors
    /// [`SolveError::NonFinite`] if any figure is not finite; [`SolveError::Accuracy`] if the
    /// peak is not positive (the force is lost in rounding).
    pub fn summary(&self) -> Result<Summary, SolveError> {
        let oscillation = self
            .terms
            .iter()
            .map(|t| t.q.im.abs())
            .fold(0.0f64, f64::max);
        let step = (0.1f64)
            .min(0.3 / oscillation.max(1e-300))
            .max(HORIZON / 20_000.0);
        let count = (HORIZON / step).ceil() as usize + 1;
        let mut values: Vec<f64> = Vec::new();
        let mut crossing = None;
        for (k, value) in self.scaled_grid(step, count, false).enumerate() {
            values.push(value);
            if k > 0 && value <= 0.0 {
                crossing = Some(k);
                break;
            }
        }
        let contact_end = crossing.map(|k| {
            // Start from the secant through the bracketing samples.
            let (before, after) = (values[k - 1], values[k]);
            let start = (k as f64 - 1.0 + before / (before - after)) * step;
            self.refine_zero((k - 1) as f64 * step, k as f64 * step, start)
        });
        let end = contact_end.unwrap_or((count - 1) as f64 * step);
        let inside = crossing.unwrap_or(values.len());
        let best = (0..inside).fold(0, |b, k| if values[k] > values[b] { k } else { b });
        let (peak_tau, peak_value) = self.refine_peak(&values, best, step, end);
        let summary = Summary {
            peak_force: peak_value * self.force_scale,
            time_of_peak: peak_tau / self.omega,
            contact_duration: contact_end.map(|tau| tau / self.omega),
            impulse: self.integral(end) * self.force_scale / self.omega,
            horizon: HORIZON / self.omega,
        };
        if ![
            summary.peak_force,
            summary.time_of_peak,
            summary.impulse,
            summary.horizon,
        ]
        .iter()
        .all(|v| v.is_finite())
            || summary.contact_duration.is_some_and(|v| !v.is_finite())
        {
            return Err(SolveError::NonFinite("summary figure"));
        }
        // F rises from 0 with slope E_inf dV > 0, so a peak <= 0 is cancellation, not physics
        // (as for wave speeds near 1e48 m/s, where the force is rounding noise).
        if summary.peak_force <= 0.0 {
            return Err(SolveError::Accuracy("peak force"));
        }
        Ok(summary)
    }

    /// The zero of G in [lo, hi], where G(lo) > 0 >= G(hi), from `start`.
    fn refine_zero(&self, lo: f64, hi: f64, start: f64) -> f64 {
        bracketed_newton(lo, hi, start.clamp(lo, hi), |tau| {
            let jet = self.jet(tau);
            (jet.value, jet.slope)
        })
    }

    /// The maximum of G near sample `best` of the scan (`values` at k * step), no later than
    /// `end`: Newton on G' from the vertex of the parabola through the three samples.
    fn refine_peak(&self, values: &[f64], best: usize, step: f64, end: f64) -> (f64, f64) {
        let sample = (best as f64 * step, values[best]);
        let lo = (best.saturating_sub(1) as f64 * step).min(end);
        let hi = ((best + 1) as f64 * step).min(end);
        let interior = best > 0
            && best + 1 < values.len()
            && values[best] >= values[best - 1]
            && values[best] >= values[best + 1];
        let bracketed = interior || {
            let slope_lo = self.jet(lo).slope;
            let slope_hi = self.jet(hi).slope;
            slope_lo > 0.0 && slope_hi < 0.0
        };
        if !bracketed {
            // No interior stationary point in the bracket: the maximum is at a sample or an end.
            let candidates = [sample, (hi, self.jet(hi).value), (lo, self.jet(lo).value)];
            return candidates
                .into_iter()
                .fold(sample, |b, c| if c.1 > b.1 { c } else { b });
        }
        let start = if interior {
            let (left, right) = (values[best - 1], values[best + 1]);
            let bend = left - 2.0 * values[best] + right;
            let offset = if bend < 0.0 {
                0.5 * (left - right) / bend
            } else {
                0.0
            };
            sample.0 + offset.clamp(-1.0, 1.0) * step
        } else {
            sample.0
        };
        // The value at the last Newton iterate: G' = 0 there, so G is flat to second order.
        let last_value = std::cell::Cell::new(sample.1);
        let tau = bracketed_newton(lo, hi, start.clamp(lo, hi), |tau| {
            let jet = self.jet(tau);
            last_value.set(jet.value);
            (jet.slope, jet.curvature)
        });
        let value = last_value.get();
        if value >= sample.1 {
            (tau, value)
        } else {
            sample
        }
    }
}

/// The root of f in [lo, hi], where f(lo) > 0 >= f(hi), by Newton steps that fall back to
/// bisection whenever they would leave the shrinking bracket; `f` returns (f, f').
fn bracketed_newton(mut lo: f64, mut hi: f64, start: f64, f: impl Fn(f64) -> (f64, f64)) -> f64 {
    let mut x = start;
    for _ in 0..100 {
        let (value, slope) = f(x);
        if value > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let step = value / slope;
        // Converged: the Newton step is below rounding (it may round back onto x itself, which
        // is also the bracket's end, so test it before the bracket).
        if step.abs() <= 4.0 * f64::EPSILON * x.abs() {
            return x - step;
        }
        let newton = x - step;
        let next = if newton > lo && newton < hi && newton.is_finite() {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            return next;
        }
        x = next;
    }
    x
}
