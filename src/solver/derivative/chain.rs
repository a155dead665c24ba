//! The chain rule from the request fields to theta, Omega and E0: the derived quantities
//! ([`crate::domain::Derived`]) again, in dual arithmetic with one field seeded,
//!
//! ```text
//! B = (2 / r0) ((r0 / R)^2 g1 + g2),   g1 = sqrt(E / (rho (1 - nu^2))),   g2 = sqrt(E / (2 (1 + nu) rho))
//! m = pi rho r0^2 h,   Omega = sqrt(E_inf / m_head + E_inf / m_impactor)
//! theta = (B_head / Omega, B_impactor / Omega, E0 / (m_head Omega^2), E0 / (m_impactor Omega^2),
//!          V_head, V_impactor, gamma, E0 / E_inf, tau_eps Omega)
//! ```
//!
//! In the rigid model B = 0 and m is the body's mass M (`head.mass`, `impactor.mass`).

use super::dual::{Real, THETA};
use crate::domain::Field as Parameter;
use crate::domain::{Model, Scenario};
use std::f64::consts::PI;

/// The tangents of theta, Omega and E0 along one request field.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tangent {
    pub(super) theta: [f64; THETA],
    pub(super) omega: f64,
    pub(super) e0: f64,
}

impl Tangent {
    /// sum_k x_k dtheta_k: the change along this tangent of what `x` gives per component of
    /// theta (a theta-gradient, or a pole's dq and dR).
    pub(super) fn along<T>(&self, x: &[T; THETA]) -> T
    where
        T: Copy + std::ops::Mul<f64, Output = T> + std::iter::Sum<T>,
    {
        x.iter().zip(&self.theta).map(|(&x, &d)| x * d).sum()
    }
}

/// theta of a scenario, the components of the scaled transform before they are combined.
pub(super) fn theta_of(
    scenario: &Scenario,
    seed: Option<Parameter>,
) -> ([Real; THETA], Real, Real) {
    use Parameter as P;
    // Each field as a dual number, its tangent seeded when it is the one differentiated.
    // A field the model does not have is never asked for (its tangent is `None` upstream).
    let real = |p: Parameter| Real::new(scenario.get(p).unwrap_or(f64::NAN), seed == Some(p));
    let r0 = real(P::ContactRadius);
    let e0 = real(P::ContactE0);
    let e_inf = real(P::ContactEInf);
    let gamma = real(P::ContactGamma);
    let tau_eps = real(P::ContactTauEps);
    // BodyDerived::of: (B, m) of one shell.
    let body = |fields: [Parameter; 6]| {
        let [radius, thickness, density, modulus, poisson, velocity] = fields.map(real);
        let g1 = (modulus / (density * (poisson * poisson).scale(-1.0).plus(1.0))).sqrt();
        let g2 = (modulus / (poisson.plus(1.0).scale(2.0) * density)).sqrt();
        let ratio = r0 / radius;
        let damping = Real::new(2.0, false) / r0 * (ratio * ratio * g1 + g2);
        let mass = density * r0 * r0 * thickness.scale(PI);
        (damping, mass, velocity)
    };
    let rigid =
        |mass: Parameter, velocity: Parameter| (Real::new(0.0, false), real(mass), real(velocity));
    let ((bh, mh, vh), (bi, mi, vi)) = match scenario.model() {
        Model::Rigid => (
            rigid(P::HeadMass, P::HeadVelocity),
            rigid(P::ImpactorMass, P::ImpactorVelocity),
        ),
        Model::Shells => (
            body([
                P::HeadRadius,
                P::HeadThickness,
                P::HeadDensity,
                P::HeadYoungsModulus,
                P::HeadPoissonRatio,
                P::HeadVelocity,
            ]),
            body([
                P::ImpactorRadius,
                P::ImpactorThickness,
                P::ImpactorDensity,
                P::ImpactorYoungsModulus,
                P::ImpactorPoissonRatio,
                P::ImpactorVelocity,
            ]),
        ),
    };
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
