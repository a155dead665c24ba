//! Contact force of two colliding fractionally damped spherical shells
//! (Rossikhin & Shitikova 2013, sections 4.1-4.3), by residues and a branch-cut integral.
//!
//! # Formula
//!
//! Equations of motion of the two contact domains, (28)-(30) with (26), and the contact law (31):
//!
//! ```text
//! u1'' + B1 u1' =  F / m1,   u1(0) = 0, u1'(0) = V01
//! u2'' + B2 u2' = -F / m2,   u2(0) = 0, u2'(0) = V02
//! F + tau_eps^g D^g F = E0 (du + tau_sig^g D^g du),   du = u2 - u1
//! ```
//!
//! Laplace transform, (35)-(37) (the expanded form (36) of the paper lacks the term
//! B1 B2 p^(1+g); (37) is used as is):
//!
//! ```text
//! F_bar(p) = E0 (1 + (p tau_sig)^g) [V02 (p + B1) - V01 (p + B2)] / f_hat(p)
//! f_hat(p) = p (p + B1)(p + B2)(1 + (p tau_eps)^g)
//!          + (1 + (p tau_sig)^g)(W0_2 (p + B1) + W0_1 (p + B2))
//! ```
//!
//! Inversion, (39)-(40): the zeros p_k of f_hat on the principal sheet |arg p| < pi, and the
//! integral along the upper lip of the cut on the negative real axis:
//!
//! ```text
//! F(t) = sum_k N(p_k) / f_hat'(p_k) e^{p_k t} - (1/pi) int_0^inf Im F_bar(s e^{+i pi}) e^{-s t} ds
//! ```
//!
//! The computation runs in scaled time tau = Omega t, Omega = sqrt(Winf_1 + Winf_2)
//! (see `transform`); the zeros are counted by the argument principle and located by Newton's
//! method (`roots`); the cut integral is an adaptive Gauss-Kronrod rule in ln s whose nodes
//! serve every time point (`quadrature`). For gamma = 1 there is no cut and the force is an
//! exact sum of exponentials over the roots of a quartic.
//!
//! The contact ends at the first zero of F after t = 0 (F = 0 afterwards); it is sought up to
//! the horizon 200 / Omega, about 30 periods of the contact oscillation. Peak and zero crossing
//! are refined by safeguarded Newton iterations on F' and F to full precision.

pub(crate) mod decay;
pub mod derivative;
pub mod locus;
pub(crate) mod quadrature;
pub(crate) mod roots;
pub(crate) mod simd;
pub(crate) mod transform;

use crate::domain::Scenario;
use decay::decay;
use num_complex::Complex64;
use quadrature::CutRule;
use std::f64::consts::PI;
use transform::Transform;

/// Why the solver declined to answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A computed quantity was not finite.
    #[error("the solver produced a non-finite {0} for these parameters")]
    NonFinite(&'static str),
    /// An iteration did not converge.
    #[error("the {0} did not converge for these parameters")]
    NoConvergence(&'static str),
    /// A zero of the characteristic function lies on the counting contour.
    #[error("a zero of the characteristic function lies on the branch cut or too close to it to be counted")]
    ZeroOnContour,
    /// The characteristic function has a multiple zero (critical damping).
    #[error("the characteristic function has a multiple zero (a double pole, critical damping); perturb the parameters slightly")]
    MultipleZero,
    /// Counted and located zeros disagree.
    #[error("the argument principle counts {counted} zeros in the upper half-plane but {found} were located")]
    ZeroCount { counted: usize, found: usize },
    /// A pole with non-negative real part: the model would grow without bound.
    #[error("a pole of the contact force has a non-negative real part; the parameters are outside the model's passive range")]
    Unstable,
    /// The accuracy target could not be reached.
    #[error("the {0} could not be computed to the required accuracy for these parameters")]
    Accuracy(&'static str),
}

/// How a zero of f_hat on the principal sheet enters F_bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZeroKind {
    /// A pole of F_bar: it contributes a residue term to F(t).
    Pole,
    /// Also a zero of the numerator (the zero p = -B of equal bodies, or p = -1/tau_eps of the
    /// gamma = 1 spring): it cancels and contributes nothing.
    Removable,
}

/// A zero of f_hat on the principal sheet (|arg p| < pi, or on the cut for a removable one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zero {
    /// The zero (1/s).
    pub p: Complex64,
    pub kind: ZeroKind,
    /// Residue of F_bar at a pole (N): F(t) = sum of residue e^{p t} + cut integral.
    pub residue: Option<Complex64>,
}

