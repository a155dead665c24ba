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
//! `None` for: `contact.gamma` at gamma = 1 (the bound; a cut appears below it), and
//! `contact.e0` and `contact.e_inf` at the spring E0 = E_inf (the bound; a cut appears below
//! it). Equal bodies have every derivative: a field that moves the two damping rates apart
//! adds a pole on the cut to the derivative's transform (`coefficients`).

mod chain;
mod coefficients;
mod dual;
mod force;
mod summary;

/// A numeric field the force depends on: a row of the scenario's field table.
pub use crate::domain::Field as Parameter;
pub use force::ForceDerivatives;
pub use summary::SummaryDerivatives;
