//! Derived physical quantities of a scenario.
//!
//! ```text
//! G1_a   = sqrt(E_a / (rho_a (1 - nu_a^2)))        quasi-longitudinal wave speed   (10)
//! G2_a   = sqrt(E_a / (2 (1 + nu_a) rho_a))        quasi-transverse wave speed     (14)
//! B_a    = (2 / r0) (r0^2 / R_a^2 G1_a + G2_a)     wave-radiation damping rate     (after 34)
//! m_a    = rho_a pi r0^2 h_a                        mass of the contact domain
//! W0_a   = E0 / m_a,   Winf_a = E_inf / m_a         Omega_0a^2, Omega_inf,a^2       (34)
//! tau_sigma = tau_eps (E_inf / E0)^(1/gamma)        from tau_eps^g / tau_sig^g = E0 / E_inf
//! ```
//!
//! The rigid-body model (MODEL.md, "The whole impact") replaces each contact domain's mass by
//! its body's mass M_a and has no radiation (B_a = 0):
//!
//! ```text
//! m_r = M1 M2 / (M1 + M2)                           reduced mass
//! w0 = sqrt(E0 / m_r),   w_inf = sqrt(E_inf / m_r)  relaxed and unrelaxed natural frequencies
//! ```

use super::bodies::{Contact, Shell};
use super::error::{FieldError, Num};
use super::fields::Field;
use std::f64::consts::PI;

/// Derived quantities of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDerived {
    /// Quasi-longitudinal wave speed G1 (m/s), eq. (10).
    pub longitudinal_wave_speed: f64,
    /// Quasi-transverse wave speed G2 (m/s), eq. (14).
    pub transverse_wave_speed: f64,
    /// Wave-radiation damping rate B (1/s).
    pub wave_damping_rate: f64,
    /// Mass of the contact domain m (kg).
    pub contact_mass: f64,
    /// Omega_0^2 = E0 / m (1/s^2).
    pub omega0_squared: f64,
    /// Omega_inf^2 = E_inf / m (1/s^2).
    pub omega_inf_squared: f64,
}

/// Derived quantities of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Body 1.
    pub head: BodyDerived,
    /// Body 2.
    pub impactor: BodyDerived,
    /// Retardation time tau_sigma (s).
    pub tau_sigma: f64,
}

/// Derived quantities of a rigid-body scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidDerived {
    /// Reduced mass m_r = M1 M2 / (M1 + M2) (kg).
    pub reduced_mass: f64,
    /// sqrt(E0 / m_r), the angular frequency of the relaxed contact (rad/s).
    pub relaxed_frequency: f64,
    /// sqrt(E_inf / m_r), the angular frequency of the unrelaxed contact (rad/s).
    pub unrelaxed_frequency: f64,
    /// Retardation time tau_sigma (s).
    pub tau_sigma: f64,
}

/// The derived quantities of a scenario, by its model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelDerived {
    Shells(Derived),
    Rigid(RigidDerived),
}

/// One body's coefficients in the equations of motion (34): what the solver needs of a body,
/// in either model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDynamics {
    /// Wave-radiation damping rate B (1/s); 0 for a rigid body.
    pub damping_rate: f64,
    /// E0 / m of the mass the contact force moves (1/s^2): the contact domain's, or the body's.
    pub omega0_squared: f64,
    /// E_inf / m (1/s^2).
    pub omega_inf_squared: f64,
    /// Initial velocity V0 (m/s).
    pub velocity: f64,
}

/// Both bodies' coefficients in the equations of motion, and tau_sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    pub head: BodyDynamics,
    pub impactor: BodyDynamics,
    /// Retardation time tau_sigma (s).
    pub tau_sigma: f64,
}

impl RigidDerived {
    /// The derived quantities of two rigid bodies of masses `m1`, `m2` (kg) and `contact`.
    pub fn of(m1: f64, m2: f64, contact: &Contact) -> Self {
        let reduced_mass = m1 * m2 / (m1 + m2);
        Self {
            reduced_mass,
            relaxed_frequency: (contact.e0 / reduced_mass).sqrt(),
            unrelaxed_frequency: (contact.e_inf / reduced_mass).sqrt(),
            tau_sigma: tau_sigma(contact),
        }
    }
}

fn tau_sigma(c: &Contact) -> f64 {
    c.tau_eps * (c.e_inf / c.e0).powf(1.0 / c.gamma)
}

