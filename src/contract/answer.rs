//! The answer of `POST /impact` and `head-impact solve`, field for field.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Contact force history and its summary figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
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
    /// Omega_inf2^2) (200 / sqrt(e_inf / m_r) for the rigid model), about 30 periods of the
    /// contact oscillation.
    #[schema(example = 1.4543e-4)]
    pub horizon: f64,
    /// The force history at the requested times; F = 0 after the contact ends. Absent from a
    /// summary answer (`"history": false`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<History>,
    /// Derived physical quantities of the two bodies and the contact, by model.
    pub derived: ModelDerivedResponse,
    /// Every pole of the Laplace-transformed contact force on the principal sheet
    /// (|arg p| < pi), removable zeros excluded (1/s).
    pub poles: Vec<ComplexNumber>,
    /// Injury-relevant figures of this contact pulse: of the shock stage in the `shells`
    /// model, of the whole impact in the `rigid` model.
    pub severity: ImpactSeverity,
    /// Present when the request says `"sensitivities": true`: how each figure moves with
    /// each numeric request field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivities: Option<Sensitivities>,
    /// The `rigid` model's bodies after they separate; absent for the `shells` model and when
    /// the contact does not end within the horizon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separation: Option<Separation>,
    /// What the answer means and inputs that look like mistakes, each with a code; an answer
    /// with warnings is still a full answer.
    pub warnings: Vec<Warning>,
}

/// The bodies of the `rigid` model after the contact ends (M1 dv1 = -M2 dv2 = impulse).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Separation {
    /// Coefficient of restitution e = (v1 - v2) / (V02 - V01), dimensionless (1): 1 for the
    /// spring e0 = e_inf, below 1 for a contact that dissipates. Range: >= 0.
    #[schema(example = 0.62)]
    pub restitution: f64,
    /// The head's velocity after separation, V01 + impulse / M1 (m/s).
    #[schema(example = 4.3)]
    pub head_velocity: f64,
    /// The impactor's velocity after separation, V02 - impulse / M2 (m/s).
    #[schema(example = 1.2)]
    pub impactor_velocity: f64,
}

/// What a warning is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum WarningCode {
    /// The `shells` model's figures are those of the shock stage (the contact domains,
    /// microseconds), not of the whole impact.
    ShockStageOnly,
    /// The contact does not end within the horizon: the figures are over [0, horizon].
    ContactNotEnded,
    /// A closing speed above 30 m/s: a speed in km/h given as m/s?
    VelocityUnits,
    /// A Young's modulus below 1e6 Pa: a modulus in GPa or MPa given as Pa?
    YoungsModulusUnits,
    /// A shell thicker than half its radius, outside the thin-shell theory of the model.
    ThickShell,
    /// A rigid head mass outside 1 to 20 kg: a mass in grams, or of the whole body?
    HeadMassUnits,
}

/// A non-fatal remark on an answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Warning {
    /// What the warning is about (no unit).
    pub code: WarningCode,
    /// The request field it concerns, if one (`impactor.velocity`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The warning in words (no unit).
    pub message: String,
}

/// Most bytes of one history number in JSON with its comma (`-2.2250738585072014e-308,`).
const NUMBER_BYTES: usize = 25;
/// Most bytes of an answer besides its history numbers: the figures, derived quantities, poles,
/// severity block and sensitivities (about 2.6 KB without sensitivities and 10.5 KB with them
/// for the reference cases).
const FIXED_BYTES: usize = 16 * 1024;

/// An upper bound of the bytes of the `POST /impact` answer of `case`, known before it is
/// solved: what the answer-size limits (`limits.max_answer_bytes`) and the answer memory
/// budget weigh a request by.
pub fn answer_bytes_bound(case: &crate::domain::ImpactCase) -> usize {
    largest_answer_bytes(if case.history() {
        case.output().times_count()
    } else {
        0
    })
}

/// [`answer_bytes_bound`] of any answer whose history has `samples` times.
pub fn largest_answer_bytes(samples: usize) -> usize {
    FIXED_BYTES.saturating_add(samples.saturating_mul(2 * NUMBER_BYTES))
}