/// How the zeros were counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountMethod {
    /// gamma < 1: the argument principle on the principal sheet |Im ln p| < pi.
    ArgumentPrinciple,
    /// gamma = 1, or the spring E0 = E_inf: f_hat reduces to a polynomial, whose degree is the
    /// count (there is no cut).
    PolynomialDegree,
}

/// The count behind the poles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Census {
    pub method: CountMethod,
    /// Zeros of f_hat after its exact divisions (the common factors of equal bodies and of the
    /// spring), as the method counts them: the polynomial's degree, or the winding number.
    pub counted: usize,
    /// Zeros within rounding of the cut, which the contour steps around (not counted); each
    /// is still classified and, if on the principal sheet, listed as a pole.
    pub stepped_around: usize,
}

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

/// One residue term w Re(R e^{q tau}) of the scaled force.
#[derive(Debug, Clone, Copy)]
struct PoleTerm {
    q: Complex64,
    residue: Complex64,
    /// 2 for a member of a conjugate pair (the other is implied), 1 for a real pole.
    weight: f64,
}

/// The model force at both ends of a window and its integral over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceWindow {
    /// (F (N), dF/dt (N/s)) at the window's start.
    pub start: (f64, f64),
    /// (F (N), dF/dt (N/s)) at the window's end.
    pub end: (f64, f64),
    /// Integral of F over the window (N s).
    pub integral: f64,
}

/// Horizon in scaled time.
const HORIZON: f64 = 200.0;
/// Nodes with s tau beyond this contribute less than e^-40 of their weight.
const NEGLIGIBLE_DECAY: f64 = 40.0;

/// A solved scenario: the force F(t) as residues plus a discretised cut integral.
#[derive(Debug, Clone)]
pub struct Solution {
    omega: f64,
    /// E0 / Omega: newtons per unit of the scaled force G.
    force_scale: f64,
    terms: Vec<PoleTerm>,
    cut: CutRule,
    poles: Vec<Complex64>,
    transform: Transform,
    census: Census,
    /// Removable zeros (1/s).
    removable: Vec<Complex64>,
}

/// G, G' and G'' at one scaled time.
#[derive(Debug, Clone, Copy)]
struct Jet {
    value: f64,
    slope: f64,
    curvature: f64,
}

