//! A complete impact: head, impactor and the contact between them, in one of two models (two
//! shells, or two rigid bodies), with the rules that span them (the bodies approach; the
//! contact disk fits on both shells; every derived quantity is representable).

use super::bodies::{Contact, RigidBody, Shell};
use super::derived::{
    check_representable, check_rigid_representable, BodyDynamics, Derived, Dynamics, ModelDerived,
    RigidDerived,
};
use super::error::{FieldError, Num};
use super::fields::{Field, Model, Part};

/// The two bodies of a scenario, in its model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bodies {
    /// Two thin spherical shells (the paper's model).
    Shells { head: Shell, impactor: Shell },
    /// Two rigid bodies (the whole impact).
    Rigid {
        head: RigidBody,
        impactor: RigidBody,
    },
}

/// A complete, admissible impact: head, impactor and the contact between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    pub(crate) bodies: Bodies,
    pub(crate) contact: Contact,
}

impl Scenario {
    /// Joins two shells and a contact law into a scenario of the paper's model.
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
                Field::ContactRadius.path(),
                format!(
                    "must not exceed the smaller shell radius {} m, got {} m",
                    Num(smaller),
                    Num(contact.radius)
                ),
            ));
        }
        errors.extend(Self::approach_errors(head.velocity, impactor.velocity));
        if !errors.is_empty() {
            return Err(errors);
        }
        check_representable(&head, &impactor, &contact)?;
        Ok(Self {
            bodies: Bodies::Shells { head, impactor },
            contact,
        })
    }

    /// Joins two rigid bodies and a contact law into a scenario of the whole impact.
    ///
    /// # Errors
    /// `impactor.velocity` not greater than `head.velocity`; derived quantities that overflow
    /// the floating-point range.
    pub fn rigid(
        head: RigidBody,
        impactor: RigidBody,
        contact: Contact,
    ) -> Result<Self, Vec<FieldError>> {
        let errors = Self::approach_errors(head.velocity, impactor.velocity);
        if !errors.is_empty() {
            return Err(errors);
        }
        check_rigid_representable(head.mass, impactor.mass, &contact)?;
        Ok(Self {
            bodies: Bodies::Rigid { head, impactor },
            contact,
        })
    }

    /// The same bodies with another contact law, checked as every scenario is.
    ///
    /// # Errors
    /// The rules between the bodies and the contact (see [`Scenario::new`]).
    pub fn with_contact(&self, contact: Contact) -> Result<Self, Vec<FieldError>> {
        match self.bodies {
            Bodies::Shells { head, impactor } => Scenario::new(head, impactor, contact),
            Bodies::Rigid { head, impactor } => Scenario::rigid(head, impactor, contact),
        }
    }

    /// The rule on the two bodies alone: the impactor must move faster along the line of
    /// centres than the head, so that they approach. Checked by [`Scenario::new`]; callers that
    /// cannot build the contact (its own fields are invalid) still report it with this.
    pub fn approach_errors(head_velocity: f64, impactor_velocity: f64) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if impactor_velocity <= head_velocity {
            errors.push(FieldError::new(
                Field::ImpactorVelocity.path(),
                format!(
                    "must be greater than head.velocity = {} m/s so that the bodies approach, got {} m/s",
                    Num(head_velocity),
                    Num(impactor_velocity)
                ),
            ));
        }
        if !(impactor_velocity - head_velocity).is_finite() {
            errors.push(FieldError::new(
                Field::ImpactorVelocity.path(),
                "the closing speed impactor.velocity - head.velocity overflows",
            ));
        }
        errors
    }

    /// The model of this scenario.
    pub fn model(&self) -> Model {
        match self.bodies {
            Bodies::Shells { .. } => Model::Shells,
            Bodies::Rigid { .. } => Model::Rigid,
        }
    }

    /// The two bodies.
    pub fn bodies(&self) -> &Bodies {
        &self.bodies
    }

    /// The two shells, in the paper's model.
    pub fn shells(&self) -> Option<(&Shell, &Shell)> {
        match &self.bodies {
            Bodies::Shells { head, impactor } => Some((head, impactor)),
            Bodies::Rigid { .. } => None,
        }
    }

    /// Initial velocities (m/s) of the head and the impactor.
    pub fn velocities(&self) -> (f64, f64) {
        match &self.bodies {
            Bodies::Shells { head, impactor } => (head.velocity, impactor.velocity),
            Bodies::Rigid { head, impactor } => (head.velocity, impactor.velocity),
        }
    }

    /// The masses (kg) the contact force accelerates: the contact domains' in the paper's
    /// model (rho pi r0^2 h), the bodies' in the rigid one.
    pub fn moved_masses(&self) -> (f64, f64) {
        let d = self.dynamics();
        (
            self.contact.e0 / d.head.omega0_squared,
            self.contact.e0 / d.impactor.omega0_squared,
        )
    }

    /// The contact law.
    pub fn contact(&self) -> &Contact {
        &self.contact
    }

    /// Derived physical quantities of the model (wave speeds, damping rates, masses, ...).
    pub fn derived(&self) -> ModelDerived {
        match &self.bodies {
            Bodies::Shells { head, impactor } => {
                ModelDerived::Shells(Derived::of(head, impactor, &self.contact))
            }
            Bodies::Rigid { head, impactor } => {
                ModelDerived::Rigid(RigidDerived::of(head.mass, impactor.mass, &self.contact))
            }
        }
    }

    /// The shells' derived quantities, in the paper's model.
    pub fn shells_derived(&self) -> Option<Derived> {
        match self.derived() {
            ModelDerived::Shells(d) => Some(d),
            ModelDerived::Rigid(_) => None,
        }
    }

    /// The coefficients of the equations of motion, in either model.
    pub fn dynamics(&self) -> Dynamics {
        let c = &self.contact;
        match &self.bodies {
            Bodies::Shells { head, impactor } => {
                let d = Derived::of(head, impactor, c);
                let body = |b: &super::derived::BodyDerived, velocity| BodyDynamics {
                    damping_rate: b.wave_damping_rate,
                    omega0_squared: b.omega0_squared,
                    omega_inf_squared: b.omega_inf_squared,
                    velocity,
                };
                Dynamics {
                    head: body(&d.head, head.velocity),
                    impactor: body(&d.impactor, impactor.velocity),
                    tau_sigma: d.tau_sigma,
                }
            }
            Bodies::Rigid { head, impactor } => {
                let body = |b: &RigidBody| BodyDynamics {
                    damping_rate: 0.0,
                    omega0_squared: c.e0 / b.mass,
                    omega_inf_squared: c.e_inf / b.mass,
                    velocity: b.velocity,
                };
                Dynamics {
                    head: body(head),
                    impactor: body(impactor),
                    tau_sigma: RigidDerived::of(head.mass, impactor.mass, c).tau_sigma,
                }
            }
        }
    }
}

