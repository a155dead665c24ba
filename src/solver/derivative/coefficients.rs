//! theta in dual arithmetic, and from it the characteristic function, the numerator and the
//! cut density with their tangents:
//!
//! ```text
//! D(q) = P(q) rho(x) + L(q),   M(q) = (V2 - V1) q + V2 b1 - V1 b2,   x = q^gamma
//! P(q) = q (q + b1)(q + b2),   L(q) = (w1 + w2) q + w2 b1 + w1 b2
//! rho(x) = (1 + a x) / (1 + c x),   a = A^gamma,   c = a / xi
//! h(x) = -(1/pi) s Im[M / D](s e^{+i pi}),   s = e^x
//! ```
//!
//! (for equal bodies the reduced forms P = q (q + b1), L = w1 + w2, M = V2 - V1). A zero of D
//! moves by dq = -D_theta / D_q.
//!
//! # Equal bodies
//!
//! The reduced form divides out the factor q + b that D and M share at b1 = b2 = b. A change
//! that keeps b1 = b2 moves b (B1's slot); the antisymmetric change b1 = b + alpha,
//! b2 = b - alpha (B2's slot, with alpha = 0) does not keep the factor:
//!
//! ```text
//! D / (q + b) = q (q + b) rho + w1 + w2 + alpha (w2 - w1) / (q + b) + O(alpha^2)
//! M / (q + b) = V2 - V1 + alpha (V1 + V2) / (q + b)
//! dF_hat/dalpha = [(V1 + V2) D~ - (V2 - V1)(w2 - w1)] / ((q + b) D~^2),   D~ = q (q + b) rho + w1 + w2
//! ```
//!
//! Its pole q = -b lies on the cut, but D~(-b) = w1 + w2 on both lips, so the jump across
//! the cut stays finite there: the cut integral is an ordinary one (the rule's nodes, the
//! density in dual arithmetic), and the two lips' indentations around the pole add its full
//! residue, g0 e^{-b tau} with g0 = 2 (V1 w2 + V2 w1) / (w1 + w2)^2.

use super::dual::{Dual, A_SCALED, B1, B2, GAMMA, THETA, V1, V2, W1, W2, XI, ZERO};
use crate::solver::quadrature::{window_pole_sums, Window};
use num_complex::Complex64;
use std::f64::consts::PI;

/// theta in dual arithmetic, each component seeded in its own slot.
pub(super) struct Coefficients {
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

/// P, P', L, L' and M at one point (the coefficients' forms of [`crate::solver::transform`]).
struct Forms {
    p: Dual,
    dp: Dual,
    l: Dual,
    dl: Dual,
    m: Dual,
}

impl Coefficients {
    pub(super) fn new(theta: &[f64; THETA], reduced: bool) -> Self {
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
            // alpha, the antisymmetric change b1 = b + alpha, b2 = b - alpha, in B2's slot
            // (value 0): D / (q + b) and M / (q + b) to first order in it.
            let alpha = Dual {
                v: ZERO,
                d: self.b2.d,
            };
            let pole = Dual::real(1.0) / (q + b);
            let lean = alpha * (self.w2 - self.w1) * pole;
            Forms {
                p: q * (q + b),
                dp: q * 2.0 + b,
                l: self.w1 + self.w2 + lean,
                dl: -(lean * pole),
                m: self.v2 - self.v1 + alpha * (self.v1 + self.v2) * pole,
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

    /// The residue of dF_hat/dalpha at its pole q = -b on the cut (equal bodies): the pole
    /// term g0 e^{-b tau} that the rule's cut integral leaves out (module notes).
    pub(super) fn antisymmetric_residue(&self) -> f64 {
        let (w1, w2, v1, v2) = (self.w1.v.re, self.w2.v.re, self.v1.v.re, self.v2.v.re);
        2.0 * (v1 * w2 + v2 * w1) / ((w1 + w2) * (w1 + w2))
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
    pub(super) fn at(&self, q: Dual) -> (Dual, Dual, Dual) {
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
    pub(super) fn window_derivative(&self, window: &Window) -> Vec<(f64, [f64; THETA])> {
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
    pub(super) fn cut_density(&self, x: f64) -> Dual {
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
