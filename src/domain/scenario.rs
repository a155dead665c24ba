//! A complete impact: head, impactor and the contact between them, with the rules that span
//! them (the bodies approach; the contact disk fits on both shells; every derived quantity is
//! representable).

use super::bodies::{Contact, Shell};
use super::derived::{check_representable, Derived};
use super::error::{FieldError, Num};
use super::fields::{Field, Part, FIELDS};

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
                Field::ContactRadius.path(),
                format!(
                    "must not exceed the smaller shell radius {} m, got {} m",
                    Num(smaller),
                    Num(contact.radius)
                ),
            ));
        }
        errors.extend(Self::approach_errors(&head, &impactor));
        if !errors.is_empty() {
            return Err(errors);
        }
        let scenario = Self {
            head,
            impactor,
            contact,
        };
        check_representable(&scenario.head, &scenario.impactor, &scenario.contact)?;
        Ok(scenario)
    }

    /// The rule on the two bodies alone: the impactor must move faster along the line of
    /// centres than the head, so that they approach. Checked by [`Scenario::new`]; callers that
    /// cannot build the contact (its own fields are invalid) still report it with this.
    pub fn approach_errors(head: &Shell, impactor: &Shell) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if impactor.velocity <= head.velocity {
            errors.push(FieldError::new(
                Field::ImpactorVelocity.path(),
                format!(
                    "must be greater than head.velocity = {} m/s so that the bodies approach, got {} m/s",
                    Num(head.velocity),
                    Num(impactor.velocity)
                ),
            ));
        }
        if !(impactor.velocity - head.velocity).is_finite() {
            errors.push(FieldError::new(
                Field::ImpactorVelocity.path(),
                "the closing speed impactor.velocity - head.velocity overflows",
            ));
        }
        errors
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
        Derived::of(&self.head, &self.impactor, &self.contact)
    }
}

impl Scenario {
    /// The value of `field` (the accessor of the field table).
    pub fn get(&self, field: Field) -> f64 {
        let (h, i, c) = (&self.head, &self.impactor, &self.contact);
        match field {
            Field::HeadRadius => h.radius,
            Field::HeadThickness => h.thickness,
            Field::HeadDensity => h.density,
            Field::HeadYoungsModulus => h.youngs_modulus,
            Field::HeadPoissonRatio => h.poisson_ratio,
            Field::HeadVelocity => h.velocity,
            Field::ImpactorRadius => i.radius,
            Field::ImpactorThickness => i.thickness,
            Field::ImpactorDensity => i.density,
            Field::ImpactorYoungsModulus => i.youngs_modulus,
            Field::ImpactorPoissonRatio => i.poisson_ratio,
            Field::ImpactorVelocity => i.velocity,
            Field::ContactRadius => c.radius,
            Field::ContactE0 => c.e0,
            Field::ContactEInf => c.e_inf,
            Field::ContactGamma => c.gamma,
            Field::ContactTauEps => c.tau_eps,
        }
    }

    /// This scenario with `field` set to `value`, built and checked as every scenario is.
    ///
    /// # Errors
    /// The [`FieldError`]s of the changed scenario (the value out of its bound, or a rule
    /// between fields broken).
    pub fn with(&self, field: Field, value: f64) -> Result<Scenario, Vec<FieldError>> {
        let mut values = self.values();
        values[field as usize] = value;
        Scenario::from_values(&values)
    }

    /// The values of every field, in the order of [`FIELDS`].
    pub fn values(&self) -> [f64; FIELDS.len()] {
        Field::ALL.map(|field| self.get(field))
    }

    /// The scenario of `values` (in the order of [`FIELDS`]), built and checked.
    ///
    /// # Errors
    /// The [`FieldError`]s of the shells, the contact and the scenario.
    pub fn from_values(values: &[f64; FIELDS.len()]) -> Result<Scenario, Vec<FieldError>> {
        let part = |part: Part| -> Vec<f64> {
            FIELDS
                .iter()
                .zip(values)
                .filter(|(row, _)| row.part == part)
                .map(|(_, &v)| v)
                .collect()
        };
        let shell = |p: Part| {
            let v = part(p);
            Shell::new(p.name(), v[0], v[1], v[2], v[3], v[4], v[5])
        };
        let c = part(Part::Contact);
        let (head, impactor, contact) = (
            shell(Part::Head),
            shell(Part::Impactor),
            Contact::new(c[0], c[1], c[2], c[3], c[4]),
        );
        match (head, impactor, contact) {
            (Ok(head), Ok(impactor), Ok(contact)) => Scenario::new(head, impactor, contact),
            (head, impactor, contact) => Err([head.err(), impactor.err(), contact.err()]
                .into_iter()
                .flatten()
                .flatten()
                .collect()),
        }
    }
}
