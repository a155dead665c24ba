//! Domain types of an impact scenario, built only through validating constructors.
//!
//! A [`Scenario`] holds two [`Shell`]s (body 1, the head; body 2, the impactor) and the
//! [`Contact`] law between them. Every constructor returns `Result` with errors that name the
//! offending field by its JSON path (`head.thickness`, `contact.gamma`, ...), so a value of these
//! types is always physically admissible and every derived quantity of it is finite.
//!
//! [`ImpactRequest`] adds the output options and is parsed from JSON by
//! [`ImpactRequest::from_json_slice`], which reports every violated rule at once.

mod derived;
use shown::Num;
pub(crate) mod json;
mod parse;
pub mod response;
mod severity_request;
pub(crate) mod shown;
mod sweep;

pub use derived::{BodyDerived, Derived};
pub use parse::{FieldError, Limits, RequestError};
pub use severity_request::{AccelerationUnit, SeverityInput, SeverityRequest};
pub use sweep::{RangeScale, SweepPoint, SweepRequest, SWEEPABLE_FIELDS};

use std::hash::{Hash, Hasher};

/// One thin spherical shell, the head (body 1) or the impactor (body 2). SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shell {
    /// Mid-surface radius R (m).
    pub(crate) radius: f64,
    /// Wall thickness h (m).
    pub(crate) thickness: f64,
    /// Density rho (kg/m^3).
    pub(crate) density: f64,
    /// Young's modulus E (Pa).
    pub(crate) youngs_modulus: f64,
    /// Poisson's ratio nu (1).
    pub(crate) poisson_ratio: f64,
    /// Velocity V0 along the line of centres (m/s).
    pub(crate) velocity: f64,
}

impl Shell {
    /// Builds a shell, checking each parameter; `prefix` names the body in error paths.
    ///
    /// # Errors
    /// One [`FieldError`] per violated rule: every number finite; radius, thickness, density,
    /// Young's modulus > 0; thickness < radius; -1 < Poisson's ratio < 0.5.
    pub fn new(
        prefix: &str,
        radius: f64,
        thickness: f64,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        velocity: f64,
    ) -> Result<Self, Vec<FieldError>> {
        let mut errors = Vec::new();
        let field = |name: &str| format!("{prefix}.{name}");
        positive(&mut errors, &field("radius"), radius, "m");
        positive(&mut errors, &field("thickness"), thickness, "m");
        positive(&mut errors, &field("density"), density, "kg/m^3");
        positive(&mut errors, &field("youngs_modulus"), youngs_modulus, "Pa");
        if !poisson_ratio.is_finite() || poisson_ratio <= -1.0 || poisson_ratio >= 0.5 {
            errors.push(FieldError::new(
                field("poisson_ratio"),
                format!(
                    "must lie strictly between -1 and 0.5, got {}",
                    Num(poisson_ratio)
                ),
            ));
        }
        if !velocity.is_finite() {
            errors.push(FieldError::new(
                field("velocity"),
                "must be a finite number (m/s)",
            ));
        }
        if errors.is_empty() && thickness >= radius {
            errors.push(FieldError::new(
                field("thickness"),
                format!(
                    "must be smaller than the radius {} m, got {} m",
                    Num(radius),
                    Num(thickness)
                ),
            ));
        }
        if errors.is_empty() {
            Ok(Self {
                radius,
                thickness,
                density,
                youngs_modulus,
                poisson_ratio,
                velocity,
            })
        } else {
            Err(errors)
        }
    }

    /// Mid-surface radius R (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Wall thickness h (m).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }
    /// Density rho (kg/m^3).
    pub fn density(&self) -> f64 {
        self.density
    }
    /// Young's modulus E (Pa).
    pub fn youngs_modulus(&self) -> f64 {
        self.youngs_modulus
    }
    /// Poisson's ratio nu.
    pub fn poisson_ratio(&self) -> f64 {
        self.poisson_ratio
    }
    /// Initial velocity V0 (m/s).
    pub fn velocity(&self) -> f64 {
        self.velocity
    }
}

/// The fractional standard linear solid of the contact disk, eq. (31).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact-disk radius r0 (m).
    pub(crate) radius: f64,
    /// Relaxed stiffness E0 (N/m).
    pub(crate) e0: f64,
    /// Unrelaxed stiffness E_inf (N/m), >= E0.
    pub(crate) e_inf: f64,
    /// Fractional order gamma, 0 < gamma <= 1.
    pub(crate) gamma: f64,
    /// Relaxation time tau_eps (s).
    pub(crate) tau_eps: f64,
}