impl BodyDerived {
    fn of(shell: &Shell, contact_radius: f64, e0: f64, e_inf: f64) -> Self {
        let e = shell.youngs_modulus;
        let rho = shell.density;
        let nu = shell.poisson_ratio;
        let longitudinal_wave_speed = (e / (rho * (1.0 - nu * nu))).sqrt();
        let transverse_wave_speed = (e / (2.0 * (1.0 + nu) * rho)).sqrt();
        let r0 = contact_radius;
        let ratio = r0 / shell.radius;
        let wave_damping_rate =
            (2.0 / r0) * (ratio * ratio * longitudinal_wave_speed + transverse_wave_speed);
        let contact_mass = rho * PI * r0 * r0 * shell.thickness;
        Self {
            longitudinal_wave_speed,
            transverse_wave_speed,
            wave_damping_rate,
            contact_mass,
            omega0_squared: e0 / contact_mass,
            omega_inf_squared: e_inf / contact_mass,
        }
    }

    fn is_representable(&self) -> bool {
        [
            self.longitudinal_wave_speed,
            self.transverse_wave_speed,
            self.wave_damping_rate,
            self.contact_mass,
            self.omega0_squared,
            self.omega_inf_squared,
        ]
        .iter()
        .all(|v| v.is_finite() && *v > 0.0)
    }
}

impl Derived {
    /// Computes the derived quantities of two shells and their contact.
    pub fn of(head: &Shell, impactor: &Shell, contact: &Contact) -> Self {
        let c = contact;
        Self {
            head: BodyDerived::of(head, c.radius, c.e0, c.e_inf),
            impactor: BodyDerived::of(impactor, c.radius, c.e0, c.e_inf),
            tau_sigma: tau_sigma(c),
        }
    }
}

/// Rejects rigid-body scenarios whose derived quantities leave the floating-point range.
pub(super) fn check_rigid_representable(
    m1: f64,
    m2: f64,
    contact: &Contact,
) -> Result<(), Vec<FieldError>> {
    let derived = RigidDerived::of(m1, m2, contact);
    let mut errors = Vec::new();
    let rates = [
        contact.e0 / m1,
        contact.e0 / m2,
        contact.e_inf / m1,
        contact.e_inf / m2,
    ];
    let omega = (contact.e_inf / m1 + contact.e_inf / m2).sqrt();
    if !(rates.iter().all(|r| r.is_finite() && *r > 0.0)
        && derived.reduced_mass.is_finite()
        && derived.reduced_mass > 0.0
        && (omega * contact.tau_eps).is_finite())
    {
        errors.push(FieldError::new(
            Field::HeadMass.path(),
            "E0 / M and E_inf (1/M1 + 1/M2) must be finite and positive; head.mass, \
             impactor.mass and contact.e_inf are too extreme together",
        ));
    }
    if !(derived.tau_sigma.is_finite() && derived.tau_sigma > 0.0) {
        errors.push(tau_sigma_error(derived.tau_sigma));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

fn tau_sigma_error(tau_sigma: f64) -> FieldError {
    FieldError::new(
        Field::ContactGamma.path(),
        format!(
            "tau_sigma = tau_eps (e_inf/e0)^(1/gamma) = {} s is not representable; \
             raise gamma or bring e_inf closer to e0",
            Num(tau_sigma)
        ),
    )
}

/// Rejects scenarios whose derived quantities leave the floating-point range.
pub(super) fn check_representable(
    head: &Shell,
    impactor: &Shell,
    contact: &Contact,
) -> Result<(), Vec<FieldError>> {
    let derived = Derived::of(head, impactor, contact);
    let mut errors = Vec::new();
    for (name, body) in [("head", &derived.head), ("impactor", &derived.impactor)] {
        if !body.is_representable() {
            errors.push(FieldError::new(
                format!("{name}.density"),
                format!(
                    "the derived wave speeds, damping rate, contact mass rho*pi*r0^2*h and \
                     Omega^2 = E/m of the {name} must be finite and positive; {name}.density, \
                     {name}.thickness, {name}.youngs_modulus and contact.radius are too extreme \
                     together"
                ),
            ));
        }
    }
    // The severity block reports when the waves reach the antipode of the head.
    let antipode = std::f64::consts::PI * head.radius;
    let slowest = derived.head.transverse_wave_speed;
    if errors.is_empty() && !(antipode.is_finite() && (antipode / slowest).is_finite()) {
        errors.push(FieldError::new(
            Field::HeadRadius.path(),
            "the antipode arrival time pi R / c of the head waves overflows; head.radius, \
             head.youngs_modulus and head.density are too extreme together",
        ));
    }
    let omega_sum = derived.head.omega_inf_squared + derived.impactor.omega_inf_squared;
    if errors.is_empty()
        && !(omega_sum.is_finite() && (omega_sum.sqrt() * contact.tau_eps).is_finite())
    {
        errors.push(FieldError::new(
            Field::ContactEInf.path(),
            "Omega_inf1^2 + Omega_inf2^2 = e_inf (1/m1 + 1/m2) overflows",
        ));
    }
    if !(derived.tau_sigma.is_finite() && derived.tau_sigma > 0.0) {
        errors.push(tau_sigma_error(derived.tau_sigma));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}
