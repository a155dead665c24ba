//! The Laplace transform of the contact force in scaled variables.
//!
//! With Omega = sqrt(Winf_1 + Winf_2), q = p / Omega, b_a = B_a / Omega, w_a = W0_a / Omega^2,
//! x = q^gamma (principal branch), a = (tau_eps Omega)^gamma and c = (tau_sig Omega)^gamma = a / xi,
//! xi = E0 / E_inf, dividing (37) and its numerator by Omega^3 (1 + (p tau_sig)^gamma) gives
//!
//! ```text
//! F_bar(p) = (E0 / Omega^2) M(q) / D(q)
//! D(q)     = P(q) rho(x) + L(q)
//! P(q)     = q (q + b1)(q + b2),   L(q) = (w1 + w2) q + w2 b1 + w1 b2
//! M(q)     = (V02 - V01) q + V02 b1 - V01 b2
//! rho(x)   = (1 + a x) / (1 + c x) = xi + (1 - xi) / (1 + c x)
//! F(t)     = (E0 / Omega) G(Omega t),   G = inverse Laplace transform of M / D
//! ```
//!
//! Zeros of D are the zeros of f_hat of (37) (the factor 1 + (p tau_sig)^gamma has none on the
//! principal sheet for gamma < 1). When b1 = b2 = b, q = -b is a common zero of D and M (a
//! removable singularity on the cut); it is divided out exactly:
//!
//! ```text
//! P(q) = q (q + b),   L = w1 + w2,   M = V02 - V01
//! ```

use num_complex::Complex64;

/// Coefficients of the scaled transform M / D.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Transform {
    /// P(q), ascending coefficients, degree `p_degree`.
    pub p: [f64; 4],
    pub p_degree: usize,
    /// L(q) = l[0] + l[1] q.
    pub l: [f64; 2],
    /// M(q) = m[0] + m[1] q.
    pub m: [f64; 2],
    pub gamma: f64,
    pub xi: f64,
    /// a = (tau_eps Omega)^gamma and c = a / xi.
    pub a: f64,
    pub c: f64,
    pub b1: f64,
    pub b2: f64,
    /// cos(g pi), sin(g pi): the direction of q^g on the upper lip.
    pub lip_cos: f64,
    pub lip_sin: f64,
}

/// Values of D and its derivatives at one point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DValue {
    pub d: Complex64,
    /// dD/du with q = e^u.
    pub d_du: Complex64,
    /// Sum of the magnitudes of the terms of D, which cancel at a zero.
    pub magnitude: f64,
}

/// |z|, by sqrt(|z|^2) when that neither overflows nor underflows (hypot is several times
/// slower and only needed at the extremes).
pub(crate) fn modulus(z: Complex64) -> f64 {
    let square = z.norm_sqr();
    if square.is_normal() {
        square.sqrt()
    } else {
        z.norm()
    }
}

fn horner_c(coefficients: &[f64], q: Complex64) -> Complex64 {
    coefficients
        .iter()
        .rev()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * q + c)
}

fn derivative_c(coefficients: &[f64], q: Complex64) -> Complex64 {
    coefficients
        .iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(Complex64::new(0.0, 0.0), |acc, (k, &c)| {
            acc * q + c * k as f64
        })
}