impl Solution {
    /// Finds the poles and discretises the cut for a scenario.
    ///
    /// # Errors
    /// [`SolveError`] when the zeros cannot be counted and located, a pole is unstable, or the
    /// cut integral does not reach its accuracy target.
    pub fn new(scenario: &Scenario) -> Result<Self, SolveError> {
        let derived = scenario.derived();
        let contact = scenario.contact();
        let (transform, omega) = scaled_transform(scenario, contact.tau_eps());
        if transform.l[1] < 0.0
            || ![
                transform.a,
                transform.c,
                transform.b1,
                transform.b2,
                transform.l[0],
            ]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(SolveError::NonFinite("scaled model parameters"));
        }
        // gamma = 1, or a spring (E0 = E_inf, where (1 + (p tau_eps)^g) cancels): no cut.
        let (terms, cut, census, removable) =
            if contact.gamma() == 1.0 || transform.a == transform.c {
                let (terms, census, removable) = Self::polynomial_terms(&transform)?;
                (terms, CutRule::default(), census, removable)
            } else {
                let (terms, cut, census) = Self::fractional_terms(&transform)?;
                (terms, cut, census, Vec::new())
            };
        let mut removable: Vec<Complex64> = removable.into_iter().map(|q| q * omega).collect();
        // The reduced form of equal bodies has divided out the common zero p = -B.
        if transform.b1 == transform.b2 {
            removable.push(Complex64::new(-derived.head.wave_damping_rate, 0.0));
        }
        let mut poles: Vec<Complex64> = Vec::new();
        for term in &terms {
            if term.q.re >= 0.0 || term.q.re.is_nan() {
                return Err(SolveError::Unstable);
            }
            if !term.residue.is_finite() {
                return Err(SolveError::NonFinite("residue"));
            }
            poles.push(term.q * omega);
            if term.weight == 2.0 {
                poles.push(term.q.conj() * omega);
            }
        }
        poles.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        let solution = Self {
            omega,
            force_scale: contact.e0() / omega,
            terms,
            cut,
            poles,
            transform,
            census,
            removable,
        };
        // Self-check: F(0) = 0 ties the residues and the cut integral together.
        let at_zero = solution.jet(0.0).value;
        let size = solution.size();
        if at_zero.is_nan() || at_zero.abs() > 1e-9 * size {
            return Err(SolveError::Accuracy("initial force F(0) = 0 self-check"));
        }
        Ok(solution)
    }

    /// Sum of the magnitudes of all terms: the scale against which errors are judged.
    fn size(&self) -> f64 {
        let poles: f64 = self.terms.iter().map(|t| t.weight * t.residue.norm()).sum();
        let cut: f64 = self.cut.c.iter().map(|c| c.abs()).sum();
        poles + cut
    }

    #[allow(clippy::type_complexity)]
    fn polynomial_terms(
        t: &Transform,
    ) -> Result<(Vec<PoleTerm>, Census, Vec<Complex64>), SolveError> {
        let (f, n) = t.polynomial_form();
        let roots = roots::polynomial_roots(&f)?;
        let census = Census {
            method: CountMethod::PolynomialDegree,
            counted: roots.len(),
            stepped_around: 0,
        };
        let mut removable = Vec::new();
        // The spring's common factor 1 + a q, divided out by `polynomial_form`, vanishes on
        // the cut (at q = -1/a) only when gamma = 1.
        if t.a == t.c && t.gamma == 1.0 && t.a > 0.0 {
            removable.push(Complex64::new(-1.0 / t.a, 0.0));
        }
        let mut terms = Vec::new();
        for q in roots {
            if q.im < 0.0 {
                continue;
            }
            let (value_n, _) = transform::polynomial_and_derivative(&n, q);
            let n_size: f64 = n
                .iter()
                .enumerate()
                .map(|(k, c)| c.abs() * q.norm().powi(k as i32))
                .sum();
            if value_n.norm() <= 1e-13 * n_size {
                // Removable: a common zero of numerator and denominator.
                removable.push(q);
                if q.im > 0.0 {
                    removable.push(q.conj());
                }
                continue;
            }
            let (_, df) = transform::polynomial_and_derivative(&f, q);
            let residue = value_n / df;
            let weight = if q.im > 0.0 { 2.0 } else { 1.0 };
            terms.push(PoleTerm {
                q,
                residue: if q.im > 0.0 {
                    residue
                } else {
                    Complex64::new(residue.re, 0.0)
                },
                weight,
            });
        }
        Ok((terms, census, removable))
    }

    fn fractional_terms(t: &Transform) -> Result<(Vec<PoleTerm>, CutRule, Census), SolveError> {
        let zeros = roots::fractional_zeros(t)?;
        let census = Census {
            method: CountMethod::ArgumentPrinciple,
            counted: 2 * zeros.upper.len(),
            stepped_around: zeros.on_cut.len(),
        };
        let residue_at = |u: Complex64| {
            let q = u.exp();
            t.numerator(q) * q / t.at_log(u).d_du
        };
        let mut terms: Vec<PoleTerm> = zeros
            .upper
            .iter()
            .map(|&u| PoleTerm {
                q: u.exp(),
                residue: residue_at(u),
                weight: 2.0,
            })
            .collect();
        let mut features = zeros.lip_features;
        // rho = (1 + a x)/(1 + c x) has its zero and pole at q^g = -1/a, -1/c, just beyond the
        // lip (at arg q = pi/g) when gamma is near 1: the integrand varies on that scale there.
        let beyond = PI * (1.0 - t.gamma) / t.gamma;
        if beyond < 1.0 {
            features.push((-t.a.ln() / t.gamma, beyond));
            features.push((-t.c.ln() / t.gamma, beyond));
        }
        let splits = [t.b1.ln(), t.b2.ln()];
        let lip_distance = |u: &Complex64| (PI - u.im).abs();
        let (close, far): (Vec<Complex64>, Vec<Complex64>) = zeros
            .near_lip
            .iter()
            .partition(|u| lip_distance(u) < quadrature::WINDOW_DISTANCE);
        features.extend(far.iter().map(|u| (u.re, lip_distance(u))));
        // The distance in ln s to the nearest other place where the integrand has structure.
        let room = |u: Complex64| {
            zeros
                .on_cut
                .iter()
                .chain(&zeros.near_lip)
                .map(|z| z.re)
                .chain(features.iter().map(|f| f.0))
                .chain(splits)
                .map(|x| (x - u.re).abs())
                .filter(|&gap| gap > 0.0)
                .fold(f64::INFINITY, f64::min)
        };
        let mut windows = Vec::new();
        for &u in &zeros.on_cut {
            // Too close to the lip for the contour to count it, but the spike's tails beyond
            // the window are in the quadrature: on the principal sheet it is a pole too.
            let residue = residue_at(u);
            if u.im < PI {
                terms.push(PoleTerm {
                    q: u.exp(),
                    residue,
                    weight: 2.0,
                });
            }
            windows.push(quadrature::Window::new(u, residue, room(u)));
        }
        for &u in &close {
            windows.push(quadrature::Window::new(u, residue_at(u), room(u)));
        }
        let scale: f64 = terms.iter().map(|term| 2.0 * term.residue.norm()).sum();
        let cut = quadrature::cut_rule(t, scale, &features, &splits, &windows)?;
        Ok((terms, cut, census))
    }

    /// G, G', G'' at scaled time tau >= 0.
    fn jet(&self, tau: f64) -> Jet {
        let mut jet = Jet {
            value: 0.0,
            slope: 0.0,
            curvature: 0.0,
        };
        for term in &self.terms {
            let e = term.residue * (term.q * tau).exp() * term.weight;
            jet.value += e.re;
            jet.slope += (e * term.q).re;
            jet.curvature += (e * term.q * term.q).re;
        }
        let active = self.cut.s.partition_point(|&s| s * tau <= NEGLIGIBLE_DECAY);
        let (s, c) = (&self.cut.s[..active], &self.cut.c[..active]);
        let [value, slope, curvature] = simd::vectorised(CutJet { s, c, tau });
        jet.value += value;
        jet.slope += slope;
        jet.curvature += curvature;
        jet
    }

    /// Integral of G over [0, tau].
    fn integral(&self, tau: f64) -> f64 {
        let mut total = 0.0;
        for term in &self.terms {
            let growth = (term.q * tau).exp() - 1.0;
            total += (term.residue * growth / term.q).re * term.weight;
        }
        // 1 - e^{-s tau} by exp_m1 where it is small (s ascending); above 1/2 the difference
        // with the vectorising `decay` is exact to a few ulp.
        let small = self.cut.s.partition_point(|&s| s * tau < 0.5);
        for (&s, &c) in self.cut.s[..small].iter().zip(&self.cut.c) {
            total += c * -(-s * tau).exp_m1() / s;
        }
        let (s, c) = (&self.cut.s[small..], &self.cut.c[small..]);
        total + simd::vectorised(CutIntegral { s, c, tau })
    }

    /// Integral of G over [from, to], 0 <= from <= to: the same sums as [`Self::integral`]
    /// as differences of exponentials, lane-wise so that the loop vectorises.
    fn integral_between(&self, from: f64, to: f64) -> f64 {
        let mut total = 0.0;
        for term in &self.terms {
            let growth = (term.q * to).exp() - (term.q * from).exp();
            total += (term.residue * growth / term.q).re * term.weight;
        }
        let active = self
            .cut
            .s
            .partition_point(|&s| s * from <= NEGLIGIBLE_DECAY);
        let (s, c) = (&self.cut.s[..active], &self.cut.c[..active]);
        total + simd::vectorised(CutIntegralBetween { s, c, from, to })
    }

    /// G and G' at `from` and `to` and the integral of G over [from, to], 0 < from <= to: the
    /// three need the same exponentials, so one pass over the terms serves them all.
    fn window_between(&self, from: f64, to: f64) -> (Jet, Jet, f64) {
        let mut start = Jet {
            value: 0.0,
            slope: 0.0,
            curvature: 0.0,
        };
        let mut end = start;
        let mut total = 0.0;
        for term in &self.terms {
            let e_from = term.residue * (term.q * from).exp() * term.weight;
            let e_to = term.residue * (term.q * to).exp() * term.weight;
            start.value += e_from.re;
            start.slope += (e_from * term.q).re;
            end.value += e_to.re;
            end.slope += (e_to * term.q).re;
            total += ((e_to - e_from) / term.q).re;
        }
        let active = self
            .cut
            .s
            .partition_point(|&s| s * from <= NEGLIGIBLE_DECAY);
        let (s, c) = (&self.cut.s[..active], &self.cut.c[..active]);
        let sums = simd::vectorised(CutWindow { s, c, from, to });
        start.value += sums[0];
        start.slope += sums[1];
        end.value += sums[2];
        end.slope += sums[3];
        (start, end, total + sums[4])
    }

    /// Scaled force on the grid k * step, k = 0..count, by recurrences on the exponentials.
    /// `whole`: the walk will be taken to its end (a scan that stops early does better without
    /// the slow nodes' series, which is computed for every time at the start).
    fn scaled_grid(&self, step: f64, count: usize, whole: bool) -> GridWalk<'_> {
        GridWalk::new(self, step, count, whole)
    }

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
        // (seen for wave speeds near 1e48 m/s, where the force is rounding noise).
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

    /// Contact force (N) at time t (s); zero from `contact_end` on, when given.
    pub fn contact_force(&self, t: f64, contact_end: Option<f64>) -> f64 {
        if contact_end.is_some_and(|end| t >= end) || t <= 0.0 {
            return 0.0;
        }
        self.jet(t * self.omega).value * self.force_scale
    }

    /// The contact force without the contact-end cut-off (the model's F(t), possibly negative).
    pub fn model_force(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        self.jet(t * self.omega).value * self.force_scale
    }

    /// F (N) and dF/dt (N/s) of the model force at t > 0, from one evaluation.
    pub fn model_force_and_rate(&self, t: f64) -> (f64, f64) {
        let jet = self.jet(t * self.omega);
        (
            jet.value * self.force_scale,
            jet.slope * self.force_scale * self.omega,
        )
    }

    /// dF/dt (N/s) of the model force at t > 0.
    pub fn model_force_rate(&self, t: f64) -> f64 {
        self.jet(t * self.omega).slope * self.force_scale * self.omega
    }

    /// Integral of the contact force (N s) over [t1, t2] (s), exact from the same
    /// representation as F; zero before t = 0 and from `contact_end` on, when given.
    pub fn force_integral(&self, t1: f64, t2: f64, contact_end: Option<f64>) -> f64 {
        let clamp = |t: f64| {
            let t = t.max(0.0);
            contact_end.map_or(t, |end| t.min(end)) * self.omega
        };
        let (from, to) = (clamp(t1), clamp(t2));
        let sign = if to >= from { 1.0 } else { -1.0 };
        sign * self.integral_between(from.min(to), from.max(to)) * self.force_scale / self.omega
    }

    /// F and dF/dt (N, N/s) of the model force at `t1` and at `t2`, and the integral of F over
    /// [t1, t2] (N s), for 0 < t1 <= t2 (s): the three of [`Self::model_force_and_rate`] twice
    /// and [`Self::force_integral`] from one pass over the terms.
    pub fn force_window(&self, t1: f64, t2: f64) -> ForceWindow {
        let (start, end, integral) = self.window_between(t1 * self.omega, t2 * self.omega);
        let rate = self.force_scale * self.omega;
        ForceWindow {
            start: (start.value * self.force_scale, start.slope * rate),
            end: (end.value * self.force_scale, end.slope * rate),
            integral: integral * self.force_scale / self.omega,
        }
    }

    /// Contact force (N) at t_k = k * step, k = 0..samples; zero from `contact_end` on.
    pub fn force_on_grid(&self, step: f64, samples: usize, contact_end: Option<f64>) -> Vec<f64> {
        let active = match contact_end {
            Some(end) if step > 0.0 => ((end / step).ceil() as usize).min(samples),
            Some(_) => 1,
            None => samples,
        };
        let mut out: Vec<f64> = self
            .scaled_grid(step * self.omega, active, true)
            .map(|g| g * self.force_scale)
            .collect();
        if let Some(first) = out.first_mut() {
            *first = 0.0;
        }
        // The last grid point inside the contact may round onto the end itself.
        if let (Some(end), Some(last)) = (contact_end, out.len().checked_sub(1)) {
            if last as f64 * step >= end {
                out[last] = 0.0;
            }
        }
        out.resize(samples, 0.0);
        out
    }

    /// Poles of F_bar on the principal sheet (1/s), conjugates included.
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// The cut rule's nodes (scaled s) and weights, for diagnostics.
    #[doc(hidden)]
    pub fn cut_rule_nodes(&self) -> (&[f64], &[f64]) {
        (&self.cut.s, &self.cut.c)
    }

    /// Every zero of f_hat on the principal sheet: the poles (conjugates included) with the
    /// residues of F_bar (N), then the removable zeros; in 1/s.
    pub fn zeros(&self) -> Vec<Zero> {
        let residue_scale = self.force_scale;
        let mut zeros = Vec::new();
        for term in &self.terms {
            let residue = term.residue * residue_scale;
            zeros.push(Zero {
                p: term.q * self.omega,
                kind: ZeroKind::Pole,
                residue: Some(residue),
            });
            if term.weight == 2.0 {
                zeros.push(Zero {
                    p: term.q.conj() * self.omega,
                    kind: ZeroKind::Pole,
                    residue: Some(residue.conj()),
                });
            }
        }
        zeros.sort_by(|a, b| b.p.re.total_cmp(&a.p.re).then(b.p.im.total_cmp(&a.p.im)));
        zeros.extend(self.removable.iter().map(|&p| Zero {
            p,
            kind: ZeroKind::Removable,
            residue: None,
        }));
        zeros
    }

    /// How the poles were counted.
    pub fn census(&self) -> Census {
        self.census
    }

    /// The zeros (1/s) of the polynomials that the reduced f_hat tends to as tau_eps -> 0
    /// (rho -> 1: P + L) and as tau_eps -> infinity (rho -> xi: xi P + L); for equal bodies
    /// the paper's (104), (105) in the dimensionless form.
    ///
    /// # Errors
    /// [`SolveError`] if the polynomial roots do not converge.
    pub fn limiting_zeros(&self) -> Result<(Vec<Complex64>, Vec<Complex64>), SolveError> {
        let limit = |rho: f64| -> Result<Vec<Complex64>, SolveError> {
            let mut roots: Vec<Complex64> =
                roots::frozen_cubic_roots(&self.transform, Complex64::new(rho, 0.0))?
                    .into_iter()
                    .map(|q| q * self.omega)
                    .collect();
            roots.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
            Ok(roots)
        };
        Ok((limit(1.0)?, limit(self.transform.xi)?))
    }

    /// Number of nodes of the discretised cut integral (0 for gamma = 1).
    pub fn cut_nodes(&self) -> usize {
        self.cut.s.len()
    }
}

