//! The chain rule from the request fields to theta, Omega and E0: the derived quantities
//! ([`crate::domain::Derived`]) again, in dual arithmetic with one field seeded,
//!
//! ```text
//! B = (2 / r0) ((r0 / R)^2 g1 + g2),   g1 = sqrt(E / (rho (1 - nu^2))),   g2 = sqrt(E / (2 (1 + nu) rho))
//! m = pi rho r0^2 h,   Omega = sqrt(E_inf / m_head + E_inf / m_impactor)
//! theta = (B_head / Omega, B_impactor / Omega, E0 / (m_head Omega^2), E0 / (m_impactor Omega^2),
//!          V_head, V_impactor, gamma, E0 / E_inf, tau_eps Omega)
//! ```

use super::dual::{Real, THETA};
use crate::domain::Field as Parameter;
use crate::domain::Scenario;
use std::f64::consts::PI;

/// The tangents of theta, Omega and E0 along one request field.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tangent {
    pub(super) theta: [f64; THETA],
    pub(super) omega: f64,
    pub(super) e0: f64,
}

/// theta of a scenario, the components of the scaled transform before they are combined.
pub(super) fn theta_of(
    scenario: &Scenario,
    seed: Option<Parameter>,
) -> ([Real; THETA], Real, Real) {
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
