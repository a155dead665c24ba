//! Exact derivatives of the contact force F(t) with respect to the request's numeric fields.
//!
//! # Method
//!
//! F(t) = (E0 / Omega) G(Omega t; theta), where theta = (b1, b2, w1, w2, V01, V02, gamma, xi,
//! A = tau_eps Omega) are the coefficients of the scaled transform (`super::transform`) and
//!
//! ```text
//! G(tau) = sum_k w_k Re(R_k e^{q_k tau}) + sum_j c_j e^{-s_j tau},   R_k = M(q_k) / D_q(q_k)
//! ```
//!
//! Forward-mode differentiation (dual numbers with one tangent per component of theta):
//!
//! - a pole moves by dq = -(dD/dtheta) / D_q (implicit function theorem on D(q; theta) = 0,
//!   D evaluated in dual arithmetic at the f64 pole);
//! - its residue M / D_q is evaluated in dual arithmetic at the dual pole q + dq, which gives
//!   the total derivative including the motion of the pole;
//! - the cut rule's nodes x_j = ln s_j are kept and its weights c_j = w_j h(x_j; theta)
//!   differentiated: dc_j = c_j dh / h with h, the cut density, in dual arithmetic; a window's
//!   nodes (a zero at the lip, `Window`) have their own derivatives, which move with the
//!   zero (`Coefficients::window_derivative`);
//! - theta, Omega and E0 depend on the request fields through the derived quantities
//!   ([`crate::domain::Derived`]); their tangents come from the same formulas in dual
//!   arithmetic, and the chain rule combines:
//!
//! ```text
//! dF = (E0/Omega) [ (dE0/E0 - dOmega/Omega) G + sum_i dG/dtheta_i dtheta_i + G'(tau) t dOmega ]
//! ```
//!
//! The result is the exact derivative of the computed representation (residues to rounding,
//! the cut integral at the rule's fixed nodes, whose error is that of the rule itself).
//!
//! # Where there is no derivative
//!
//! `None` for: `contact.gamma` at gamma = 1 (the bound; a cut appears below it), `contact.e0`
//! and `contact.e_inf` at the spring E0 = E_inf (the bound; a cut appears below it), and a
//! field that changes the two bodies' damping rates differently when they are equal (the
//! reduced transform of equal bodies has divided out their common factor).

use super::decay::decay;
use super::quadrature::{window_pole_sums, Window, WindowNumber};
use super::solution::{Jet, Solution, NEGLIGIBLE_DECAY};
use super::summary::Summary;
use crate::domain::Scenario;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Components of theta.
const THETA: usize = 9;
const B1: usize = 0;
const B2: usize = 1;
const W1: usize = 2;
const W2: usize = 3;
const V1: usize = 4;
const V2: usize = 5;
const GAMMA: usize = 6;
const XI: usize = 7;
const A_SCALED: usize = 8;

/// A numeric field of the request that the contact force depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parameter {
    HeadRadius,
    HeadThickness,
    HeadDensity,
    HeadYoungsModulus,
    HeadPoissonRatio,
    HeadVelocity,
    ImpactorRadius,
    ImpactorThickness,
    ImpactorDensity,
    ImpactorYoungsModulus,
    ImpactorPoissonRatio,
    ImpactorVelocity,
    ContactRadius,
    ContactE0,
    ContactEInf,
    ContactGamma,
    ContactTauEps,
}

impl Parameter {
    /// Every parameter, in the order of the request.
    pub const ALL: [Parameter; 17] = [
        Parameter::HeadRadius,
        Parameter::HeadThickness,
        Parameter::HeadDensity,
        Parameter::HeadYoungsModulus,
        Parameter::HeadPoissonRatio,
        Parameter::HeadVelocity,
        Parameter::ImpactorRadius,
        Parameter::ImpactorThickness,
        Parameter::ImpactorDensity,
        Parameter::ImpactorYoungsModulus,
        Parameter::ImpactorPoissonRatio,
        Parameter::ImpactorVelocity,
        Parameter::ContactRadius,
        Parameter::ContactE0,
        Parameter::ContactEInf,
        Parameter::ContactGamma,
        Parameter::ContactTauEps,
    ];