/// The scaled transform of `scenario` with relaxation time `tau_eps` (s), and its time scale
/// Omega = sqrt(Winf_1 + Winf_2) (1/s).
pub(crate) fn scaled_transform(scenario: &Scenario, tau_eps: f64) -> (Transform, f64) {
    let derived = scenario.derived();
    let contact = scenario.contact();
    let omega = (derived.head.omega_inf_squared + derived.impactor.omega_inf_squared).sqrt();
    let transform = Transform::new(
        derived.head.wave_damping_rate / omega,
        derived.impactor.wave_damping_rate / omega,
        derived.head.omega0_squared / (omega * omega),
        derived.impactor.omega0_squared / (omega * omega),
        scenario.head().velocity(),
        scenario.impactor().velocity(),
        contact.gamma(),
        contact.e0() / contact.e_inf(),
        tau_eps * omega,
    );
    (transform, omega)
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

/// Width of the lane-wise partial sums over the cut's nodes.
const LANES: usize = 8;

/// sum_j term(s_j, c_j) over the cut's nodes, each of the K figures in LANES partial sums (one
/// running sum would serialise on the add latency, and lanes vectorise); the remainder after
/// the whole chunks goes into lane 0. The kernels below are this loop with their own term.
#[inline(always)]
fn lane_sums<const K: usize>(
    s: &[f64],
    c: &[f64],
    term: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    let mut lanes = [[0.0f64; LANES]; K];
    let whole = s.len() - s.len() % LANES;
    for (s, c) in s[..whole]
        .chunks_exact(LANES)
        .zip(c[..whole].chunks_exact(LANES))
    {
        for lane in 0..LANES {
            let figures = term(s[lane], c[lane]);
            for (sums, figure) in lanes.iter_mut().zip(figures) {
                sums[lane] += figure;
            }
        }
    }
    for (&s, &c) in s[whole..].iter().zip(&c[whole..]) {
        for (sums, figure) in lanes.iter_mut().zip(term(s, c)) {
            sums[0] += figure;
        }
    }
    lanes.map(|sums| sums.iter().sum())
}

simd::kernel! {
    /// The cut's share of G, G' and G'' at tau: sum_j c_j e^{-s_j tau} (1, -s_j, s_j^2).
    CutJet<'a> { s: &'a [f64], c: &'a [f64], tau: f64 } -> [f64; 3] {
        lane_sums(s, c, |s, c| {
            let e = c * decay(s * tau);
            [e, -(e * s), e * s * s]
        })
    }
}

