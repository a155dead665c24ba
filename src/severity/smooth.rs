//! HIC windows of a differentiable pulse, refined from a piecewise-linear first guess.
//!
//! At an interior maximum of H(t1, t2) = D m^2.5 (D = t2 - t1, m = I / D, I = int_t1^t2 a):
//!
//! ```text
//! g1 = a(t1) - 0.6 m = 0,   g2 = a(t2) - 0.6 m = 0
//! dm/dt1 = (m - a(t1)) / D,   dm/dt2 = (a(t2) - m) / D
//! J = [ a'(t1) - 0.6 (m - a1)/D     -0.6 (a2 - m)/D        ]
//!     [ -0.6 (m - a1)/D             a'(t2) - 0.6 (a2 - m)/D ]
//! ```
//!
//! solved by Newton's method. With an active constraint one equation remains: on
//! t2 - t1 = L, a(t1 + L) - a(t1) = 0; with t1 (t2) held at the start (end) of the record,
//! g2 = 0 (g1 = 0). A Newton result replaces the first guess only if it stays within two
//! resolution steps of it and H there is not smaller; the value is always H of the smooth
//! pulse, with its own integral.

use super::HicWindow;

/// A differentiable acceleration (g) on a time span (s).
pub trait SmoothPulse {
    /// (start, end) of the record (s).
    fn span(&self) -> (f64, f64);
    /// a(t) (g).
    fn acceleration(&self, t: f64) -> f64;
    /// da/dt (g/s).
    fn acceleration_rate(&self, t: f64) -> f64;
    /// int_t1^t2 a dt (g s).
    fn integral(&self, t1: f64, t2: f64) -> f64;
    /// (a(t), da/dt), for pulses that get both more cheaply together.
    fn acceleration_and_rate(&self, t: f64) -> (f64, f64) {
        (self.acceleration(t), self.acceleration_rate(t))
    }
    /// ((a, da/dt) at t1, (a, da/dt) at t2, int_t1^t2 a dt), for pulses that get the three
    /// more cheaply together.
    fn window(&self, t1: f64, t2: f64) -> ((f64, f64), (f64, f64), f64) {
        (
            self.acceleration_and_rate(t1),
            self.acceleration_and_rate(t2),
            self.integral(t1, t2),
        )
    }
}

/// H(t1, t2) of a smooth pulse (0 when the mean is not positive).
pub fn hic_of_window(pulse: &impl SmoothPulse, t1: f64, t2: f64) -> f64 {
    let duration = t2 - t1;
    if duration <= 0.0 {
        return 0.0;
    }
    hic_of_integral(duration, pulse.integral(t1, t2))
}

/// H of a window of `duration` (s, positive) over which a integrates to `integral`.
fn hic_of_integral(duration: f64, integral: f64) -> f64 {
    if integral <= 0.0 {
        return 0.0;
    }
    let mean = integral / duration;
    // m^2.5 as m^2 sqrt(m): a third of powf's time, within an ulp of it.
    duration * mean * mean * mean.sqrt()
}

/// Which constraints hold at a window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Active {
    None,
    Start,
    End,
    Length,
    Fixed,
}

