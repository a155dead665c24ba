//! Root locus: the poles of F_bar as tau_eps (or the paper's zeta) varies, joined into
//! branches, and the intervals of the parameter where the motion is aperiodic.
//!
//! ```text
//! physical form:      f_hat of (37) for a scenario, tau_eps swept; poles in 1/s
//! dimensionless (103): p*^(2+g) + zeta p*^2 + B* p*^(1+g) + B* zeta p* + p*^g + xi zeta = 0
//!                     p* = p / Omega_inf, zeta = (tau_eps Omega_inf)^(-g), xi = E0 / E_inf
//!                     (equal bodies; it is (37) divided by p + B with b1 = b2 = B*,
//!                     W0_1 + W0_2 = xi and (tau_eps Omega)^g = 1 / zeta in scaled units)
//! limits:             zeta -> infinity: p*^2 + B* p* + xi = 0 (104); zeta -> 0: p*^2 + B* p* + 1 = 0 (105)
//! ```
//!
//! Aperiodic: no pole off the real axis. For gamma = 1 (a polynomial, no cut) the oscillating
//! pair meets the real axis in a double root and splits into two real poles; the signed measure
//!
//! ```text
//! g = min over complex poles of (Im p)^2              (> 0: an oscillating pair exists)
//! g = -min over pairs of real poles of (p_i - p_j)^2 / 4   (no complex pole)
//! ```
//!
//! (divided by |p|^2 of the pair) is continuous through the double root, so the ends of an
//! aperiodic interval are found by bisection on g, and an interval narrower than the grid step
//! by minimising g (golden section) wherever the samples of g have a local minimum. For
//! gamma < 1 a pair leaves the principal sheet through the cut instead; there the condition
//! "no complex pole on the principal sheet" is bisected between samples where it changes, and
//! an interval that opens and closes between two samples is not seen.

use super::error::SolveError;
use super::roots;
use super::transform::Transform;
use num_complex::Complex64;

/// One swept family of transforms: the transform at a parameter value, and the factor that
/// turns its scaled zeros into the reported unit (Omega for 1/s, 1 for p*).
pub(crate) trait Family {
    /// The scaled transform at `value` of the swept parameter.
    fn at(&self, value: f64) -> Transform;
    /// Scaled zeros times this are reported.
    fn unit(&self) -> f64;
}

/// The dimensionless equal-body form (103).
#[derive(Debug, Clone, Copy)]
pub struct Dimensionless {
    pub b_star: f64,
    pub xi: f64,
    pub gamma: f64,
}

impl Family for Dimensionless {
    fn at(&self, zeta: f64) -> Transform {
        // (tau_eps Omega)^g = 1 / zeta.
        let scaled_tau_eps = zeta.powf(-1.0 / self.gamma);
        Transform::new(
            self.b_star,
            self.b_star,
            0.5 * self.xi,
            0.5 * self.xi,
            0.0,
            1.0,
            self.gamma,
            self.xi,
            scaled_tau_eps,
        )
    }
    fn unit(&self) -> f64 {
        1.0
    }
}

/// A physical scenario with tau_eps swept.
#[derive(Debug, Clone, Copy)]
pub struct Physical {
    scenario: crate::domain::Scenario,
    omega: f64,
}

impl Physical {
    /// The family of `scenario` with its tau_eps replaced by the swept value.
    pub fn new(scenario: &crate::domain::Scenario) -> Self {
        let (_, omega) = super::solution::scaled_transform(scenario, scenario.contact().tau_eps());
        Self {
            scenario: *scenario,
            omega,
        }
    }
}

impl Family for Physical {
    fn at(&self, tau_eps: f64) -> Transform {
        super::solution::scaled_transform(&self.scenario, tau_eps).0
    }
    fn unit(&self) -> f64 {
        self.omega
    }
}