simd::kernel! {
    /// sum_j c_j (1 - e^{-s_j tau}) / s_j.
    CutIntegral<'a> { s: &'a [f64], c: &'a [f64], tau: f64 } -> f64 {
        let [integral] = lane_sums(s, c, |s, c| [c * (1.0 - decay(s * tau)) / s]);
        integral
    }
}

simd::kernel! {
    /// sum_j c_j (e^{-s_j from} - e^{-s_j to}) / s_j.
    CutIntegralBetween<'a> { s: &'a [f64], c: &'a [f64], from: f64, to: f64 } -> f64 {
        let [integral] =
            lane_sums(s, c, |s, c| [c / s * (decay(s * from) - decay(s * to))]);
        integral
    }
}

simd::kernel! {
    /// The cut's G and G' at `from` and at `to`, and its integral between them: one pass, the
    /// exponentials shared.
    CutWindow<'a> { s: &'a [f64], c: &'a [f64], from: f64, to: f64 } -> [f64; 5] {
        lane_sums(s, c, |s, c| {
            let e_from = c * decay(s * from);
            let e_to = c * decay(s * to);
            [e_from, -(e_from * s), e_to, -(e_to * s), (e_from - e_to) / s]
        })
    }
}

/// Streams G(k step), k = 0..count, updating each exponential by one multiplication.
struct GridWalk<'a> {
    solution: &'a Solution,
    pole_power: Vec<Complex64>,
    pole_ratio: Vec<Complex64>,
    /// The walked cut nodes' terms and ratios, LANES to a chunk (the last padded with zeros).
    cut: Vec<WalkChunk>,
    /// Nodes `slow..slow + active` are walked; the terms of the negligible ones above them
    /// are set to zero.
    active: usize,
    /// The nodes below `slow` (s_j times the last time at most 1), summed as one Taylor series
    /// in tau: their sum at each grid time.
    slow: usize,
    slow_sums: Vec<f64>,
    k: usize,
    count: usize,
    step: f64,
}

