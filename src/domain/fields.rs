//! The one table of the scenario's numeric fields: each field's JSON path, unit, admissible
//! range and the models that take it; [`super::Scenario::get`] is its accessor. The cache key ([`super::ImpactCase`]), the
//! derivative parameters of the sensitivities, the fit's fields and the field names of the
//! domain's errors all come from [`FIELDS`], so a new field is one row here, its arm in
//! `Scenario::get` and the physics that uses it.
//!
//! The order of the rows is the order of the cache key's words: head, impactor (radius,
//! thickness, density, Young's modulus, Poisson's ratio, velocity, mass), then the contact law
//! (radius, E0, E_inf, gamma, tau_eps). A model's key has the words of its own fields only
//! ([`Model::fields`]).

use super::error::{FieldError, Num};

/// A numeric field of a [`super::Scenario`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Field {
    HeadRadius,
    HeadThickness,
    HeadDensity,
    HeadYoungsModulus,
    HeadPoissonRatio,
    HeadVelocity,
    HeadMass,
    ImpactorRadius,
    ImpactorThickness,
    ImpactorDensity,
    ImpactorYoungsModulus,
    ImpactorPoissonRatio,
    ImpactorVelocity,
    ImpactorMass,
    ContactRadius,
    ContactE0,
    ContactEInf,
    ContactGamma,
    ContactTauEps,
}

/// The model of the impact a request chooses (`"model"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Model {
    /// The paper's model: two spherical shells, their contact domains and the waves they
    /// radiate (the shock stage, microseconds).
    #[default]
    Shells,
    /// The head and the impactor as rigid bodies of their whole masses, with the same contact
    /// law and no wave radiation (the whole impact, milliseconds).
    Rigid,
}

impl Model {
    /// Both models, the default first.
    pub const ALL: [Model; 2] = [Model::Shells, Model::Rigid];

    /// The model's name in a request (`shells`, `rigid`).
    pub fn name(self) -> &'static str {
        match self {
            Model::Shells => "shells",
            Model::Rigid => "rigid",
        }
    }

    /// The model named `name`.
    pub fn from_name(name: &str) -> Option<Model> {
        Model::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The fields a scenario of this model has, in the order of the table.
    pub fn fields(self) -> &'static [Field] {
        match self {
            Model::Shells => &SHELLS_FIELDS,
            Model::Rigid => &RIGID_FIELDS,
        }
    }

    const fn takes(self, row: &FieldSpec) -> bool {
        match self {
            Model::Shells => row.models.shells,
            Model::Rigid => row.models.rigid,
        }
    }
}

/// Which models take a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Models {
    pub shells: bool,
    pub rigid: bool,
}

const SHELLS: Models = Models {
    shells: true,
    rigid: false,
};
const RIGID: Models = Models {
    shells: false,
    rigid: true,
};
const BOTH: Models = Models {
    shells: true,
    rigid: true,
};

/// Which part of the scenario a field belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Body 1, the head shell.
    Head,
    /// Body 2, the impactor shell.
    Impactor,
    /// The contact law between them.
    Contact,
}

impl Part {
    /// The JSON object the part's fields sit in.
    pub fn name(self) -> &'static str {
        match self {
            Part::Head => "head",
            Part::Impactor => "impactor",
            Part::Contact => "contact",
        }
    }
}

/// The admissible values of a field on its own (rules between fields are the constructors').
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// Finite, any sign.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and strictly between the two.
    Open(f64, f64),
    /// Finite, > the first and <= the second.
    LeftOpen(f64, f64),
}