impl ImpactResponse {
    /// The answer as JSON, the exact bytes of a 200 body, without spare capacity.
    ///
    /// The buffer is sized once for the history (a number takes at most 25 bytes with its
    /// comma) and the rest, instead of doubling from 128 bytes through seven copies.
    ///
    /// # Errors
    /// The answer cannot be serialized (a bug).
    pub fn to_json(&self) -> serde_json::Result<Vec<u8>> {
        let numbers = self
            .history
            .as_ref()
            .map_or(0, |h| h.time.len() + h.force.len());
        let mut body = Vec::with_capacity(4096 + NUMBER_BYTES * numbers);
        serde_json::to_writer(&mut body, self)?;
        // The cache weighs bodies by length: spare capacity would be memory it does not count.
        body.shrink_to_fit();
        Ok(body)
    }
}

/// The derivative of one figure y with respect to one request field x, and its elasticity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Sensitivity {
    /// dy/dx, exact (forward-mode differentiation of the residues and the cut integral; the
    /// figure's SI unit per the field's SI unit).
    #[schema(example = 1.2e-6)]
    pub derivative: f64,
    /// d ln y / d ln x = (dy/dx) x / y (1); null where x or y is 0.
    #[schema(example = 0.42)]
    pub elasticity: Option<f64>,
}

/// One figure's sensitivities, keyed by the field's path (`head.radius` ... `contact.tau_eps`,
/// `head_mass`; no unit of its own); null where the figure has no derivative along the field
/// (gamma at 1, e0 and e_inf at the spring e0 = e_inf, a contact that does not end).
pub type FigureSensitivities = std::collections::BTreeMap<String, Option<Sensitivity>>;

/// For each figure, its derivative and elasticity with respect to every numeric field.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Sensitivities {
    /// Of peak_force (N per the field's unit).
    pub peak_force: FigureSensitivities,
    /// Of time_of_peak (s per the field's unit).
    pub time_of_peak: FigureSensitivities,
    /// Of contact_duration (s per the field's unit); null entries when the contact does not
    /// end.
    pub contact_duration: FigureSensitivities,
    /// Of impulse (N s per the field's unit).
    pub impulse: FigureSensitivities,
    /// Of severity.rigid_head_acceleration.hic15.value (1 per the field's unit), its best
    /// window held fixed.
    pub hic15: FigureSensitivities,
}

/// Columnar force history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct History {
    /// Times (s).
    #[schema(example = json!([0.0, 1.1707060410361253e-7]))]
    pub time: Vec<f64>,
    /// Contact force at each time (N).
    #[schema(example = json!([0.0, 1928.0432229431956]))]
    pub force: Vec<f64>,
}

/// A complex number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ComplexNumber {
    /// Real part (1/s).
    #[schema(example = -226044.4)]
    pub re: f64,
    /// Imaginary part (1/s).
    #[schema(example = 1245180.2)]
    pub im: f64,
}

/// Derived quantities of one body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DerivedResponse {
    /// Body 1, the head.
    pub head: BodyDerivedResponse,
    /// Body 2, the impactor.
    pub impactor: BodyDerivedResponse,
    /// Retardation time tau_sigma = tau_eps (e_inf / e0)^(1/gamma) (s).
    #[schema(example = 1.2301564096970038e-6)]
    pub tau_sigma: f64,
}

/// Derived quantities of the `rigid` model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RigidDerivedResponse {
    /// Reduced mass m_r = M1 M2 / (M1 + M2) (kg).
    #[schema(example = 2.368)]
    pub reduced_mass: f64,
    /// Angular frequency of the relaxed contact, sqrt(e0 / m_r) (rad/s).
    #[schema(example = 205.5)]
    pub relaxed_frequency: f64,
    /// Angular frequency of the unrelaxed contact, sqrt(e_inf / m_r) (rad/s).
    #[schema(example = 410.9)]
    pub unrelaxed_frequency: f64,
    /// Retardation time tau_sigma = tau_eps (e_inf / e0)^(1/gamma) (s).
    #[schema(example = 0.0016)]
    pub tau_sigma: f64,
}