/// LANES of the grid walk's cut terms c_j e^{-s_j k step} and their ratios e^{-s_j step}, side
/// by side: the walk reads one stream, and each lane array fills one cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct WalkChunk {
    power: [f64; LANES],
    ratio: [f64; LANES],
}

/// f of each of `values`, in chunks of LANES, the last padded with zeros.
#[inline(always)]
fn chunked(values: &[f64], f: impl Fn(f64) -> f64) -> Vec<[f64; LANES]> {
    let mut chunks = vec![[0.0; LANES]; values.len().div_ceil(LANES)];
    for (out, &value) in chunks.as_flattened_mut().iter_mut().zip(values) {
        *out = f(value);
    }
    chunks
}

/// Terms of the Taylor series of the grid walk's slow nodes (s tau <= 1): the remainder is
/// below 1 / SERIES_TERMS! (4e-19) of their weight.
const SERIES_TERMS: usize = 20;

/// a_m = sum_j c_j (-s_j)^m / m!, so that sum_j c_j e^{-s_j tau} = sum_m a_m tau^m (LANES
/// nodes side by side, so that the loop vectorises; the padding has c = 0).
#[inline(always)]
fn taylor_coefficients(s: &[f64], c: &[f64]) -> [f64; SERIES_TERMS] {
    let inverse: [f64; SERIES_TERMS] = std::array::from_fn(|m| 1.0 / (m + 1) as f64);
    let mut lanes = [[0.0; LANES]; SERIES_TERMS];
    for (s, &c) in chunked(s, |s| s).iter().zip(&chunked(c, |c| c)) {
        let mut term = c;
        for (a, inverse) in lanes.iter_mut().zip(inverse) {
            for lane in 0..LANES {
                a[lane] += term[lane];
                term[lane] *= -s[lane] * inverse;
            }
        }
    }
    lanes.map(|a| a.iter().sum())
}