    /// The request path of the field, e.g. `contact.gamma`.
    pub fn path(self) -> &'static str {
        match self {
            Parameter::HeadRadius => "head.radius",
            Parameter::HeadThickness => "head.thickness",
            Parameter::HeadDensity => "head.density",
            Parameter::HeadYoungsModulus => "head.youngs_modulus",
            Parameter::HeadPoissonRatio => "head.poisson_ratio",
            Parameter::HeadVelocity => "head.velocity",
            Parameter::ImpactorRadius => "impactor.radius",
            Parameter::ImpactorThickness => "impactor.thickness",
            Parameter::ImpactorDensity => "impactor.density",
            Parameter::ImpactorYoungsModulus => "impactor.youngs_modulus",
            Parameter::ImpactorPoissonRatio => "impactor.poisson_ratio",
            Parameter::ImpactorVelocity => "impactor.velocity",
            Parameter::ContactRadius => "contact.radius",
            Parameter::ContactE0 => "contact.e0",
            Parameter::ContactEInf => "contact.e_inf",
            Parameter::ContactGamma => "contact.gamma",
            Parameter::ContactTauEps => "contact.tau_eps",
        }
    }

    /// The field's value in `scenario`.
    pub fn value(self, scenario: &Scenario) -> f64 {
        let (h, i, c) = (scenario.head(), scenario.impactor(), scenario.contact());
        match self {
            Parameter::HeadRadius => h.radius(),
            Parameter::HeadThickness => h.thickness(),
            Parameter::HeadDensity => h.density(),
            Parameter::HeadYoungsModulus => h.youngs_modulus(),
            Parameter::HeadPoissonRatio => h.poisson_ratio(),
            Parameter::HeadVelocity => h.velocity(),
            Parameter::ImpactorRadius => i.radius(),
            Parameter::ImpactorThickness => i.thickness(),
            Parameter::ImpactorDensity => i.density(),
            Parameter::ImpactorYoungsModulus => i.youngs_modulus(),
            Parameter::ImpactorPoissonRatio => i.poisson_ratio(),
            Parameter::ImpactorVelocity => i.velocity(),
            Parameter::ContactRadius => c.radius(),
            Parameter::ContactE0 => c.e0(),
            Parameter::ContactEInf => c.e_inf(),
            Parameter::ContactGamma => c.gamma(),
            Parameter::ContactTauEps => c.tau_eps(),
        }
    }
}

/// A real number with one tangent: for the chain rule through the derived quantities.
#[derive(Debug, Clone, Copy)]
struct Real {
    v: f64,
    d: f64,
}

impl Real {
    fn new(v: f64, seeded: bool) -> Self {
        Self {
            v,
            d: if seeded { 1.0 } else { 0.0 },
        }
    }
    fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        Self {
            v,
            d: self.d / (2.0 * v),
        }
    }
    fn scale(self, k: f64) -> Self {
        Self {
            v: self.v * k,
            d: self.d * k,
        }
    }
    fn plus(self, k: f64) -> Self {
        Self {
            v: self.v + k,
            d: self.d,
        }
    }
}

impl Add for Real {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            d: self.d + o.d,
        }
    }
}
impl Sub for Real {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            d: self.d - o.d,
        }
    }
}
impl Mul for Real {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
        }
    }
}
impl Div for Real {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let v = self.v / o.v;
        Self {
            v,
            d: (self.d - v * o.d) / o.v,
        }
    }
}

/// A complex number with a tangent per component of theta.
#[derive(Debug, Clone, Copy)]
struct Dual {
    v: Complex64,
    d: [Complex64; THETA],
}

const ZERO: Complex64 = Complex64::new(0.0, 0.0);