impl Scenario {
    /// The value of `field` (the accessor of the field table); `None` for a field this
    /// scenario's model does not have.
    pub fn get(&self, field: Field) -> Option<f64> {
        let c = &self.contact;
        let contact = match field {
            Field::ContactRadius => Some(c.radius),
            Field::ContactE0 => Some(c.e0),
            Field::ContactEInf => Some(c.e_inf),
            Field::ContactGamma => Some(c.gamma),
            Field::ContactTauEps => Some(c.tau_eps),
            _ => None,
        };
        if contact.is_some() {
            return contact;
        }
        match &self.bodies {
            Bodies::Shells {
                head: h,
                impactor: i,
            } => match field {
                Field::HeadRadius => Some(h.radius),
                Field::HeadThickness => Some(h.thickness),
                Field::HeadDensity => Some(h.density),
                Field::HeadYoungsModulus => Some(h.youngs_modulus),
                Field::HeadPoissonRatio => Some(h.poisson_ratio),
                Field::HeadVelocity => Some(h.velocity),
                Field::ImpactorRadius => Some(i.radius),
                Field::ImpactorThickness => Some(i.thickness),
                Field::ImpactorDensity => Some(i.density),
                Field::ImpactorYoungsModulus => Some(i.youngs_modulus),
                Field::ImpactorPoissonRatio => Some(i.poisson_ratio),
                Field::ImpactorVelocity => Some(i.velocity),
                _ => None,
            },
            Bodies::Rigid {
                head: h,
                impactor: i,
            } => match field {
                Field::HeadMass => Some(h.mass),
                Field::HeadVelocity => Some(h.velocity),
                Field::ImpactorMass => Some(i.mass),
                Field::ImpactorVelocity => Some(i.velocity),
                _ => None,
            },
        }
    }

    /// This scenario with `field` set to `value`, built and checked as every scenario is.
    ///
    /// # Errors
    /// The [`FieldError`]s of the changed scenario (the value out of its bound, a rule
    /// between fields broken, or a field the model does not have).
    pub fn with(&self, field: Field, value: f64) -> Result<Scenario, Vec<FieldError>> {
        let model = self.model();
        if !model.fields().contains(&field) {
            return Err(vec![FieldError::new(
                field.path(),
                format!("is not a field of the {} model", model.name()),
            )]);
        }
        let mut values = self.values();
        let at = model.fields().iter().position(|&f| f == field);
        values[at.unwrap_or_default()] = value;
        Scenario::from_values(model, &values)
    }

    /// The values of the model's fields, in the order of [`Model::fields`].
    pub fn values(&self) -> Vec<f64> {
        self.model()
            .fields()
            .iter()
            .map(|&field| self.get(field).unwrap_or(f64::NAN))
            .collect()
    }

    /// The scenario of `model` with `values` (in the order of [`Model::fields`]), built and
    /// checked.
    ///
    /// # Errors
    /// The [`FieldError`]s of the bodies, the contact and the scenario.
    pub fn from_values(model: Model, values: &[f64]) -> Result<Scenario, Vec<FieldError>> {
        let part = |part: Part| -> Vec<f64> {
            model
                .fields()
                .iter()
                .zip(values)
                .filter(|(field, _)| field.spec().part == part)
                .map(|(_, &v)| v)
                .collect()
        };
        let c = part(Part::Contact);
        let contact = Contact::new(c[0], c[1], c[2], c[3], c[4]);
        let joined = |errors: [Option<Vec<FieldError>>; 3]| -> Vec<FieldError> {
            errors.into_iter().flatten().flatten().collect()
        };
        match model {
            Model::Shells => {
                let shell = |p: Part| {
                    let v = part(p);
                    Shell::new(p.name(), v[0], v[1], v[2], v[3], v[4], v[5])
                };
                match (shell(Part::Head), shell(Part::Impactor), contact) {
                    (Ok(h), Ok(i), Ok(c)) => Scenario::new(h, i, c),
                    (h, i, c) => Err(joined([h.err(), i.err(), c.err()])),
                }
            }
            Model::Rigid => {
                // The rigid rows of a body: velocity, then mass.
                let body = |p: Part| {
                    let v = part(p);
                    RigidBody::new(p.name(), v[1], v[0])
                };
                match (body(Part::Head), body(Part::Impactor), contact) {
                    (Ok(h), Ok(i), Ok(c)) => Scenario::rigid(h, i, c),
                    (h, i, c) => Err(joined([h.err(), i.err(), c.err()])),
                }
            }
        }
    }
}