impl Contact {
    /// Builds the contact law.
    ///
    /// # Errors
    /// One [`FieldError`] per violated rule: radius > 0, e0 > 0, e_inf >= e0, 0 < gamma <= 1,
    /// tau_eps > 0, all finite. (The bound radius <= the smaller shell radius is checked by
    /// [`Scenario::new`], which knows the shells.)
    pub fn new(
        radius: f64,
        e0: f64,
        e_inf: f64,
        gamma: f64,
        tau_eps: f64,
    ) -> Result<Self, Vec<FieldError>> {
        let mut errors = Vec::new();
        positive(&mut errors, "contact.radius", radius, "m");
        positive(&mut errors, "contact.e0", e0, "N/m");
        if !e_inf.is_finite() {
            errors.push(FieldError::new(
                "contact.e_inf",
                "must be a finite number (N/m)",
            ));
        } else if e0.is_finite() && e_inf < e0 {
            errors.push(FieldError::new(
                "contact.e_inf",
                format!(
                    "must be at least e0 = {} N/m (unrelaxed >= relaxed), got {}",
                    Num(e0),
                    Num(e_inf)
                ),
            ));
        }
        if !gamma.is_finite() || gamma <= 0.0 || gamma > 1.0 {
            errors.push(FieldError::new(
                "contact.gamma",
                format!("must satisfy 0 < gamma <= 1, got {}", Num(gamma)),
            ));
        }
        positive(&mut errors, "contact.tau_eps", tau_eps, "s");
        if errors.is_empty() {
            Ok(Self {
                radius,
                e0,
                e_inf,
                gamma,
                tau_eps,
            })
        } else {
            Err(errors)
        }
    }

    /// Contact-disk radius r0 (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Relaxed stiffness E0 (N/m).
    pub fn e0(&self) -> f64 {
        self.e0
    }
    /// Unrelaxed stiffness E_inf (N/m).
    pub fn e_inf(&self) -> f64 {
        self.e_inf
    }
    /// Fractional order gamma.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// Relaxation time tau_eps (s).
    pub fn tau_eps(&self) -> f64 {
        self.tau_eps
    }
}

/// A complete, admissible impact: head, impactor and the contact between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    pub(crate) head: Shell,
    pub(crate) impactor: Shell,
    pub(crate) contact: Contact,
}

impl Scenario {
    /// Joins two shells and a contact law into a scenario.
    ///
    /// # Errors
    /// `contact.radius` larger than the smaller shell radius; `impactor.velocity` not greater
    /// than `head.velocity` (the bodies must approach); derived quantities that overflow
    /// the floating-point range (named by the field that drives them).
    pub fn new(head: Shell, impactor: Shell, contact: Contact) -> Result<Self, Vec<FieldError>> {
        let mut errors = Vec::new();
        let smaller = head.radius.min(impactor.radius);
        if contact.radius > smaller {
            errors.push(FieldError::new(
                "contact.radius",
                format!(
                    "must not exceed the smaller shell radius {} m, got {} m",
                    Num(smaller),
                    Num(contact.radius)
                ),
            ));
        }
        if impactor.velocity <= head.velocity {
            errors.push(FieldError::new(
                "impactor.velocity",
                format!(
                    "must be greater than head.velocity = {} m/s so that the bodies approach, got {} m/s",
                    Num(head.velocity),
                    Num(impactor.velocity)
                ),
            ));
        }
        if !(impactor.velocity - head.velocity).is_finite() {
            errors.push(FieldError::new(
                "impactor.velocity",
                "the closing speed impactor.velocity - head.velocity overflows",
            ));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let scenario = Self {
            head,
            impactor,
            contact,
        };
        derived::check_representable(&scenario)?;
        Ok(scenario)
    }

    /// Body 1, the head.
    pub fn head(&self) -> &Shell {
        &self.head
    }
    /// Body 2, the impactor.
    pub fn impactor(&self) -> &Shell {
        &self.impactor
    }
    /// The contact law.
    pub fn contact(&self) -> &Contact {
        &self.contact
    }
    /// Derived physical quantities (wave speeds, damping rates, masses, ...).
    pub fn derived(&self) -> Derived {
        Derived::of(self)
    }

    fn bits(&self) -> [u64; 17] {
        let s = |x: &Shell| {
            [
                x.radius,
                x.thickness,
                x.density,
                x.youngs_modulus,
                x.poisson_ratio,
                x.velocity,
            ]
        };
        let mut out = [0u64; 17];
        let values = s(&self.head).into_iter().chain(s(&self.impactor)).chain([
            self.contact.radius,
            self.contact.e0,
            self.contact.e_inf,
            self.contact.gamma,
            self.contact.tau_eps,
        ]);
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = canonical_bits(v);
        }
        out
    }
}