impl Dual {
    fn constant(v: Complex64) -> Self {
        Self {
            v,
            d: [ZERO; THETA],
        }
    }
    fn real(v: f64) -> Self {
        Self::constant(Complex64::new(v, 0.0))
    }
    fn seed(v: f64, k: usize) -> Self {
        let mut d = [ZERO; THETA];
        d[k] = Complex64::new(1.0, 0.0);
        Self {
            v: Complex64::new(v, 0.0),
            d,
        }
    }
    /// The chain rule for a function with value `v` and derivative `slope` at self.v.
    fn map(self, v: Complex64, slope: Complex64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= slope;
        }
        Self { v, d }
    }
    fn exp(self) -> Self {
        let v = self.v.exp();
        self.map(v, v)
    }
    fn ln(self) -> Self {
        self.map(self.v.ln(), 1.0 / self.v)
    }
    fn cos(self) -> Self {
        self.map(self.v.cos(), -self.v.sin())
    }
    fn sin(self) -> Self {
        self.map(self.v.sin(), self.v.cos())
    }
    fn scale(self, k: Complex64) -> Self {
        self.map(self.v * k, k)
    }
}

impl Add for Dual {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for (x, y) in self.d.iter_mut().zip(o.d) {
            *x += y;
        }
        self
    }
}
impl Add<f64> for Dual {
    type Output = Self;
    fn add(mut self, o: f64) -> Self {
        self.v += o;
        self
    }
}
impl Sub for Dual {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        for (x, y) in self.d.iter_mut().zip(o.d) {
            *x -= y;
        }
        self
    }
}
impl WindowNumber for Dual {
    fn ln(self) -> Self {
        Dual::ln(self)
    }
}

impl Neg for Dual {
    type Output = Self;
    fn neg(self) -> Self {
        self.scale(Complex64::new(-1.0, 0.0))
    }
}
impl Mul for Dual {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut d = [ZERO; THETA];
        for (k, x) in d.iter_mut().enumerate() {
            *x = self.d[k] * o.v + self.v * o.d[k];
        }
        Self { v: self.v * o.v, d }
    }
}
impl Mul<f64> for Dual {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        self.scale(Complex64::new(o, 0.0))
    }
}
impl Div for Dual {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inverse = 1.0 / o.v;
        let v = self.v * inverse;
        let mut d = [ZERO; THETA];
        for (k, x) in d.iter_mut().enumerate() {
            *x = (self.d[k] - v * o.d[k]) * inverse;
        }
        Self { v, d }
    }
}

/// theta in dual arithmetic, each component seeded in its own slot.
struct Coefficients {
    b1: Dual,
    b2: Dual,
    w1: Dual,
    w2: Dual,
    v1: Dual,
    v2: Dual,
    gamma: Dual,
    a: Dual,
    c: Dual,
    /// The reduced form of equal bodies (b2 is not used; b1 stands for both).
    reduced: bool,
    /// gamma = 1: x = q exactly.
    integer: bool,
    /// e^{i gamma pi}, the phase of q^gamma on the upper lip.
    lip: Dual,
}

/// P, P', L, L' and M at one point (the coefficients' forms of [`super::transform`]).
struct Forms {
    p: Dual,
    dp: Dual,
    l: Dual,
    dl: Dual,
    m: Dual,
}

impl Coefficients {
    fn new(theta: &[f64; THETA], reduced: bool) -> Self {
        let seed = |k: usize| Dual::seed(theta[k], k);
        let gamma = seed(GAMMA);
        let a = (seed(A_SCALED).ln() * gamma).exp();
        let c = a / seed(XI);
        let angle = gamma * PI;
        let lip = Dual {
            v: Complex64::new(angle.cos().v.re, angle.sin().v.re),
            d: {
                let (cos, sin) = (angle.cos(), angle.sin());
                let mut d = [ZERO; THETA];
                for (k, v) in d.iter_mut().enumerate() {
                    *v = Complex64::new(cos.d[k].re, sin.d[k].re);
                }
                d
            },
        };
        Self {
            b1: seed(B1),
            b2: seed(B2),
            w1: seed(W1),
            w2: seed(W2),
            v1: seed(V1),
            v2: seed(V2),
            gamma,
            a,
            c,
            reduced,
            integer: theta[GAMMA] == 1.0,
            lip,
        }
    }