impl Bound {
    /// Whether `value` is admissible.
    pub fn admits(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Bound::Finite => true,
                Bound::Positive => value > 0.0,
                Bound::Open(lo, hi) => lo < value && value < hi,
                Bound::LeftOpen(lo, hi) => lo < value && value <= hi,
            }
    }

    /// The error naming `path` when `value` is not admissible.
    fn error(self, path: &str, unit: &str, value: f64) -> FieldError {
        let message = match self {
            Bound::Finite => format!("must be a finite number ({unit})"),
            Bound::Positive => format!(
                "must be a finite number greater than 0 ({unit}), got {}",
                Num(value)
            ),
            Bound::Open(lo, hi) => format!(
                "must lie strictly between {} and {}, got {}",
                Num(lo),
                Num(hi),
                Num(value)
            ),
            Bound::LeftOpen(lo, hi) => {
                let name = path.rsplit('.').next().unwrap_or(path);
                format!(
                    "must satisfy {} < {name} <= {}, got {}",
                    Num(lo),
                    Num(hi),
                    Num(value)
                )
            }
        };
        FieldError::new(path, message)
    }
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub struct FieldSpec {
    /// The field.
    pub field: Field,
    /// Its part of the scenario.
    pub part: Part,
    /// Its name within the part (`youngs_modulus`).
    pub name: &'static str,
    /// Its JSON path (`head.youngs_modulus`).
    pub path: &'static str,
    /// Its SI unit (`1` for a pure number).
    pub unit: &'static str,
    /// Its admissible values on its own.
    pub bound: Bound,
    /// The models whose scenarios have it.
    pub models: Models,
}

/// Poisson's ratio of an isotropic solid lies strictly between -1 and 1/2.
const POISSON: Bound = Bound::Open(-1.0, 0.5);
/// The fractional order of eq. (31).
const ORDER: Bound = Bound::LeftOpen(0.0, 1.0);

macro_rules! rows {
    ($( $field:ident, $part:ident, $name:literal, $path:literal, $unit:literal, $bound:expr, $models:expr; )*) => {
        /// Every numeric field of a scenario, in the order of the cache key.
        pub const FIELDS: [FieldSpec; [$(Field::$field),*].len()] = [$(
            FieldSpec {
                field: Field::$field,
                part: Part::$part,
                name: $name,
                path: $path,
                unit: $unit,
                bound: $bound,
                models: $models,
            },
        )*];
    };
}

rows! {
    HeadRadius, Head, "radius", "head.radius", "m", Bound::Positive, SHELLS;
    HeadThickness, Head, "thickness", "head.thickness", "m", Bound::Positive, SHELLS;
    HeadDensity, Head, "density", "head.density", "kg/m^3", Bound::Positive, SHELLS;
    HeadYoungsModulus, Head, "youngs_modulus", "head.youngs_modulus", "Pa", Bound::Positive, SHELLS;
    HeadPoissonRatio, Head, "poisson_ratio", "head.poisson_ratio", "1", POISSON, SHELLS;
    HeadVelocity, Head, "velocity", "head.velocity", "m/s", Bound::Finite, BOTH;
    HeadMass, Head, "mass", "head.mass", "kg", Bound::Positive, RIGID;
    ImpactorRadius, Impactor, "radius", "impactor.radius", "m", Bound::Positive, SHELLS;
    ImpactorThickness, Impactor, "thickness", "impactor.thickness", "m", Bound::Positive, SHELLS;
    ImpactorDensity, Impactor, "density", "impactor.density", "kg/m^3", Bound::Positive, SHELLS;
    ImpactorYoungsModulus, Impactor, "youngs_modulus", "impactor.youngs_modulus", "Pa", Bound::Positive, SHELLS;
    ImpactorPoissonRatio, Impactor, "poisson_ratio", "impactor.poisson_ratio", "1", POISSON, SHELLS;
    ImpactorVelocity, Impactor, "velocity", "impactor.velocity", "m/s", Bound::Finite, BOTH;
    ImpactorMass, Impactor, "mass", "impactor.mass", "kg", Bound::Positive, RIGID;
    ContactRadius, Contact, "radius", "contact.radius", "m", Bound::Positive, BOTH;
    ContactE0, Contact, "e0", "contact.e0", "N/m", Bound::Positive, BOTH;
    ContactEInf, Contact, "e_inf", "contact.e_inf", "N/m", Bound::Finite, BOTH;
    ContactGamma, Contact, "gamma", "contact.gamma", "1", ORDER, BOTH;
    ContactTauEps, Contact, "tau_eps", "contact.tau_eps", "s", Bound::Positive, BOTH;
}

/// How many rows `model` takes.
const fn count(model: Model) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < FIELDS.len() {
        if model.takes(&FIELDS[i]) {
            n += 1;
        }
        i += 1;
    }
    n
}

/// The fields of the rows `model` takes, in table order.
const fn select<const N: usize>(model: Model) -> [Field; N] {
    let mut out = [Field::ContactE0; N];
    let (mut i, mut n) = (0, 0);
    while i < FIELDS.len() {
        if model.takes(&FIELDS[i]) {
            out[n] = FIELDS[i].field;
            n += 1;
        }
        i += 1;
    }
    out
}