/// sum_m series_m tau^m at tau = k step, k = 0..count, LANES times at once (Horner's rule
/// is a chain of dependent steps; lanes side by side vectorise).
#[inline(always)]
fn series_on_grid(series: &[f64; SERIES_TERMS], step: f64, count: usize) -> Vec<f64> {
    let mut sums = vec![[0.0; LANES]; count.div_ceil(LANES)];
    for (chunk, lanes) in sums.iter_mut().enumerate() {
        let tau: [f64; LANES] = std::array::from_fn(|lane| (chunk * LANES + lane) as f64 * step);
        let mut sum = [series[SERIES_TERMS - 1]; LANES];
        for &a in series[..SERIES_TERMS - 1].iter().rev() {
            sum = std::array::from_fn(|lane| sum[lane] * tau[lane] + a);
        }
        *lanes = sum;
    }
    let mut sums = sums.into_flattened();
    sums.truncate(count);
    sums
}

impl<'a> GridWalk<'a> {
    fn new(solution: &'a Solution, step: f64, count: usize, whole: bool) -> Self {
        let (s, c) = (&solution.cut.s, &solution.cut.c);
        let last = step * count.saturating_sub(1) as f64;
        // A node costs one step a sample, the series SERIES_TERMS: worth it for more nodes.
        let slow = match s.partition_point(|&s| s * last <= 1.0) {
            slow if whole && slow > SERIES_TERMS => slow,
            _ => 0,
        };
        let slow_sums = if slow > 0 {
            simd::vectorised(SlowSeries {
                s: &s[..slow],
                c: &c[..slow],
                step,
                count,
            })
        } else {
            Vec::new()
        };
        Self {
            solution,
            pole_power: solution
                .terms
                .iter()
                .map(|t| t.residue * t.weight)
                .collect(),
            pole_ratio: solution.terms.iter().map(|t| (t.q * step).exp()).collect(),
            cut: simd::vectorised(WalkChunks {
                c: &c[slow..],
                s: &s[slow..],
                step,
            }),
            active: s.len() - slow,
            slow,
            slow_sums,
            k: 0,
            count,
            step,
        }
    }
}