    fn forms(&self, q: Dual) -> Forms {
        if self.reduced {
            let b = self.b1;
            Forms {
                p: q * (q + b),
                dp: q * 2.0 + b,
                l: self.w1 + self.w2,
                dl: Dual::real(0.0),
                m: self.v2 - self.v1,
            }
        } else {
            let (b1, b2) = (self.b1, self.b2);
            let sum = b1 + b2;
            let product = b1 * b2;
            Forms {
                p: q * (q * (q + sum) + product),
                dp: q * (q * 3.0 + sum * 2.0) + product,
                l: (self.w1 + self.w2) * q + self.w2 * b1 + self.w1 * b2,
                dl: self.w1 + self.w2,
                m: (self.v2 - self.v1) * q + self.v2 * b1 - self.v1 * b2,
            }
        }
    }

    /// q^gamma on the principal sheet.
    fn power(&self, q: Dual) -> Dual {
        if self.integer {
            q
        } else {
            (q.ln() * self.gamma).exp()
        }
    }

    /// D, D_q and M at q.
    fn at(&self, q: Dual) -> (Dual, Dual, Dual) {
        self.at_power(q, self.power(q))
    }

    /// D, D_u and M at u = ln q on the sheet of u (q^gamma = e^{gamma u}), which may be beyond
    /// the lip.
    fn at_log(&self, u: Dual) -> (Dual, Dual, Dual) {
        let q = u.exp();
        let x = if self.integer {
            q
        } else {
            (u * self.gamma).exp()
        };
        let (d, d_q, m) = self.at_power(q, x);
        (d, d_q * q, m)
    }

    /// D, D_q and M at q, given x = q^gamma on the sheet wanted.
    fn at_power(&self, q: Dual, x: Dual) -> (Dual, Dual, Dual) {
        let f = self.forms(q);
        let denominator = self.c * x + 1.0;
        let rho = (self.a * x + 1.0) / denominator;
        let rho_x = (self.a - self.c) / (denominator * denominator);
        let x_q = if self.integer {
            Dual::real(1.0)
        } else {
            self.gamma * x / q
        };
        let d = f.p * rho + f.l;
        let d_q = f.dp * rho + f.p * rho_x * x_q + f.dl;
        (d, d_q, f.m)
    }

    /// d c_j / d theta of a window's nodes ([`Window`]): the window stays fixed in s while the
    /// zero q_k moves by dq = -D_theta / D_u (in u = ln q) and its residue R with it, so the
    /// pole term's Legendre sums and the regular part W g_j (h - p)(s_j) are differentiated as
    /// they stand (the spike's tails outside the window stay with the ordinary nodes).
    fn window_derivative(&self, window: &Window) -> Vec<(f64, [f64; THETA])> {
        let (d, d_u, _) = self.at_log(Dual::constant(window.u));
        let mut du = [ZERO; THETA];
        for (k, x) in du.iter_mut().enumerate() {
            *x = -d.d[k] / d_u.v;
        }
        let u = Dual { v: window.u, d: du };
        let (_, d_u, m) = self.at_log(u);
        let q = u.exp();
        let residue = m * q / d_u;
        // The value as the rule has it (its branch), the motion of the zero.
        let offset = Dual {
            v: window.offset,
            d: q.d,
        };
        let sums = window_pole_sums(residue, offset, window.half_s);
        let mut rows: Vec<(f64, [f64; THETA])> = window
            .nodes
            .iter()
            .zip(sums)
            .map(|(&(s, _), sum)| (s, sum.d.map(|d| d.im / PI)))
            .collect();
        for (s, weight) in window.regular_nodes() {
            let h = self.cut_density(s.ln());
            let pole = residue / (q + s);
            let mut row = [0.0; THETA];
            for (k, o) in row.iter_mut().enumerate() {
                *o = weight * (h.d[k].re / s - pole.d[k].im / PI);
            }
            rows.push((s, row));
        }
        rows
    }

