//! The two shells and the contact law between them, each built only through a validating
//! constructor, so a value of these types is always physically admissible.

use super::error::{FieldError, Num};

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
    /// `Scenario::new`, which knows the shells.)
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
