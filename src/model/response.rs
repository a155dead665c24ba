//! The answer of `POST /impact` and `head-impact solve`, field for field.

use serde::Serialize;
use utoipa::ToSchema;

/// Contact force history and its summary figures.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ImpactResponse {
    /// Largest contact force on [0, contact_duration] (N); over [0, horizon] if the contact
    /// does not end within the horizon.
    #[schema(example = 10632.696509931726)]
    pub peak_force: f64,
    /// Time at which the peak force is reached (s).
    #[schema(example = 1.0976193061460783e-6)]
    pub time_of_peak: f64,
    /// First time after t = 0 at which the contact force returns to zero (s); `null` if it does
    /// not within `horizon`.
    #[schema(example = 2.3414120820722504e-6)]
    pub contact_duration: Option<f64>,
    /// Integral of the contact force over the contact (N s); over [0, horizon] if the contact
    /// does not end within it.
    #[schema(example = 0.015834818303195834)]
    pub impulse: f64,
    /// How far in time the end of the contact was sought (s): 200 / sqrt(Omega_inf1^2 +
    /// Omega_inf2^2), about 30 periods of the contact oscillation.
    #[schema(example = 1.4543e-4)]
    pub horizon: f64,
    /// The force history at the requested times; F = 0 after the contact ends.
    pub history: History,
    /// Derived physical quantities of the two bodies and the contact.
    pub derived: DerivedResponse,
    /// Every pole of the Laplace-transformed contact force on the principal sheet
    /// (|arg p| < pi), removable zeros excluded (1/s).
    pub poles: Vec<ComplexNumber>,
}

/// Columnar force history.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct History {
    /// Times (s).
    #[schema(example = json!([0.0, 1.1707060410361253e-7]))]
    pub time: Vec<f64>,
    /// Contact force at each time (N).
    #[schema(example = json!([0.0, 1928.0432229431956]))]
    pub force: Vec<f64>,
}

/// A complex number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct ComplexNumber {
    /// Real part (1/s).
    #[schema(example = -226044.4)]
    pub re: f64,
    /// Imaginary part (1/s).
    #[schema(example = 1245180.2)]
    pub im: f64,
}

/// Derived quantities of one body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct BodyDerivedResponse {
    /// Quasi-longitudinal wave speed G1 = sqrt(E / (rho (1 - nu^2))) (m/s), eq. (10).
    #[schema(example = 1896.0625535006645)]
    pub longitudinal_wave_speed: f64,
    /// Quasi-transverse wave speed G2 = sqrt(E / (2 (1 + nu) rho)) (m/s), eq. (14).
    #[schema(example = 1184.0906851449806)]
    pub transverse_wave_speed: f64,
    /// Wave-radiation damping rate B = (2 / r0)(r0^2 / R^2 G1 + G2) (1/s).
    #[schema(example = 204458.68209979092)]
    pub wave_damping_rate: f64,
    /// Mass of the contact domain m = rho pi r0^2 h (kg).
    #[schema(example = 0.006016778250155172)]
    pub contact_mass: f64,
    /// Omega_0^2 = e0 / m (1/s^2).
    #[schema(example = 835164566663.2979)]
    pub omega0_squared: f64,
    /// Omega_inf^2 = e_inf / m (1/s^2).
    #[schema(example = 945688832699.3363)]
    pub omega_inf_squared: f64,
}

/// Derived quantities of the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct DerivedResponse {
    /// Body 1, the head.
    pub head: BodyDerivedResponse,
    /// Body 2, the impactor.
    pub impactor: BodyDerivedResponse,
    /// Retardation time tau_sigma = tau_eps (e_inf / e0)^(1/gamma) (s).
    #[schema(example = 1.2301564096970038e-6)]
    pub tau_sigma: f64,
}

impl From<crate::model::BodyDerived> for BodyDerivedResponse {
    fn from(d: crate::model::BodyDerived) -> Self {
        Self {
            longitudinal_wave_speed: d.longitudinal_wave_speed,
            transverse_wave_speed: d.transverse_wave_speed,
            wave_damping_rate: d.wave_damping_rate,
            contact_mass: d.contact_mass,
            omega0_squared: d.omega0_squared,
            omega_inf_squared: d.omega_inf_squared,
        }
    }
}

impl From<crate::model::Derived> for DerivedResponse {
    fn from(d: crate::model::Derived) -> Self {
        Self {
            head: d.head.into(),
            impactor: d.impactor.into(),
            tau_sigma: d.tau_sigma,
        }
    }
}