/// Poles of the reduced f_hat on the principal sheet (scaled), conjugates included.
fn scaled_poles(t: &Transform) -> Result<Vec<Complex64>, SolveError> {
    let mut poles = Vec::new();
    if t.gamma == 1.0 || t.a == t.c {
        let (f, _) = t.polynomial_form();
        poles = roots::polynomial_roots(&f)?;
    } else {
        let zeros = roots::fractional_zeros(t)?;
        for u in zeros
            .upper
            .iter()
            .chain(zeros.on_cut.iter().filter(|u| u.im < std::f64::consts::PI))
        {
            let q = u.exp();
            poles.push(q);
            poles.push(q.conj());
        }
    }
    poles.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(poles)
}

/// Poles (reported unit) at one parameter value.
pub(crate) fn poles_at(family: &impl Family, value: f64) -> Result<Vec<Complex64>, SolveError> {
    let unit = family.unit();
    Ok(scaled_poles(&family.at(value))?
        .into_iter()
        .map(|p| p * unit)
        .collect())
}

/// The signed aperiodicity measure g of the module docs (> 0: oscillating).
fn oscillation_measure(poles: &[Complex64]) -> f64 {
    let complex: Vec<&Complex64> = poles.iter().filter(|p| p.im != 0.0).collect();
    if !complex.is_empty() {
        return complex
            .iter()
            .map(|p| (p.im / p.norm()).powi(2))
            .fold(f64::INFINITY, f64::min);
    }
    let mut closest = f64::INFINITY;
    for (i, a) in poles.iter().enumerate() {
        for b in &poles[i + 1..] {
            let gap = (a.re - b.re) / (a.norm() + b.norm());
            closest = closest.min(gap * gap);
        }
    }
    if closest.is_finite() {
        -closest
    } else {
        // A single real pole, or none: nothing oscillates.
        -1.0
    }
}

/// One point of the locus.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub value: f64,
    pub poles: Vec<Complex64>,
}

/// A continuous branch: (index of the step, pole).
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub points: Vec<(usize, Complex64)>,
}

/// A root locus over log-spaced parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct Locus {
    pub steps: Vec<Step>,
    pub branches: Vec<Branch>,
    /// (from, to) in the swept parameter.
    pub aperiodic: Vec<(f64, f64)>,
}

/// The locus of `family` at `points` log-spaced values from `min` to `max` (both included).
/// `stopped` is asked before each value: once it answers true, the locus is given up.
///
/// # Errors
/// [`SolveError`] if the poles cannot be counted and located at some value;
/// [`SolveError::Cancelled`] once `stopped`.
pub(crate) fn locus(
    family: &impl Family,
    min: f64,
    max: f64,
    points: usize,
    stopped: &dyn Fn() -> bool,
) -> Result<Locus, SolveError> {
    let (ln_min, ln_max) = (min.ln(), max.ln());
    let at = |k: usize| {
        if k + 1 == points {
            max
        } else if k == 0 {
            min
        } else {
            (ln_min + (ln_max - ln_min) * k as f64 / (points - 1) as f64).exp()
        }
    };
    let mut steps = Vec::with_capacity(points);
    for k in 0..points {
        if stopped() {
            return Err(SolveError::Cancelled);
        }
        let value = at(k);
        steps.push(Step {
            value,
            poles: poles_at(family, value)?,
        });
    }
    let branches = join_branches(&steps);
    let aperiodic = aperiodic_intervals(family, &steps)?;
    Ok(Locus {
        steps,
        branches,
        aperiodic,
    })
}

