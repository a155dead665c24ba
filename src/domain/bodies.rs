//! The bodies (two shells, or two rigid bodies) and the contact law between them, each built
//! only through a validating constructor, so a value of these types is always physically
//! admissible.

use super::error::{FieldError, Num};
use super::fields::{bound_errors, Field, Model, Part};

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
    /// One [`FieldError`] per violated rule: each number within its bound of the field table
    /// ([`super::fields::FIELDS`]), then thickness < radius.
    pub fn new(
        prefix: &str,
        radius: f64,
        thickness: f64,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        velocity: f64,
    ) -> Result<Self, Vec<FieldError>> {
        // Both shells have the rows of the head's names and bounds.
        let mut errors = bound_errors(
            prefix,
            Model::Shells,
            Part::Head,
            &[
                radius,
                thickness,
                density,
                youngs_modulus,
                poisson_ratio,
                velocity,
            ],
        );
        let field = |name: &str| format!("{prefix}.{name}");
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

/// The head (body 1) or the impactor (body 2) as a rigid body, in the model of the whole
/// impact. SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    /// Mass M (kg).
    pub(crate) mass: f64,
    /// Velocity V0 along the line of centres (m/s).
    pub(crate) velocity: f64,
}

impl RigidBody {
    /// Builds a rigid body; `prefix` names the body in error paths.
    ///
    /// # Errors
    /// One [`FieldError`] per number outside its bound of the field table.
    pub fn new(prefix: &str, mass: f64, velocity: f64) -> Result<Self, Vec<FieldError>> {
        // Both bodies have the rows of the head's names and bounds.
        let errors = bound_errors(prefix, Model::Rigid, Part::Head, &[velocity, mass]);
        if errors.is_empty() {
            Ok(Self { mass, velocity })
        } else {
            Err(errors)
        }
    }

    /// Mass M (kg).
    pub fn mass(&self) -> f64 {
        self.mass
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
    /// One [`FieldError`] per violated rule: each number within its bound of the field table
    /// ([`super::fields::FIELDS`]), and e_inf >= e0. (The bound radius <= the smaller shell radius is checked by
    /// `Scenario::new`, which knows the shells.)
    pub fn new(
        radius: f64,
        e0: f64,
        e_inf: f64,
        gamma: f64,
        tau_eps: f64,
    ) -> Result<Self, Vec<FieldError>> {
        let mut errors = bound_errors(
            "contact",
            Model::Shells,
            Part::Contact,
            &[radius, e0, e_inf, gamma, tau_eps],
        );
        if e_inf.is_finite() && e0.is_finite() && e_inf < e0 {
            // Listed where e_inf's own error would be.
            let at = errors
                .iter()
                .position(|e| e.field == "contact.gamma" || e.field == "contact.tau_eps")
                .unwrap_or(errors.len());
            errors.insert(
                at,
                FieldError::new(
                    Field::ContactEInf.path(),
                    format!(
                        "must be at least e0 = {} N/m (unrelaxed >= relaxed), got {}",
                        Num(e0),
                        Num(e_inf)
                    ),
                ),
            );
        }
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