/// Derived quantities of the scenario: the shells' (wave speeds, contact domains) or the rigid
/// bodies' (reduced mass, natural frequencies).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum ModelDerivedResponse {
    /// The `shells` model.
    Shells(DerivedResponse),
    /// The `rigid` model.
    Rigid(RigidDerivedResponse),
}

impl From<crate::domain::ModelDerived> for ModelDerivedResponse {
    fn from(d: crate::domain::ModelDerived) -> Self {
        match d {
            crate::domain::ModelDerived::Shells(d) => ModelDerivedResponse::Shells(d.into()),
            crate::domain::ModelDerived::Rigid(d) => {
                ModelDerivedResponse::Rigid(RigidDerivedResponse {
                    reduced_mass: d.reduced_mass,
                    relaxed_frequency: d.relaxed_frequency,
                    unrelaxed_frequency: d.unrelaxed_frequency,
                    tau_sigma: d.tau_sigma,
                })
            }
        }
    }
}

impl From<crate::domain::BodyDerived> for BodyDerivedResponse {
    fn from(d: crate::domain::BodyDerived) -> Self {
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

impl From<crate::domain::Derived> for DerivedResponse {
    fn from(d: crate::domain::Derived) -> Self {
        Self {
            head: d.head.into(),
            impactor: d.impactor.into(),
            tau_sigma: d.tau_sigma,
        }
    }
}

/// A Head Injury Criterion and the window that attains it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct HicResponse {
    /// max over windows [t1, t2] of (t2 - t1) [mean acceleration in g]^2.5, t in s
    /// (dimensionless by convention). Range: >= 0; 0 when no window has a positive mean.
    #[schema(minimum = 0.0, example = 683.2)]
    pub value: f64,
    /// Start of the maximizing window (s). Range: within the record; t1 = t2 = the first time
    /// when the value is 0.
    #[schema(example = 0.0032)]
    pub t1: f64,
    /// End of the maximizing window (s). Range: t1 <= t2 <= t1 + the window limit.
    #[schema(example = 0.0099)]
    pub t2: f64,
}

/// The 3 ms clip levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ClipResponse {
    /// Largest acceleration held throughout some 3 ms interval (g). Range: between the
    /// smallest and the largest acceleration of the record.
    #[schema(example = 61.4)]
    pub continuous: f64,
    /// Largest acceleration exceeded for 3 ms in total, not necessarily at once (g). Range:
    /// >= continuous, <= the peak.
    #[schema(example = 63.0)]
    pub cumulative: f64,
}

/// The largest acceleration and its time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PeakResponse {
    /// Largest acceleration (g). Range: any finite number.
    #[schema(example = 82.5)]
    pub value: f64,
    /// Its time (s); the first, if it repeats. Range: within the record.
    #[schema(example = 0.0065)]
    pub time: f64,
}

/// One AIS level of a risk curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RiskProbability {
    /// The injury level "AISn+": an Abbreviated Injury Scale level of n or more (as "AIS3+").
    #[schema(example = "AIS3+")]
    pub level: String,
    /// Probability of an injury at this level or above (1, a fraction). Range: 0 to 1.
    #[schema(minimum = 0.0, maximum = 1.0, example = 0.2551)]
    pub probability: f64,
}

/// A published head-injury risk curve evaluated at this pulse's HIC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RiskCurveResponse {
    /// Name of the curve.
    #[schema(example = "Prasad-Mertz logistic")]
    pub name: String,
    /// Where the curve and its coefficients are published.
    #[schema(example = "Prasad P., Mertz H. J., SAE Technical Paper 851246 (1985)")]
    pub citation: String,
    /// The HIC variant the curve is fitted to and is evaluated on ("HIC15").
    #[schema(example = "HIC15")]
    pub hic_window: String,
    /// The HIC value the curve was evaluated at (dimensionless). Range: >= 0.
    #[schema(minimum = 0.0, example = 700.0)]
    pub hic: f64,
    /// Probability of each AIS level or above, lowest level first.
    pub probabilities: Vec<RiskProbability>,
}