    /// The cut density h(x) = -(1/pi) Im[M/D](s e^{+i pi}) s at s = e^x, on the upper lip.
    fn cut_density(&self, x: f64) -> Dual {
        let s = x.exp();
        let q = Dual::real(-s);
        let f = self.forms(q);
        // q^g = s^g e^{i g pi}, built on the upper lip explicitly.
        let power = (self.gamma * x).exp() * self.lip;
        let rho = (self.a * power + 1.0) / (self.c * power + 1.0);
        let d = f.p * rho + f.l;
        let ratio = f.m / d;
        // -(1/pi) s Im(ratio).
        let mut out = Dual::real(-ratio.v.im * s / PI);
        for (k, v) in out.d.iter_mut().enumerate() {
            *v = Complex64::new(-ratio.d[k].im * s / PI, 0.0);
        }
        out
    }
}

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

/// The derivatives of one pole term.
#[derive(Debug, Clone)]
struct PoleDerivative {
    q: Complex64,
    residue: Complex64,
    weight: f64,
    dq: [Complex64; THETA],
    dresidue: [Complex64; THETA],
}

/// The parameter-independent part of the derivatives at one time ([`ForceDerivatives::probe`]).
struct Probe {
    t: f64,
    jet: Jet,
    gradient: [[f64; THETA]; 3],
    integral: f64,
}

/// The tangents of theta, Omega and E0 along one request field.
#[derive(Debug, Clone, Copy)]
struct Tangent {
    theta: [f64; THETA],
    omega: f64,
    e0: f64,
}

/// Exact derivatives of a solution's contact force with respect to the request fields.
#[derive(Debug, Clone)]
pub struct ForceDerivatives<'a> {
    solution: &'a Solution,
    poles: Vec<PoleDerivative>,
    /// dc_j / dtheta for the cut rule's coefficients.
    cut: Vec<[f64; THETA]>,
    reduced: bool,
    /// Tangents of every parameter, in [`Parameter::ALL`]'s order; `None` where the force has no
    /// derivative.
    tangents: Vec<Option<Tangent>>,
}

/// theta of a scenario, the components of the scaled transform before they are combined.
fn theta_of(scenario: &Scenario, seed: Option<Parameter>) -> ([Real; THETA], Real, Real) {
    let (h, i, c) = (scenario.head(), scenario.impactor(), scenario.contact());
    let is = |p: Parameter| seed == Some(p);
    let r0 = Real::new(c.radius(), is(Parameter::ContactRadius));
    let e0 = Real::new(c.e0(), is(Parameter::ContactE0));
    let e_inf = Real::new(c.e_inf(), is(Parameter::ContactEInf));
    let gamma = Real::new(c.gamma(), is(Parameter::ContactGamma));
    let tau_eps = Real::new(c.tau_eps(), is(Parameter::ContactTauEps));
    // BodyDerived::of: (B, m) of one shell.
    let body = |fields: [(f64, Parameter); 6]| {
        let [radius, thickness, density, modulus, poisson, velocity] =
            fields.map(|(v, p)| Real::new(v, is(p)));
        let g1 = (modulus / (density * (poisson * poisson).scale(-1.0).plus(1.0))).sqrt();
        let g2 = (modulus / (poisson.plus(1.0).scale(2.0) * density)).sqrt();
        let ratio = r0 / radius;
        let damping = Real::new(2.0, false) / r0 * (ratio * ratio * g1 + g2);
        let mass = density * r0 * r0 * thickness.scale(PI);
        (damping, mass, velocity)
    };
    use Parameter as P;
    let (bh, mh, vh) = body([
        (h.radius(), P::HeadRadius),
        (h.thickness(), P::HeadThickness),
        (h.density(), P::HeadDensity),
        (h.youngs_modulus(), P::HeadYoungsModulus),
        (h.poisson_ratio(), P::HeadPoissonRatio),
        (h.velocity(), P::HeadVelocity),
    ]);
    let (bi, mi, vi) = body([
        (i.radius(), P::ImpactorRadius),
        (i.thickness(), P::ImpactorThickness),
        (i.density(), P::ImpactorDensity),
        (i.youngs_modulus(), P::ImpactorYoungsModulus),
        (i.poisson_ratio(), P::ImpactorPoissonRatio),
        (i.velocity(), P::ImpactorVelocity),
    ]);
    let omega = (e_inf / mh + e_inf / mi).sqrt();
    let omega2 = omega * omega;
    let theta = [
        bh / omega,
        bi / omega,
        e0 / mh / omega2,
        e0 / mi / omega2,
        vh,
        vi,
        gamma,
        e0 / e_inf,
        tau_eps * omega,
    ];
    (theta, omega, e0)
}