impl Transform {
    /// Builds the scaled transform. `equal_damping` selects the reduced form.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        b1: f64,
        b2: f64,
        w1: f64,
        w2: f64,
        v1: f64,
        v2: f64,
        gamma: f64,
        xi: f64,
        scaled_tau_eps: f64,
    ) -> Self {
        let a = scaled_tau_eps.powf(gamma);
        let c = a / xi;
        let (lip_sin, lip_cos) = (gamma * std::f64::consts::PI).sin_cos();
        let closing = v2 - v1;
        if b1 == b2 {
            Self {
                p: [0.0, b1, 1.0, 0.0],
                p_degree: 2,
                l: [w1 + w2, 0.0],
                m: [closing, 0.0],
                gamma,
                xi,
                a,
                c,
                b1,
                b2,
                lip_cos,
                lip_sin,
            }
        } else {
            Self {
                p: [0.0, b1 * b2, b1 + b2, 1.0],
                p_degree: 3,
                l: [w2 * b1 + w1 * b2, w1 + w2],
                m: [v2 * b1 - v1 * b2, closing],
                gamma,
                xi,
                a,
                c,
                b1,
                b2,
                lip_cos,
                lip_sin,
            }
        }
    }

    /// The pole of rho (1 + c q^g = 0) nearest the upper lip, as u = ln q on the second sheet:
    /// u = (-ln c + i pi) / g.
    pub fn rho_pole_log(&self) -> Complex64 {
        Complex64::new(-self.c.ln(), std::f64::consts::PI) / self.gamma
    }

    /// G'(0+) = lim q^2 M / D = (V02 - V01) / xi: the initial slope of the scaled force, a
    /// measure of its size (P is monic and M has degree deg P - 2).
    pub fn initial_slope(&self) -> f64 {
        self.m[self.p_degree - 2] / self.xi
    }

    fn p_coefficients(&self) -> &[f64] {
        &self.p[..=self.p_degree]
    }

    /// rho and d rho / dx at x = q^gamma.
    fn rho(&self, x: Complex64) -> (Complex64, Complex64) {
        let denominator = 1.0 + self.c * x;
        let relaxing = (1.0 - self.xi) / denominator;
        let rho = relaxing + self.xi;
        let rho_x = -relaxing * self.c / denominator;
        (rho, rho_x)
    }

    /// D and dD/du at q = e^u, x = e^(gamma u): u's imaginary part selects the sheet.
    pub fn at_log(&self, u: Complex64) -> DValue {
        let r = u.re.exp();
        if u.im == std::f64::consts::PI {
            // The upper lip, where most of the counting contour runs: q = -r exactly (no
            // rounded e^{i pi}) and q^g = r^g e^{i g pi} with its direction precomputed, which
            // saves two sincos of the general point.
            let power = (self.gamma * u.re).exp();
            let x = Complex64::new(power * self.lip_cos, power * self.lip_sin);
            return self.at(Complex64::new(-r, 0.0), r, x);
        }
        let q = Complex64::from_polar(r, u.im);
        let x = (u * self.gamma).exp();
        self.at(q, r, x)
    }

    /// D and dD/du at a point q of modulus r with its power x = q^gamma given explicitly.
    fn at(&self, q: Complex64, r: f64, x: Complex64) -> DValue {
        let (rho, rho_x) = self.rho(x);
        let p = horner_c(self.p_coefficients(), q);
        let dp = derivative_c(self.p_coefficients(), q);
        let l = Complex64::new(self.l[0], 0.0) + q * self.l[1];
        let d = p * rho + l;
        // dD/du = q dD/dq, with dx/du = gamma x.
        let d_du = q * dp * rho + p * rho_x * x * self.gamma + q * self.l[1];
        // The size of the individual terms, which cancel at a zero.
        let p_terms = self
            .p_coefficients()
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * r + c.abs());
        DValue {
            d,
            d_du,
            magnitude: p_terms * modulus(rho) + self.l[0].abs() + self.l[1].abs() * r,
        }
    }

    /// M(q).
    pub fn numerator(&self, q: Complex64) -> Complex64 {
        Complex64::new(self.m[0], 0.0) + q * self.m[1]
    }

    /// -(1/pi) Im[M/D](s e^{+i pi}) s at s = e^x: the cut integrand in x = ln s at t = 0.
    ///
    /// The point is built on the upper lip explicitly (arg q = +pi, q^g = s^g e^{i g pi}), never
    /// by rounding e^{i pi}, which may land on the lower lip. Real arithmetic throughout: on the
    /// lip only rho is complex.
    #[inline(always)]
    pub fn cut_density_log(&self, x: f64) -> f64 {
        self.cut_density_at(x, super::decay::exp(x))
    }

    /// [`Self::cut_density_log`] with s = e^x given (`decay::exp`'s, as the batch returns it).
    #[inline(always)]
    fn cut_density_at(&self, x: f64, s: f64) -> f64 {
        let sg = super::decay::exp(self.gamma * x);
        // 1 + c q^g, and rho = xi + (1 - xi) / (1 + c q^g).
        let den_re = 1.0 + self.c * sg * self.lip_cos;
        let den_im = self.c * sg * self.lip_sin;
        let scale = (1.0 - self.xi) / (den_re * den_re + den_im * den_im);
        let rho_re = self.xi + scale * den_re;
        let rho_im = -scale * den_im;
        // All four coefficients (p[3] = 0 for the reduced form): a fixed trip count vectorises.
        let p: f64 = self.p.iter().rev().fold(0.0, |acc, &c| acc * -s + c);
        let d_re = rho_re * p + (self.l[0] - s * self.l[1]);
        let d_im = rho_im * p;
        let m = self.m[0] - s * self.m[1];
        // Im(m / d) = -m Im(d) / |d|^2 for real m.
        let im = -m * d_im / (d_re * d_re + d_im * d_im);
        -im * s * std::f64::consts::FRAC_1_PI
    }

    /// [`Self::cut_density_log`] at each of `x`, into `out`, and s = e^x into `s`: one loop
    /// that vectorises (the nodes of the cut rule are these s, no second exponential).
    pub fn cut_density_log_many<const N: usize>(
        &self,
        x: &[f64; N],
        out: &mut [f64; N],
        s: &mut [f64; N],
    ) {
        super::simd::vectorised(CutDensities {
            transform: self,
            x,
            out,
            s,
        });
    }

    /// The polynomial of the gamma = 1 case: f(q) = P(q)(1 + a q) + L(q)(1 + c q), numerator
    /// N(q) = M(q)(1 + c q); when a = c the common factor 1 + a q is divided out.
    pub fn polynomial_form(&self) -> (Vec<f64>, Vec<f64>) {
        let p = self.p_coefficients();
        let l = &self.l;
        let m = &self.m;
        let mut f = vec![0.0; p.len() + 1];
        let mut n = vec![0.0; 3];
        if self.a == self.c {
            for (i, &pi) in p.iter().enumerate() {
                f[i] += pi;
            }
            f[0] += l[0];
            f[1] += l[1];
            n[0] = m[0];
            n[1] = m[1];
        } else {
            for (i, &pi) in p.iter().enumerate() {
                f[i] += pi;
                f[i + 1] += pi * self.a;
            }
            f[0] += l[0];
            f[1] += l[1] + l[0] * self.c;
            f[2] += l[1] * self.c;
            n[0] = m[0];
            n[1] = m[1] + m[0] * self.c;
            n[2] = m[1] * self.c;
        }
        while f.len() > 1 && *f.last().unwrap_or(&1.0) == 0.0 {
            f.pop();
        }
        while n.len() > 1 && *n.last().unwrap_or(&1.0) == 0.0 {
            n.pop();
        }
        (f, n)
    }
}

/// The kernel of [`Transform::cut_density_log_many`] (see `simd`).
struct CutDensities<'a, const N: usize> {
    transform: &'a Transform,
    x: &'a [f64; N],
    out: &'a mut [f64; N],
    s: &'a mut [f64; N],
}

impl<const N: usize> pulp::WithSimd for CutDensities<'_, N> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        for ((out, s), &x) in self.out.iter_mut().zip(self.s.iter_mut()).zip(self.x) {
            *s = super::decay::exp(x);
            *out = self.transform.cut_density_at(x, *s);
        }
    }
}

/// Evaluates a real polynomial (ascending coefficients) and its derivative at a complex point.
pub(crate) fn polynomial_and_derivative(
    coefficients: &[f64],
    q: Complex64,
) -> (Complex64, Complex64) {
    (horner_c(coefficients, q), derivative_c(coefficients, q))
}