/// Which times the force history is reported at.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputSpec {
    /// `samples` equally spaced times on [0, t_end], both ends included; `t_end = None` means
    /// the contact duration (or the search horizon if the contact does not end).
    Grid { samples: usize, t_end: Option<f64> },
    /// Exactly these times (s), in the order given.
    Times(Vec<f64>),
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec::Grid {
            samples: OutputSpec::DEFAULT_SAMPLES,
            t_end: None,
        }
    }
}

impl OutputSpec {
    /// Number of samples when the request does not say.
    pub const DEFAULT_SAMPLES: usize = 256;
}

/// A validated `POST /impact` request: the scenario and the output options.
///
/// Equality and hashing compare floats by value (`1`, `1.0` and `1e0` are equal, and so are
/// `0` and `-0`), which makes this type the canonical cache key of a request.
#[derive(Debug, Clone)]
pub struct ImpactRequest {
    pub(crate) scenario: Scenario,
    pub(crate) output: OutputSpec,
    pub(crate) head_mass: HeadMass,
}

/// The mass of the head as a rigid body (kg), for the severity figures of `POST /impact`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadMass(f64);

impl HeadMass {
    /// 4.5 kg, the 50th-percentile adult head.
    pub const DEFAULT: HeadMass = HeadMass(4.5);

    /// A head mass in kilograms.
    ///
    /// # Errors
    /// A [`FieldError`] on `head_mass` unless the mass is finite and > 0.
    pub fn new(kilograms: f64) -> Result<Self, FieldError> {
        if kilograms.is_finite() && kilograms > 0.0 {
            Ok(Self(kilograms))
        } else {
            Err(FieldError::new(
                "head_mass",
                format!(
                    "must be a finite number greater than 0 (kg), got {}",
                    Num(kilograms)
                ),
            ))
        }
    }

    /// The mass (kg).
    pub fn kilograms(self) -> f64 {
        self.0
    }
}

impl Default for HeadMass {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ImpactRequest {
    /// Joins a scenario and output options, with the default head mass.
    pub fn new(scenario: Scenario, output: OutputSpec) -> Self {
        Self {
            scenario,
            output,
            head_mass: HeadMass::DEFAULT,
        }
    }
    /// The same request with another head mass.
    pub fn with_head_mass(self, head_mass: HeadMass) -> Self {
        Self { head_mass, ..self }
    }
    /// The head mass of the severity figures.
    pub fn head_mass(&self) -> HeadMass {
        self.head_mass
    }
    /// The impact scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The output options.
    pub fn output(&self) -> &OutputSpec {
        &self.output
    }
    /// The canonical key as a stream of words, without allocating: the scenario's 17 numbers,
    /// the head mass, then the output options behind a tag (0: grid, 1: times).
    fn key_parts(&self) -> impl Iterator<Item = u64> + '_ {
        let (tag, grid, times): (u64, [u64; 2], &[f64]) = match &self.output {
            OutputSpec::Grid { samples, t_end } => (
                0,
                [*samples as u64, t_end.map_or(u64::MAX, canonical_bits)],
                &[],
            ),
            OutputSpec::Times(times) => (1, [times.len() as u64, 0], times),
        };
        self.scenario
            .bits()
            .into_iter()
            .chain([canonical_bits(self.head_mass.0), tag])
            .chain(grid)
            .chain(times.iter().map(|&t| canonical_bits(t)))
    }
}

impl PartialEq for ImpactRequest {
    fn eq(&self, other: &Self) -> bool {
        self.key_parts().eq(other.key_parts())
    }
}
impl Eq for ImpactRequest {}
impl Hash for ImpactRequest {
    fn hash<H: Hasher>(&self, state: &mut H) {
        for part in self.key_parts() {
            state.write_u64(part);
        }
    }
}

fn canonical_bits(x: f64) -> u64 {
    // -0.0 and 0.0 are the same parameter value.
    if x == 0.0 {
        0
    } else {
        x.to_bits()
    }
}

fn positive(errors: &mut Vec<FieldError>, field: &str, value: f64, unit: &str) {
    if !value.is_finite() || value <= 0.0 {
        errors.push(FieldError::new(
            field,
            format!(
                "must be a finite number greater than 0 ({unit}), got {}",
                Num(value)
            ),
        ));
    }
}