/// Matches each pole to the nearest open branch end of the previous step (closest pairs
/// first); poles left over start new branches.
fn join_branches(steps: &[Step]) -> Vec<Branch> {
    let mut branches: Vec<Branch> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    for (k, step) in steps.iter().enumerate() {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (i, p) in step.poles.iter().enumerate() {
            for (j, &b) in open.iter().enumerate() {
                let last = branches[b].points.last().expect("a branch has a point").1;
                pairs.push(((p - last).norm(), i, j));
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut pole_used = vec![false; step.poles.len()];
        let mut end_used = vec![false; open.len()];
        let mut next_open = Vec::new();
        for (_, i, j) in pairs {
            if !pole_used[i] && !end_used[j] {
                pole_used[i] = true;
                end_used[j] = true;
                branches[open[j]].points.push((k, step.poles[i]));
                next_open.push(open[j]);
            }
        }
        for (i, p) in step.poles.iter().enumerate() {
            if !pole_used[i] {
                branches.push(Branch {
                    points: vec![(k, *p)],
                });
                next_open.push(branches.len() - 1);
            }
        }
        open = next_open;
    }
    branches
}

/// Bisection (in ln value) for the change of sign of `g` between `lo` and `hi`.
fn bisect(
    g: &impl Fn(f64) -> Result<f64, SolveError>,
    mut lo: f64,
    mut hi: f64,
    g_lo: f64,
) -> Result<f64, SolveError> {
    let positive_lo = g_lo > 0.0;
    for _ in 0..200 {
        let mid = (0.5 * (lo.ln() + hi.ln())).exp();
        if mid <= lo || mid >= hi {
            break;
        }
        if (g(mid)? > 0.0) == positive_lo {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

fn aperiodic_intervals(
    family: &impl Family,
    steps: &[Step],
) -> Result<Vec<(f64, f64)>, SolveError> {
    let continuous = family.at(steps[0].value).gamma == 1.0;
    // gamma < 1 has no measure continuous through the change: only its sign.
    let indicator = |poles: &[Complex64]| {
        if continuous {
            oscillation_measure(poles)
        } else if poles.iter().any(|p| p.im != 0.0) {
            1.0
        } else {
            -1.0
        }
    };
    let measure =
        |value: f64| -> Result<f64, SolveError> { Ok(indicator(&poles_at(family, value)?)) };
    let g: Vec<f64> = steps.iter().map(|s| indicator(&s.poles)).collect();
    // Sign changes between samples, plus the hidden ones: a local minimum of g > 0 whose
    // true minimum (golden section over the two neighbouring steps) is negative.
    let mut changes: Vec<f64> = Vec::new();
    for k in 1..steps.len() {
        if (g[k - 1] > 0.0) != (g[k] > 0.0) {
            changes.push(bisect(
                &measure,
                steps[k - 1].value,
                steps[k].value,
                g[k - 1],
            )?);
        }
    }
    if continuous {
        for k in 1..steps.len().saturating_sub(1) {
            if g[k] > 0.0 && g[k] <= g[k - 1] && g[k] <= g[k + 1] {
                let (lo, hi) = (steps[k - 1].value, steps[k + 1].value);
                let (at, lowest) = golden_minimum(&measure, lo, hi)?;
                if lowest <= 0.0 {
                    changes.push(bisect(&measure, lo, at, g[k - 1])?);
                    changes.push(bisect(&measure, at, hi, lowest)?);
                }
            }
        }
    }
    changes.sort_by(f64::total_cmp);
    changes.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs());
    // Walk the sorted boundaries; the state at the first step says where we start.
    let mut intervals = Vec::new();
    let mut inside = g[0] <= 0.0;
    let mut from = steps[0].value;
    for &c in &changes {
        if inside {
            intervals.push((from, c));
        } else {
            from = c;
        }
        inside = !inside;
    }
    if inside {
        intervals.push((from, steps[steps.len() - 1].value));
    }
    Ok(intervals)
}

/// The minimum of `g` on [lo, hi] (in ln value) by golden section: (where, value).
fn golden_minimum(
    g: &impl Fn(f64) -> Result<f64, SolveError>,
    lo: f64,
    hi: f64,
) -> Result<(f64, f64), SolveError> {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut gc, mut gd) = (g(c.exp())?, g(d.exp())?);
    for _ in 0..100 {
        if gc.min(gd) <= 0.0 || (b - a) <= 1e-13 * (1.0 + a.abs()) {
            break;
        }
        if gc < gd {
            b = d;
            d = c;
            gd = gc;
            c = b - ratio * (b - a);
            gc = g(c.exp())?;
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + ratio * (b - a);
            gd = g(d.exp())?;
        }
    }
    Ok(if gc < gd {
        (c.exp(), gc)
    } else {
        (d.exp(), gd)
    })
}