/// Head injury criteria of one acceleration pulse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CriteriaResponse {
    /// HIC over windows of at most 15 ms (exactly 15 ms included), exact on the
    /// piecewise-linear interpolant of the samples (or on the model's continuous force).
    pub hic15: HicResponse,
    /// HIC over windows of at most 36 ms.
    pub hic36: HicResponse,
    /// Gadd Severity Index, integral of a^2.5 dt with a in g; negative accelerations count
    /// as 0 (g^2.5 s, reported as a number). Range: >= 0.
    #[schema(minimum = 0.0, example = 1012.7)]
    pub gsi: f64,
    /// The 3 ms clip; `null` when the record (or the contact) is shorter than 3 ms.
    pub clip_3ms: Option<ClipResponse>,
    /// Peak acceleration (g) and its time (s).
    pub peak_acceleration: PeakResponse,
    /// AIS risk from published curves of HIC15.
    pub risk: Vec<RiskCurveResponse>,
}

/// The filter that was applied before the criteria.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FilterResponse {
    /// SAE J211 channel frequency class (Hz). Range: 60, 180, 600 or 1000.
    #[schema(example = 1000)]
    pub cfc: u64,
    /// What was done.
    #[schema(
        example = "SAE J211-1 Appendix C: 2nd-order Butterworth, forward then backward (4 poles, no phase shift); each pass starts in the steady state of its first sample"
    )]
    pub method: String,
}

/// The answer of `POST /severity`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SeverityResponse {
    /// Number of samples the criteria were computed on (1, a count). Range: >= 2.
    #[schema(minimum = 2, example = 1001)]
    pub samples: usize,
    /// The CFC filter applied to the acceleration first; `null` when none was asked for.
    pub filter: Option<FilterResponse>,
    /// The criteria of the (filtered) acceleration.
    #[serde(flatten)]
    pub criteria: CriteriaResponse,
}

/// Arrival of the head's wave fronts at the point opposite the contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AntipodeArrivalResponse {
    /// pi R1 / G1: the quasi-longitudinal front reaches the antipode of the contact (s).
    /// Range: > 0.
    #[schema(exclusive_minimum = 0.0, example = 1.3255e-4)]
    pub longitudinal: f64,
    /// pi R1 / G2: the quasi-transverse front reaches it (s). Range: > longitudinal.
    #[schema(exclusive_minimum = 0.0, example = 2.1225e-4)]
    pub transverse: f64,
}

/// Severity figures of the model's own contact pulse. The model covers the shock-interaction
/// stage of the impact only (for skull-like stiffnesses it lasts microseconds), so these
/// figures describe that stage, not the whole motion of the head.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ImpactSeverity {
    /// The head mass used (kg): the request's `head_mass` (4.5 by default) in the `shells`
    /// model, `head.mass` in the `rigid` model. Range: > 0.
    #[schema(exclusive_minimum = 0.0, example = 4.5)]
    pub head_mass: f64,
    /// Peak force over the contact-disk area, peak_force / (pi r0^2) (Pa). Range: >= 0.
    #[schema(minimum = 0.0, example = 23502736.4)]
    pub peak_contact_pressure: f64,
    /// Criteria of the rigid-head acceleration a = F(t) / head_mass during the contact,
    /// computed on the continuous solution F(t) (not only on the output samples). In the
    /// `shells` model the pulse lasts microseconds and its HIC describes the shock stage, not
    /// the whole head motion; in the `rigid` model it is the whole impact's.
    pub rigid_head_acceleration: CriteriaResponse,
    /// When the head's wave fronts reach the point opposite the contact, where the paper
    /// expects them to focus (contre-coup); `shells` model only (rigid bodies carry no waves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub antipode_arrival: Option<AntipodeArrivalResponse>,
    /// Velocity change of the head as a rigid body during the contact, impulse / head_mass
    /// (m/s). Range: >= 0 for an impact that pushes the head.
    #[schema(example = 0.0035188)]
    pub head_velocity_change: f64,
}

