//! Dual numbers: a value and its tangents, carried through the arithmetic by the chain rule,
//!
//! ```text
//! (a, da) (b, db) = (a b, da b + a db),   f((a, da)) = (f(a), f'(a) da)
//! ```
//!
//! [`Dual`] is complex with one tangent per component of theta (the slots below, in the
//! order of `chain::theta_of`); [`Real`] is real with one tangent, for the chain through the
//! derived quantities.

use crate::solver::quadrature::WindowNumber;
use num_complex::Complex64;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Components of theta.
pub(super) const THETA: usize = 9;
pub(super) const B1: usize = 0;
pub(super) const B2: usize = 1;
pub(super) const W1: usize = 2;
pub(super) const W2: usize = 3;
pub(super) const V1: usize = 4;
pub(super) const V2: usize = 5;
pub(super) const GAMMA: usize = 6;
pub(super) const XI: usize = 7;
pub(super) const A_SCALED: usize = 8;

/// A real number with one tangent: for the chain rule through the derived quantities.
#[derive(Debug, Clone, Copy)]
pub(super) struct Real {
    pub(super) v: f64,
    pub(super) d: f64,
}

impl Real {
    pub(super) fn new(v: f64, seeded: bool) -> Self {
        Self {
            v,
            d: if seeded { 1.0 } else { 0.0 },
        }
    }
    pub(super) fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        Self {
            v,
            d: self.d / (2.0 * v),
        }
    }
    pub(super) fn scale(self, k: f64) -> Self {
        Self {
            v: self.v * k,
            d: self.d * k,
        }
    }
    pub(super) fn plus(self, k: f64) -> Self {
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
pub(super) struct Dual {
    pub(super) v: Complex64,
    pub(super) d: [Complex64; THETA],
}

pub(super) const ZERO: Complex64 = Complex64::new(0.0, 0.0);

impl Dual {
    pub(super) fn constant(v: Complex64) -> Self {
        Self {
            v,
            d: [ZERO; THETA],
        }
    }
    pub(super) fn real(v: f64) -> Self {
        Self::constant(Complex64::new(v, 0.0))
    }
    pub(super) fn seed(v: f64, k: usize) -> Self {
        let mut d = [ZERO; THETA];
        d[k] = Complex64::new(1.0, 0.0);
        Self {
            v: Complex64::new(v, 0.0),
            d,
        }
    }
    /// The chain rule for a function with value `v` and derivative `slope` at self.v.
    pub(super) fn map(self, v: Complex64, slope: Complex64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= slope;
        }
        Self { v, d }
    }
    pub(super) fn exp(self) -> Self {
        let v = self.v.exp();
        self.map(v, v)
    }
    pub(super) fn ln(self) -> Self {
        self.map(self.v.ln(), 1.0 / self.v)
    }
    pub(super) fn cos(self) -> Self {
        self.map(self.v.cos(), -self.v.sin())
    }
    pub(super) fn sin(self) -> Self {
        self.map(self.v.sin(), self.v.cos())
    }
    pub(super) fn scale(self, k: Complex64) -> Self {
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