/// Refines `guess` (the HIC window of a piecewise-linear resampling with step `resolution`)
/// on the smooth pulse, for windows of at most `limit` (s).
pub fn refine_hic(
    pulse: &impl SmoothPulse,
    guess: HicWindow,
    limit: f64,
    resolution: f64,
) -> HicWindow {
    let (start, end) = pulse.span();
    let (t1, t2) = (guess.t1, guess.t2);
    let at_start = t1 - start <= 1e-9 * resolution;
    let at_end = end - t2 <= 1e-9 * resolution;
    let at_length = limit - (t2 - t1) <= 1e-9 * limit;
    let active = match (at_start, at_end, at_length) {
        (false, false, false) => Active::None,
        (true, false, false) => Active::Start,
        (false, true, false) => Active::End,
        (false, false, true) => Active::Length,
        _ => Active::Fixed,
    };
    if t2 <= t1 {
        return HicWindow { value: 0.0, t1, t2 };
    }
    // The guess's own value comes from the first Newton evaluation's integral: one pass of the
    // solver fewer than integrating the guess apart.
    let mut evaluation = pulse.window(t1, t2);
    let first = HicWindow {
        value: hic_of_integral(t2 - t1, evaluation.2),
        t1,
        t2,
    };
    if first.value <= 0.0 {
        return first;
    }
    let reach = 2.0 * resolution;
    let inside = |a: f64, b: f64| {
        (a - t1).abs() <= reach
            && (b - t2).abs() <= reach
            && a >= start
            && b <= end
            && b > a
            && b - a <= limit * (1.0 + 1e-12)
    };
    let mut x = (t1, t2);
    let mut converged = false;
    for _ in 0..50 {
        let (a, b) = x;
        let d = b - a;
        let ((a1, r1), (a2, r2), integral) = evaluation;
        let mean = integral / d;
        let step = match active {
            Active::Fixed => break,
            Active::None => {
                let g = (a1 - 0.6 * mean, a2 - 0.6 * mean);
                let j11 = r1 - 0.6 * (mean - a1) / d;
                let j12 = -0.6 * (a2 - mean) / d;
                let j21 = -0.6 * (mean - a1) / d;
                let j22 = r2 - 0.6 * (a2 - mean) / d;
                let det = j11 * j22 - j12 * j21;
                if det == 0.0 || !det.is_finite() {
                    break;
                }
                ((g.0 * j22 - g.1 * j12) / det, (j11 * g.1 - j21 * g.0) / det)
            }
            Active::Start => {
                let g = a2 - 0.6 * mean;
                let dg = r2 - 0.6 * (a2 - mean) / d;
                (0.0, g / dg)
            }
            Active::End => {
                let g = a1 - 0.6 * mean;
                let dg = r1 - 0.6 * (mean - a1) / d;
                (g / dg, 0.0)
            }
            Active::Length => {
                let (a_end, r_end) = pulse.acceleration_and_rate(a + limit);
                let g = a_end - a1;
                let dg = r_end - r1;
                let s = g / dg;
                (s, s)
            }
        };
        if !(step.0.is_finite() && step.1.is_finite()) {
            break;
        }
        let next = match active {
            Active::Length => (a - step.0, a - step.0 + limit),
            _ => (a - step.0, b - step.1),
        };
        if !inside(next.0, next.1) {
            break;
        }
        x = next;
        if step.0.abs().max(step.1.abs()) <= 1e-15 * (end - start).max(d) {
            converged = true;
            break;
        }
        evaluation = pulse.window(x.0, x.1);
    }
    if !converged {
        return first;
    }
    let value = hic_of_window(pulse, x.0, x.1);
    if value >= first.value {
        HicWindow {
            value,
            t1: x.0,
            t2: x.1,
        }
    } else {
        first
    }
}

/// Composite Simpson rule for int max(v, 0)^2.5 over uniformly spaced samples (`step` s); the
/// sample count must be odd (an even number of intervals) for the rule, otherwise the last
/// interval is added by the trapezoidal rule.
pub fn simpson_gadd(step: f64, values: &[f64]) -> f64 {
    let f = |v: f64| {
        let v = v.max(0.0);
        v * v * v.sqrt()
    };
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let intervals = if (n - 1).is_multiple_of(2) {
        n - 1
    } else {
        n - 2
    };
    let mut sum = 0.0;
    for k in (0..intervals).step_by(2) {
        sum += f(values[k]) + 4.0 * f(values[k + 1]) + f(values[k + 2]);
    }
    let mut total = sum * step / 3.0;
    if intervals < n - 1 {
        total += 0.5 * step * (f(values[n - 2]) + f(values[n - 1]));
    }
    total
}