impl From<crate::severity::HicWindow> for HicResponse {
    fn from(w: crate::severity::HicWindow) -> Self {
        Self {
            value: w.value,
            t1: w.t1,
            t2: w.t2,
        }
    }
}

impl From<&crate::severity::Criteria> for CriteriaResponse {
    fn from(c: &crate::severity::Criteria) -> Self {
        let risk = crate::severity::CURVES
            .iter()
            .map(|curve| RiskCurveResponse {
                name: curve.name.to_owned(),
                citation: curve.citation.to_owned(),
                hic_window: curve.hic_window.to_owned(),
                hic: c.hic15.value,
                probabilities: curve
                    .probabilities(c.hic15.value)
                    .into_iter()
                    .map(|(n, probability)| RiskProbability {
                        level: format!("AIS{n}+"),
                        probability,
                    })
                    .collect(),
            })
            .collect();
        Self {
            hic15: c.hic15.into(),
            hic36: c.hic36.into(),
            gsi: c.gsi,
            clip_3ms: c.clip_3ms.map(|clip| ClipResponse {
                continuous: clip.continuous,
                cumulative: clip.cumulative,
            }),
            peak_acceleration: PeakResponse {
                value: c.peak.value,
                time: c.peak.time,
            },
            risk,
        }
    }
}

impl ImpactSeverity {
    /// The first figure of the block that is not a finite number, by its JSON path; `None` when
    /// all are finite. Extreme but admissible inputs (a head mass of 1e-300 kg, say) can push
    /// accelerations or pressures past the range of f64, and such an answer must be refused,
    /// not sent with nulls.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let a = &self.rigid_head_acceleration;
        // Walked in place: this runs on every solve, so no list is built.
        let fixed = [
            ("severity.head_mass", self.head_mass),
            ("severity.peak_contact_pressure", self.peak_contact_pressure),
            ("severity.head_velocity_change", self.head_velocity_change),
            (
                "severity.antipode_arrival.longitudinal",
                self.antipode_arrival.map_or(0.0, |a| a.longitudinal),
            ),
            (
                "severity.antipode_arrival.transverse",
                self.antipode_arrival.map_or(0.0, |a| a.transverse),
            ),
            ("severity.rigid_head_acceleration.gsi", a.gsi),
            (
                "severity.rigid_head_acceleration.peak_acceleration",
                a.peak_acceleration.value,
            ),
            (
                "severity.rigid_head_acceleration.peak_acceleration.time",
                a.peak_acceleration.time,
            ),
        ];
        let windows = [
            ("severity.rigid_head_acceleration.hic15", a.hic15),
            ("severity.rigid_head_acceleration.hic36", a.hic36),
        ]
        .into_iter()
        .flat_map(|(name, w)| [(name, w.value), (name, w.t1), (name, w.t2)]);
        let clip = a.clip_3ms.into_iter().flat_map(|clip| {
            let name = "severity.rigid_head_acceleration.clip_3ms";
            [(name, clip.continuous), (name, clip.cumulative)]
        });
        let risk = a.risk.iter().flat_map(|curve| {
            let name = "severity.rigid_head_acceleration.risk";
            std::iter::once((name, curve.hic)).chain(
                curve
                    .probabilities
                    .iter()
                    .map(move |p| (name, p.probability)),
            )
        });
        fixed
            .into_iter()
            .chain(windows)
            .chain(clip)
            .chain(risk)
            .find(|(_, x)| !x.is_finite())
            .map(|(name, _)| name)
    }
}

/// Liveness answer of GET /health.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// Always "ok" when the process answers.
    #[schema(example = "ok")]
    pub status: &'static str,
    /// Version of the service (the crate version).
    #[schema(example = "0.2.0")]
    pub version: &'static str,
}