impl Solution {
    /// The exact derivatives of this solution's force; `scenario` must be the one solved.
    pub fn derivatives<'a>(&'a self, scenario: &Scenario) -> ForceDerivatives<'a> {
        let (values, _, _) = theta_of(scenario, None);
        let theta = values.map(|r| r.v);
        let reduced = self.transform.b1 == self.transform.b2;
        let spring = self.transform.a == self.transform.c;
        let coefficients = Coefficients::new(&theta, reduced);
        let poles = self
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
                let (theta, omega, e0) = theta_of(scenario, Some(p));
                let tangent = Tangent {
                    theta: theta.map(|r| r.d),
                    omega: omega.d,
                    e0: e0.d,
                };
                let bound = (tangent.theta[GAMMA] != 0.0 && theta[GAMMA].v == 1.0)
                    || (tangent.theta[XI] != 0.0 && spring);
                let split = reduced && tangent.theta[B1] != tangent.theta[B2];
                (!bound && !split && tangent.theta.iter().all(|v| v.is_finite())).then_some(tangent)
            })
            .collect();
        ForceDerivatives {
            solution: self,
            poles,
            cut,
            reduced,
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
        if self.reduced {
            out[B2] = 0.0;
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
                    let inner: f64 = gradient
                        .iter()
                        .zip(&tangent.theta)
                        .map(|(g, d)| g * d)
                        .sum();
                    let value = (tangent.e0 / e0 - tangent.omega / solution.omega) * jet.value
                        + inner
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
        let project = |d: &[f64; THETA], t: &Tangent| -> f64 {
            (0..THETA)
                .filter(|&k| !(self.reduced && k == B2))
                .map(|k| d[k] * t.theta[k])
                .sum()
        };
        // Per parameter, its weight on each cut node: contiguous, so that the sums over the
        // nodes are dot products with one buffer of decays, which vectorise.
        let cut_columns: Vec<Vec<f64>> = live
            .iter()
            .map(|t| self.cut.iter().map(|dc| project(dc, t)).collect())
            .collect();
        let poles: Vec<(Vec<Complex64>, Vec<Complex64>)> = self
            .poles
            .iter()
            .map(|pole| {
                let along = |d: &[Complex64; THETA]| -> Vec<Complex64> {
                    live.iter()
                        .map(|t| {
                            (0..THETA)
                                .filter(|&k| !(self.reduced && k == B2))
                                .map(|k| d[k] * t.theta[k])
                                .sum()
                        })
                        .collect()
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
        if self.reduced {
            for row in &mut out {
                row[B2] = 0.0;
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
        let inner = |row: &[f64; THETA]| -> f64 {
            row.iter().zip(&tangent.theta).map(|(g, d)| g * d).sum()
        };
        let relative = tangent.e0 / e0 - tangent.omega / omega;
        let force = solution.force_scale
            * (relative * jet.value + inner(&gradient[0]) + jet.slope * t * tangent.omega);
        let rate =
            tangent.e0 * jet.slope + e0 * (inner(&gradient[1]) + jet.curvature * t * tangent.omega);
        // int_0^t F = (E0 / Omega^2) H(Omega t).
        let scale = e0 / (omega * omega);
        let integral = scale
            * ((tangent.e0 / e0 - 2.0 * tangent.omega / omega) * probe.integral
                + inner(&gradient[2])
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

    fn tangent(&self, parameter: Parameter) -> Option<Tangent> {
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

    fn with(s: &Scenario, p: Parameter, value: f64) -> Scenario {
        let (mut h, mut i, mut c) = (*s.head(), *s.impactor(), *s.contact());
        match p {
            Parameter::HeadRadius => h.radius = value,
            Parameter::HeadThickness => h.thickness = value,
            Parameter::HeadDensity => h.density = value,
            Parameter::HeadYoungsModulus => h.youngs_modulus = value,
            Parameter::HeadPoissonRatio => h.poisson_ratio = value,
            Parameter::HeadVelocity => h.velocity = value,
            Parameter::ImpactorRadius => i.radius = value,
            Parameter::ImpactorThickness => i.thickness = value,
            Parameter::ImpactorDensity => i.density = value,
            Parameter::ImpactorYoungsModulus => i.youngs_modulus = value,
            Parameter::ImpactorPoissonRatio => i.poisson_ratio = value,
            Parameter::ImpactorVelocity => i.velocity = value,
            Parameter::ContactRadius => c.radius = value,
            Parameter::ContactE0 => c.e0 = value,
            Parameter::ContactEInf => c.e_inf = value,
            Parameter::ContactGamma => c.gamma = value,
            Parameter::ContactTauEps => c.tau_eps = value,
        }
        Scenario::new(h, i, c).unwrap()
    }

    /// Central differences of the solver's model force, step `relative` of the value (or of 1
    /// for the velocities).
    fn central(s: &Scenario, p: Parameter, times: &[f64], relative: f64) -> Vec<f64> {
        let x = p.value(s);
        let step = relative * if x == 0.0 { 1.0 } else { x.abs() };
        let up = Solution::new(&with(s, p, x + step)).unwrap();
        let down = Solution::new(&with(s, p, x - step)).unwrap();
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
        let derivatives = solution.derivatives(s).summaries(&Parameter::ALL, &summary);
        for (p, exact) in Parameter::ALL.into_iter().zip(derivatives) {
            let Some(exact) = exact else {
                assert!(p == Parameter::ContactGamma && s.contact().gamma() == 1.0);
                continue;
            };
            let x = p.value(s);
            let step = 1e-5 * if x == 0.0 { 1.0 } else { x.abs() };
            let figures = |value: f64| {
                let s = with(s, p, value);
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
        let (force, gradient) = derivatives.force_and_gradient(&Parameter::ALL, &times, end);
        let separate = derivatives.contact_force(&Parameter::ALL, &times, end);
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

    #[test]
    fn fractional_contact_matches_central_differences() {
        let s = scenario([0.012, 5e9, 6e9, 0.6, 1e-6], 0.08);
        check(&s, &Parameter::ALL);
    }

    #[test]
    fn strongly_relaxing_contact_matches_central_differences() {
        let s = scenario([0.01, 1e9, 6e9, 0.35, 3e-6], 0.08);
        check(&s, &Parameter::ALL);
    }

    #[test]
    fn gamma_one_matches_central_differences_except_gamma() {
        let s = scenario([0.012, 5e9, 6e9, 1.0, 1e-6], 0.08);
        let solution = Solution::new(&s).unwrap();
        let all = solution
            .derivatives(&s)
            .model_force(&Parameter::ALL, &[1e-5]);
        let gamma = Parameter::ALL
            .iter()
            .position(|&p| p == Parameter::ContactGamma)
            .unwrap();
        assert!(all[gamma].is_none());
        let others: Vec<Parameter> = Parameter::ALL
            .into_iter()
            .filter(|&p| p != Parameter::ContactGamma)
            .collect();
        check(&s, &others);
    }

    /// A zero 7e-8 rad from the lip, near the head's damping rate (the cut rule gives it a
    /// window), which moves along the cut fast as the damping rates change: the window's rule
    /// must move with it (0.4 % errors before it did).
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
        check(&s, &Parameter::ALL);
        check_summary(&s);
        // The one-pass form carries the window's rows as well.
        let times: Vec<f64> = (1..60).map(|k| 1e-7 * k as f64).collect();
        let separate = solution
            .derivatives(&s)
            .contact_force(&Parameter::ALL, &times, None);
        let (_, together) =
            solution
                .derivatives(&s)
                .force_and_gradient(&Parameter::ALL, &times, None);
        for (a, b) in separate.iter().zip(&together) {
            let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
            let size = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * size, "{x} against {y}");
            }
        }
    }
}