simd::kernel! {
    /// The slow nodes' sums on the grid k step, k = 0..count.
    SlowSeries<'a> { s: &'a [f64], c: &'a [f64], step: f64, count: usize } -> Vec<f64> {
        series_on_grid(&taylor_coefficients(s, c), step, count)
    }
}

simd::kernel! {
    /// The walk's chunks at k = 0: the terms c_j and their ratios e^{-s_j step}.
    WalkChunks<'a> { c: &'a [f64], s: &'a [f64], step: f64 } -> Vec<WalkChunk> {
        // The ratios by `chunked`, whose loop vectorises (filling each chunk lane by lane
        // made the summary's walk 1 us slower), then paired with the terms.
        let ratios = chunked(s, |s| decay(s * step));
        chunked(c, |c| c)
            .into_iter()
            .zip(ratios)
            .map(|(power, ratio)| WalkChunk { power, ratio })
            .collect()
    }
}

simd::kernel! {
    /// Each term c_j e^{-s_j tau}, into `terms`.
    FillTerms<'a> { terms: &'a mut [WalkChunk], s: &'a [f64], c: &'a [f64], tau: f64 } -> () {
        let slots = terms.iter_mut().flat_map(|chunk| chunk.power.iter_mut());
        for ((term, &s), &c) in slots.zip(s).zip(c) {
            *term = c * decay(s * tau);
        }
    }
}

/// Every this many samples the grid walk computes its exponentials afresh: the recurrences
/// round once a sample, so their error grows with the sample's index (to 2e-13 of the peak at
/// 4096 samples without restarts).
const RESTART: usize = 128;

impl GridWalk<'_> {
    /// Each term at scaled time `tau` evaluated directly, in place of its recurrence.
    fn restart(&mut self, tau: f64) {
        let solution = self.solution;
        for (power, term) in self.pole_power.iter_mut().zip(&solution.terms) {
            *power = term.residue * term.weight * (term.q * tau).exp();
        }
        let walked = self.slow..self.slow + self.active;
        let (s, c) = (&solution.cut.s[walked.clone()], &solution.cut.c[walked]);
        simd::vectorised(FillTerms {
            terms: &mut self.cut,
            s,
            c,
            tau,
        });
    }
}

impl Iterator for GridWalk<'_> {
    type Item = f64;

    fn next(&mut self) -> Option<f64> {
        if self.k >= self.count {
            return None;
        }
        let tau = self.k as f64 * self.step;
        let s = &self.solution.cut.s[self.slow..];
        while self.active > 0 && s[self.active - 1] * tau > NEGLIGIBLE_DECAY {
            self.active -= 1;
            // Zero rather than decay on: the term is negligible, and would turn subnormal.
            self.cut[self.active / LANES].power[self.active % LANES] = 0.0;
        }
        if self.k > 0 && self.k.is_multiple_of(RESTART) {
            self.restart(tau);
        }
        let mut value = self.slow_sums.get(self.k).copied().unwrap_or(0.0);
        for (power, ratio) in self.pole_power.iter_mut().zip(&self.pole_ratio) {
            value += power.re;
            *power *= ratio;
        }
        let chunks = self.active.div_ceil(LANES);
        let cut = simd::vectorised(SumAndAdvance {
            terms: &mut self.cut[..chunks],
        });
        self.k += 1;
        Some(value + cut)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.count.saturating_sub(self.k);
        (left, Some(left))
    }
}

simd::kernel! {
    /// The sum of the terms, then each term times its ratio.
    SumAndAdvance<'a> { terms: &'a mut [WalkChunk] } -> f64 {
        // Independent partial sums: one running sum would serialise on the add latency.
        let mut partial = [0.0f64; LANES];
        for WalkChunk { power, ratio } in terms.iter_mut() {
            let now = *power;
            for lane in 0..LANES {
                partial[lane] += now[lane];
            }
            *power = std::array::from_fn(|lane| now[lane] * ratio[lane]);
        }
        partial.iter().sum()
    }
}
