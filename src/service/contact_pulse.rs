//! The criteria of the model's own pulse: a = F(t) / head_mass on the solver's continuous
//! contact force.
//!
//! ```text
//! a(t) = F(t) / (m_head g0)                     in g, F from solver::Solution::contact_force
//! a'(t) = F'(t) / (m_head g0)                   F' from Solution::model_force_and_rate
//! int_t1^t2 a dt                                exact, Solution::force_integral
//! ```
//!
//! The contact [0, T] (T = contact duration, or the search horizon if the contact does not
//! end) is resampled at [`RESAMPLING`] equally spaced times; the exact piecewise-linear HIC of
//! every `GUESS_STRIDE`-th of those samples (and the last) gives the windows, which
//! [`crate::severity::smooth::refine_hic`] then refines on F(t)
//! itself by the optimality condition a(t1) = a(t2) = 0.6 mean. GSI is the composite Simpson
//! rule on the resampling (the integrand max(a, 0)^2.5 is smooth inside the contact), the peak
//! is the solver's refined peak, and the 3 ms clip (defined only for contacts of 3 ms or more)
//! is taken on the resampling.

use crate::severity::smooth::{refine_hic, simpson_gadd, SmoothPulse};
use crate::severity::{Criteria, Peak, Pulse, HIC15_LIMIT, HIC36_LIMIT, STANDARD_GRAVITY};
use crate::solver::{Solution, SolveError, Summary};

/// Number of samples of the resampled contact.
pub const RESAMPLING: usize = crate::domain::OutputSpec::DEFAULT_SAMPLES;

/// Every this many samples of the resampling make the grid of the first HIC guess (17
/// samples: the exact search is O(n^2) on a pulse that fits in one window, and Newton on F(t)
/// does the rest).
const GUESS_STRIDE: usize = 16;

/// The rigid-head acceleration of a solved contact.
struct ContactPulse<'a> {
    solution: &'a Solution,
    contact_end: Option<f64>,
    end: f64,
    /// 1 / (m_head g0): g per newton.
    scale: f64,
}

impl SmoothPulse for ContactPulse<'_> {
    fn span(&self) -> (f64, f64) {
        (0.0, self.end)
    }
    fn acceleration(&self, t: f64) -> f64 {
        self.solution.contact_force(t, self.contact_end) * self.scale
    }
    fn acceleration_rate(&self, t: f64) -> f64 {
        if t <= 0.0 || self.contact_end.is_some_and(|end| t >= end) {
            return 0.0;
        }
        self.solution.model_force_rate(t) * self.scale
    }
    fn acceleration_and_rate(&self, t: f64) -> (f64, f64) {
        if t <= 0.0 || self.contact_end.is_some_and(|end| t >= end) {
            return (0.0, 0.0);
        }
        let (force, rate) = self.solution.model_force_and_rate(t);
        (force * self.scale, rate * self.scale)
    }
    fn integral(&self, t1: f64, t2: f64) -> f64 {
        self.solution.force_integral(t1, t2, self.contact_end) * self.scale
    }
    fn window(&self, t1: f64, t2: f64) -> ((f64, f64), (f64, f64), f64) {
        // Inside the contact the cut-offs do not apply: one pass of the solver gives all three.
        if t1 > 0.0 && t1 <= t2 && !matches!(self.contact_end, Some(end) if t2 >= end) {
            let w = self.solution.force_window(t1, t2);
            let scale = self.scale;
            return (
                (w.start.0 * scale, w.start.1 * scale),
                (w.end.0 * scale, w.end.1 * scale),
                w.integral * scale,
            );
        }
        (
            self.acceleration_and_rate(t1),
            self.acceleration_and_rate(t2),
            self.integral(t1, t2),
        )
    }
}

/// Every [`GUESS_STRIDE`]-th sample of `pulse`, and its last sample.
fn coarse(pulse: &Pulse) -> Result<Pulse, SolveError> {
    let keep = |v: &[f64]| -> Vec<f64> {
        let mut kept: Vec<f64> = v.iter().step_by(GUESS_STRIDE).copied().collect();
        if !(v.len() - 1).is_multiple_of(GUESS_STRIDE) {
            kept.extend(v.last());
        }
        kept
    };
    Pulse::new(keep(pulse.time()), keep(pulse.acceleration()))
        .map_err(|_| SolveError::NonFinite("rigid-head acceleration"))
}

/// Every criterion of a = F / `head_mass` (kg) over the contact of `solution`. `resampled`:
/// the force at [`RESAMPLING`] equally spaced times over the contact (both ends included),
/// when the caller has it already (the default history of `POST /impact` is exactly that).
///
/// # Errors
/// [`SolveError::NonFinite`] if the resampled force is not finite.
pub fn rigid_head_criteria(
    solution: &Solution,
    summary: &Summary,
    head_mass: f64,
    resampled: Option<&[f64]>,
) -> Result<Criteria, SolveError> {
    let end = summary.contact_duration.unwrap_or(summary.horizon);
    let scale = 1.0 / (head_mass * STANDARD_GRAVITY);
    let step = end / (RESAMPLING - 1) as f64;
    let computed;
    let force = match resampled {
        Some(force) if force.len() == RESAMPLING => force,
        _ => {
            computed = solution.force_on_grid(step, RESAMPLING, summary.contact_duration);
            &computed[..]
        }
    };
    let time: Vec<f64> = (0..RESAMPLING)
        .map(|k| {
            if k + 1 == RESAMPLING {
                end
            } else {
                k as f64 * step
            }
        })
        .collect();
    let acceleration: Vec<f64> = force.iter().map(|f| f * scale).collect();
    if acceleration.iter().any(|a| !a.is_finite()) {
        return Err(SolveError::NonFinite("rigid-head acceleration"));
    }
    let pulse = Pulse::new(time, acceleration)
        .map_err(|_| SolveError::NonFinite("rigid-head acceleration"))?;
    let guess = coarse(&pulse)?;
    let guess15 = crate::severity::hic(&guess, HIC15_LIMIT);
    // A contact no longer than 15 ms has the same best window for both limits.
    let guess36 = if end <= HIC15_LIMIT {
        guess15
    } else {
        crate::severity::hic(&guess, HIC36_LIMIT)
    };
    let contact = ContactPulse {
        solution,
        contact_end: summary.contact_duration,
        end,
        scale,
    };
    let resolution = step * GUESS_STRIDE as f64;
    let hic15 = refine_hic(&contact, guess15, HIC15_LIMIT, resolution);
    let hic36 = if end <= HIC15_LIMIT {
        hic15
    } else {
        refine_hic(&contact, guess36, HIC36_LIMIT, resolution)
    };
    let criteria = Criteria {
        hic15,
        hic36,
        gsi: simpson_gadd(step, pulse.acceleration()),
        clip_3ms: crate::severity::clip::clip(
            pulse.time(),
            pulse.acceleration(),
            crate::severity::CLIP_DURATION,
        )
        .map(|(continuous, cumulative)| crate::severity::Clip {
            continuous,
            cumulative,
        }),
        peak: Peak {
            value: summary.peak_force * scale,
            time: summary.time_of_peak,
        },
    };
    let figures = [
        criteria.hic15.value,
        criteria.hic36.value,
        criteria.gsi,
        criteria.peak.value,
    ];
    if figures.iter().all(|v| v.is_finite()) {
        Ok(criteria)
    } else {
        Err(SolveError::NonFinite("injury criterion"))
    }
}