/// The fields of the shells model, in table order ([`Model::fields`]).
pub const SHELLS_FIELDS: [Field; count(Model::Shells)] = select(Model::Shells);
/// The fields of the rigid model, in table order.
pub const RIGID_FIELDS: [Field; count(Model::Rigid)] = select(Model::Rigid);

impl Field {
    /// Every field, in the order of the table.
    pub const ALL: [Field; FIELDS.len()] = {
        let mut all = [Field::HeadRadius; FIELDS.len()];
        let mut i = 0;
        while i < FIELDS.len() {
            all[i] = FIELDS[i].field;
            i += 1;
        }
        all
    };

    /// The field's row of the table.
    pub fn spec(self) -> &'static FieldSpec {
        // The rows are in the order of the variants (checked by a test).
        &FIELDS[self as usize]
    }

    /// Its JSON path (`contact.gamma`).
    pub fn path(self) -> &'static str {
        self.spec().path
    }

    /// Its SI unit.
    pub fn unit(self) -> &'static str {
        self.spec().unit
    }

    /// The field at JSON path `path`, if it is one of the table.
    pub fn from_path(path: &str) -> Option<Field> {
        FIELDS
            .iter()
            .find(|row| row.path == path)
            .map(|row| row.field)
    }

    /// The fields of `part`, in the order of the table.
    pub fn of(part: Part) -> impl Iterator<Item = &'static FieldSpec> {
        FIELDS.iter().filter(move |row| row.part == part)
    }
}

/// The errors of the fields of `part` that `model` takes among `values` (one value per such
/// row, in table order): each value checked against its bound.
pub(crate) fn bound_errors(
    prefix: &str,
    model: Model,
    part: Part,
    values: &[f64],
) -> Vec<FieldError> {
    Field::of(part)
        .filter(|row| model.takes(row))
        .zip(values)
        .filter(|(row, &value)| !row.bound.admits(value))
        .map(|(row, &value)| {
            row.bound
                .error(&format!("{prefix}.{}", row.name), row.unit, value)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_are_in_the_order_of_the_variants_with_paths_of_their_parts() {
        for (i, row) in FIELDS.iter().enumerate() {
            assert_eq!(row.field as usize, i, "{}", row.path);
            assert_eq!(Field::ALL[i], row.field);
            assert_eq!(row.path, format!("{}.{}", row.part.name(), row.name));
            assert_eq!(Field::from_path(row.path), Some(row.field));
        }
        assert_eq!(Field::from_path("contact.nothing"), None);
    }

    #[test]
    fn each_model_takes_its_rows_and_both_take_the_contact_and_velocities() {
        assert_eq!(Model::Shells.fields().len(), 17);
        assert_eq!(
            Model::Rigid.fields(),
            [
                Field::HeadVelocity,
                Field::HeadMass,
                Field::ImpactorVelocity,
                Field::ImpactorMass,
                Field::ContactRadius,
                Field::ContactE0,
                Field::ContactEInf,
                Field::ContactGamma,
                Field::ContactTauEps,
            ]
        );
        assert!(!Model::Shells.fields().contains(&Field::HeadMass));
        assert_eq!(Model::from_name("rigid"), Some(Model::Rigid));
        assert_eq!(Model::from_name("Rigid"), None);
    }

    #[test]
    fn bounds_admit_what_their_messages_say() {
        assert!(POISSON.admits(0.0) && !POISSON.admits(0.5) && !POISSON.admits(-1.0));
        assert!(ORDER.admits(1.0) && !ORDER.admits(0.0));
        assert!(Bound::Positive.admits(1e-300) && !Bound::Positive.admits(0.0));
        assert!(!Bound::Finite.admits(f64::NAN) && !Bound::Finite.admits(f64::INFINITY));
        let e = ORDER.error("contact.gamma", "1", 1.5);
        assert_eq!(e.field, "contact.gamma");
        assert_eq!(e.message, "must satisfy 0 < gamma <= 1, got 1.5");
        let e = POISSON.error("head.poisson_ratio", "1", 0.7);
        assert_eq!(e.message, "must lie strictly between -1 and 0.5, got 0.7");
    }
}
