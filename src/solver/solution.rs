//! A solved scenario: the poles of F_bar with their residues, the discretised cut integral,
//! and from them the force, its rate and its integral at any time.
//!
//! In scaled time tau = Omega t the inversion (39)-(40) reads
//!
//! ```text
//! F(t) = (E0 / Omega) G(Omega t)
//! G(tau) = sum_k w_k Re(R_k e^{q_k tau}) + sum_j c_j e^{-s_j tau}
//! ```
//!
//! over the poles q_k = p_k / Omega with Im q_k >= 0 (w_k = 2 for a conjugate pair, 1 for a
//! real pole) and their residues R_k, and the cut rule's nodes s_j and weights c_j
//! (`quadrature`). For gamma = 1 or the spring E0 = E_inf the poles are the roots of a
//! polynomial and there is no cut. F(0) = 0 checks the residues against the cut integral.

use super::cut_sums::{CutIntegral, CutIntegralBetween, CutJet, CutWindow};
use super::error::SolveError;
use super::quadrature::{self, CutRule};
use super::roots;
use super::simd;
use super::transform::{self, Transform};
use crate::domain::Scenario;
use num_complex::Complex64;
use std::f64::consts::PI;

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

/// One residue term w Re(R e^{q tau}) of the scaled force.
#[derive(Debug, Clone, Copy)]
pub(super) struct PoleTerm {
    pub(super) q: Complex64,
    pub(super) residue: Complex64,
    /// 2 for a member of a conjugate pair (the other is implied), 1 for a real pole.
    pub(super) weight: f64,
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

/// Nodes with s tau beyond this contribute less than e^-40 of their weight.
pub(super) const NEGLIGIBLE_DECAY: f64 = 40.0;

/// A solved scenario: the force F(t) as residues plus a discretised cut integral.
#[derive(Debug, Clone)]
pub struct Solution {
    pub(super) omega: f64,
    /// E0 / Omega: newtons per unit of the scaled force G.
    pub(super) force_scale: f64,
    pub(super) terms: Vec<PoleTerm>,
    pub(super) cut: CutRule,
    poles: Vec<Complex64>,
    pub(super) transform: Transform,
    census: Census,
    /// Removable zeros (1/s).
    removable: Vec<Complex64>,
}

/// G, G' and G'' at one scaled time.
#[derive(Debug, Clone, Copy)]
pub(super) struct Jet {
    pub(super) value: f64,
    pub(super) slope: f64,
    pub(super) curvature: f64,
}

impl Solution {
    /// Finds the poles and discretises the cut for a scenario.
    ///
    /// # Errors
    /// [`SolveError`] when the zeros cannot be counted and located, a pole is unstable, or the
    /// cut integral does not reach its accuracy target.
    pub fn new(scenario: &Scenario) -> Result<Self, SolveError> {
        let contact = scenario.contact();
        let (transform, omega) = scaled_transform(scenario, contact.tau_eps());
        // b1 = b2 = 0 is the rigid-body model (no radiation).
        let rigid = transform.b1 == 0.0 && transform.b2 == 0.0;
        let damping = [transform.b1, transform.b2];
        if transform.l[1] < 0.0
            || ![transform.a, transform.c, transform.l[0]]
                .iter()
                .chain(if rigid { &damping[..0] } else { &damping[..] })
                .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(SolveError::NonFinite("scaled model parameters"));
        }
        // gamma = 1, or a spring (E0 = E_inf, where (1 + (p tau_eps)^g) cancels): no cut.
        let (mut terms, cut, census, removable) =
            if contact.gamma() == 1.0 || transform.a == transform.c {
                let (terms, census, removable) = Self::polynomial_terms(&transform)?;
                (terms, CutRule::default(), census, removable)
            } else {
                let (terms, cut, census) = Self::fractional_terms(&transform)?;
                (terms, cut, census, Vec::new())
            };
        let mut removable: Vec<Complex64> = removable.into_iter().map(|q| q * omega).collect();
        // The reduced form of equal bodies has divided out the common zero p = -B (for rigid
        // bodies, the factor p of f_hat, which is no zero of F_bar's denominator).
        if transform.b1 == transform.b2 && !rigid {
            removable.push(Complex64::new(-scenario.dynamics().head.damping_rate, 0.0));
        }
        let mut poles: Vec<Complex64> = Vec::new();
        // Rigid bodies on a spring (e0 = e_inf) oscillate undamped until they separate: their
        // poles lie on the imaginary axis, found to within rounding of it.
        let undamped = rigid && transform.a == transform.c;
        for term in &mut terms {
            if undamped && term.q.re.abs() <= 1e-12 * term.q.norm() {
                term.q.re = 0.0;
            }
        }
        for term in &terms {
            if (term.q.re >= 0.0 && !(undamped && term.q.re == 0.0)) || term.q.re.is_nan() {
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
        // The damping rates' scales (none for rigid bodies, b = 0).
        let splits: Vec<f64> = [t.b1, t.b2]
            .into_iter()
            .filter(|&b| b > 0.0)
            .map(f64::ln)
            .collect();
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
                .chain(splits.iter().copied())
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
    pub(super) fn jet(&self, tau: f64) -> Jet {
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
    pub(super) fn integral(&self, tau: f64) -> f64 {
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
    pub(super) fn integral_between(&self, from: f64, to: f64) -> f64 {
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
/// Omega = sqrt(Winf_1 + Winf_2) (1/s). A rigid-body scenario has b1 = b2 = 0, the reduced
/// form P(q) = q^2.
pub(crate) fn scaled_transform(scenario: &Scenario, tau_eps: f64) -> (Transform, f64) {
    let dynamics = scenario.dynamics();
    let contact = scenario.contact();
    let (head, impactor) = (dynamics.head, dynamics.impactor);
    let omega = (head.omega_inf_squared + impactor.omega_inf_squared).sqrt();
    let transform = Transform::new(
        head.damping_rate / omega,
        impactor.damping_rate / omega,
        head.omega0_squared / (omega * omega),
        impactor.omega0_squared / (omega * omega),
        head.velocity,
        impactor.velocity,
        contact.gamma(),
        contact.e0() / contact.e_inf(),
        tau_eps * omega,
    );
    (transform, omega)
}
