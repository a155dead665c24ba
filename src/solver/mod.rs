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

mod cut_sums;
pub(crate) mod decay;
pub mod derivative;
mod error;
mod grid;
pub mod locus;
pub(crate) mod quadrature;
pub(crate) mod roots;
pub(crate) mod simd;
mod solution;
mod summary;
pub(crate) mod transform;

pub use error::SolveError;
pub use solution::{Census, CountMethod, ForceWindow, Solution, Zero, ZeroKind};
pub use summary::Summary;
