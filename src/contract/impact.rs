//! The `POST /impact` request, declared once: these types are what the server deserializes,
//! what the OpenAPI document describes and what [`super::check`] validates against. Each
//! field carries its unit (in the parenthesis of its description), its bounds and an example.
//!
//! Turning a request into the domain's [`ImpactCase`] adds the rules that span fields
//! (thickness < radius, e0 <= e_inf, the bodies approach, the contact disk fits on both
//! shells), each reported beside the field errors whenever the fields it involves are valid.
//!
//! `model` chooses the form of both bodies (a shell, or a rigid body of a mass): the schema
//! admits either form (`oneOf`), and the model says which one a request must use, so a field of
//! the other form is an error naming it and a missing field of the model's form is one too.

use super::check::Validator;
use super::request::Request;
use crate::domain::{
    Bodies, Contact, FieldError, HeadMass, ImpactCase, Model, OutputSpec, RigidBody, Scenario,
    Shell,
};
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;
use utoipa::openapi::schema::{ObjectBuilder, SchemaType, Type};
use utoipa::openapi::{RefOr, Schema};
use utoipa::ToSchema;

/// A POST /impact request: the model, the head (body 1), the impactor (body 2), the contact
/// law between them and, optionally, which times the force history is reported at and the
/// head mass. SI units throughout. Unknown fields are rejected (422) so that a misspelt key is
/// never silently ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "head": {
        "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
        "poisson_ratio": 0.22, "velocity": 0.0
    },
    "impactor": {
        "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
        "poisson_ratio": 0.22, "velocity": 3.0
    },
    "contact": {
        "radius": 0.012, "e0": 5025000000.0, "e_inf": 5690000000.0, "gamma": 0.6, "tau_eps": 1e-06
    }
}))]
pub struct ImpactRequest {
    /// Which model of the impact answers (no unit): `shells` (default), the paper's two
    /// spherical shells and the waves they radiate, whose pulse is the shock stage
    /// (microseconds); or `rigid`, the head and the impactor as rigid bodies of masses
    /// `head.mass` and `impactor.mass` with the same contact law, whose pulse is the whole
    /// impact (milliseconds). Part of the cache key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelName>,
    /// Body 1, the head, struck at t = 0: a thin spherical shell (`shells`) or a rigid body
    /// (`rigid`).
    pub head: BodyParameters,
    /// Body 2, the impactor, in the form of the head; it must move faster along the line of
    /// centres than the head (`impactor.velocity > head.velocity`) so that the bodies approach.
    pub impactor: BodyParameters,
    /// The fractional standard linear solid of the contact disk between the bodies.
    pub contact: ContactParameters,
    /// Which times the force history is reported at. Absent or null: 256 equally spaced times
    /// from 0 to the contact duration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<Output>,
    /// Mass of the head as a rigid body, in kilograms (kg), for the `severity` block
    /// (a = F / head_mass) of the `shells` model. Range: finite, > 0. Default 4.5, the
    /// 50th-percentile adult head. Part of the cache key. Not taken by the `rigid` model, whose
    /// head mass is `head.mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 4.5)]
    pub head_mass: Option<f64>,
    /// Whether the answer carries `sensitivities` (no unit): the exact derivative and the
    /// elasticity of each summary figure and of HIC15 with respect to every numeric field.
    /// Default false. Part of the cache key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = false)]
    pub sensitivities: Option<bool>,
    /// Whether the answer carries `history` (no unit). Default true; false answers the figures,
    /// derived quantities, poles, severity (and sensitivities) without it: a summary answer,
    /// whose severity criteria are computed as they are with it. Excludes `output` (the
    /// history's times). Part of the cache key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = true)]
    pub history: Option<bool>,
}

/// A POST /roots request, and the scenario of POST /root-locus: model, head, impactor and
/// contact, without `output` and `head_mass` (which would mean nothing there and are rejected,
/// 422). SI units throughout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "head": {
        "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
        "poisson_ratio": 0.22, "velocity": 0.0
    },
    "impactor": {
        "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
        "poisson_ratio": 0.22, "velocity": 3.0
    },
    "contact": {
        "radius": 0.012, "e0": 5025000000.0, "e_inf": 5690000000.0, "gamma": 0.6, "tau_eps": 1e-06
    }
}))]
pub struct ScenarioRequest {
    /// Which model (no unit): `shells` (default) or `rigid`, as in POST /impact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelName>,
    /// Body 1, the head: a shell (`shells`) or a rigid body (`rigid`).
    pub head: BodyParameters,
    /// Body 2, the impactor, in the form of the head; `impactor.velocity > head.velocity`.
    pub impactor: BodyParameters,
    /// The fractional standard linear solid of the contact disk.
    pub contact: ContactParameters,
}

/// The model of the impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ModelName {
    /// Two thin spherical shells, their contact domains and the waves they radiate (the shock
    /// stage).
    Shells,
    /// Two rigid bodies of their whole masses (the whole impact).
    Rigid,
}

impl ModelName {
    /// The domain's model.
    pub fn model(self) -> Model {
        match self {
            ModelName::Shells => Model::Shells,
            ModelName::Rigid => Model::Rigid,
        }
    }

    /// The name of a domain model.
    pub fn of(model: Model) -> Self {
        match model {
            Model::Shells => ModelName::Shells,
            Model::Rigid => ModelName::Rigid,
        }
    }
}

/// A body: a shell (the `shells` model) or a rigid body (the `rigid` model). The request's
/// `model` says which form both bodies take.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum BodyParameters {
    /// A thin spherical shell.
    Shell(ShellParameters),
    /// A rigid body.
    Rigid(RigidBodyParameters),
}

/// The head or the impactor as a rigid body (the `rigid` model).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyParameters {
    /// Mass M of the whole body, in kilograms (kg). Range: M > 0. The head of a 50th-percentile
    /// adult is about 4.5 kg.
    #[schema(exclusive_minimum = 0.0, example = 4.5)]
    pub mass: f64,
    /// Initial velocity V0 along the line of centres, in metres per second (m/s). Range: any
    /// finite number, with impactor.velocity > head.velocity.
    #[schema(example = 0.0)]
    pub velocity: f64,
}

/// One thin spherical shell (the head or the impactor). The example values are the head of the
/// first worked example.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ShellParameters {
    /// Mid-surface radius R, in metres (m). Range: R > 0.
    #[schema(exclusive_minimum = 0.0, example = 0.08)]
    pub radius: f64,
    /// Wall thickness h, in metres (m). Range: 0 < h < radius of the same shell.
    #[schema(exclusive_minimum = 0.0, example = 0.007)]
    pub thickness: f64,
    /// Density rho, in kilograms per cubic metre (kg/m^3). Range: rho > 0.
    #[schema(exclusive_minimum = 0.0, example = 1900)]
    pub density: f64,
    /// Young's modulus E, in pascals (Pa). Range: E > 0.
    #[schema(exclusive_minimum = 0.0, example = 6500000000.0)]
    pub youngs_modulus: f64,
    /// Poisson's ratio nu, dimensionless (1). Range: -1 < nu < 0.5.
    #[schema(exclusive_minimum = -1.0, exclusive_maximum = 0.5, example = 0.22)]
    pub poisson_ratio: f64,
    /// Initial velocity V0 along the line of centres, in metres per second (m/s). Range: any
    /// finite number, with impactor.velocity > head.velocity.
    #[schema(example = 0.0)]
    pub velocity: f64,
}

/// The contact law, eq. (31): F + tau_eps^gamma D^gamma F = e0 (du + tau_sigma^gamma D^gamma du).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ContactParameters {
    /// Contact-disk radius r0, in metres (m), constant in time. Range: 0 < r0 <= the smaller
    /// of head.radius and impactor.radius.
    #[schema(exclusive_minimum = 0.0, example = 0.012)]
    pub radius: f64,
    /// Relaxed stiffness E0 of the contact, in newtons per metre (N/m; the paper's "GPa"
    /// figures enter as N/m). Range: e0 > 0.
    #[schema(exclusive_minimum = 0.0, example = 5025000000.0)]
    pub e0: f64,
    /// Unrelaxed stiffness E_inf, in newtons per metre (N/m). Range: e_inf >= e0 (e_inf = e0
    /// is a linear spring).
    #[schema(exclusive_minimum = 0.0, example = 5690000000.0)]
    pub e_inf: f64,
    /// Fractional order gamma of the derivative, dimensionless (1). Range: 0 < gamma <= 1
    /// (1 is the classical standard linear solid).
    #[schema(exclusive_minimum = 0.0, maximum = 1.0, example = 0.6)]
    pub gamma: f64,
    /// Relaxation time tau_eps, in seconds (s). Range: tau_eps > 0.
    #[schema(exclusive_minimum = 0.0, example = 1e-6)]
    pub tau_eps: f64,
}

/// Output times: either an equally spaced grid (`samples`, `t_end`) or an explicit list
/// (`times`), not both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Output {
    /// An equally spaced grid.
    Grid(OutputGrid),
    /// An explicit list of times.
    Times(OutputTimes),
}

/// Equally spaced output times from 0 to `t_end`, both included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "OutputGrid")]
pub struct OutputGrid {
    /// Number of equally spaced times from 0 to t_end, both included, a dimensionless count
    /// (1). Range: integer, 2 <= samples <= limits.max_samples. Default 256.
    #[serde(
        default,
        deserialize_with = "optional_count",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(minimum = 2, example = 256)]
    pub samples: Option<u64>,
    /// End of the grid, in seconds (s). Range: t_end > 0. Default: the contact duration, or
    /// the search horizon if the contact does not end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 2.5e-6)]
    pub t_end: Option<f64>,
}

/// An explicit list of output times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "OutputTimes")]
pub struct OutputTimes {
    /// Explicit times, in seconds (s), answered in the order given. Range: every entry >= 0;
    /// 1 to limits.max_times entries. Excludes samples and t_end. -0.0 is read as 0.0, so the
    /// answer's times are never -0.
    #[schema(min_items = 1, example = json!([0.0, 1.0e-6, 2.0e-6]))]
    pub times: Vec<NonNegativeTime>,
}

/// A time, in seconds (s). Range: >= 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NonNegativeTime(pub f64);

impl utoipa::PartialSchema for NonNegativeTime {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(SchemaType::Type(Type::Number))
            .format(Some(utoipa::openapi::SchemaFormat::KnownFormat(
                utoipa::openapi::KnownFormat::Double,
            )))
            .minimum(Some(0.0))
            .description(Some("A time, in seconds (s). Range: >= 0."))
            .into()
    }
}

impl ToSchema for NonNegativeTime {}

/// `t`, with -0.0 read as 0.0: the two are one time and one cache entry, so the answer shows
/// the same time whichever a client sent first.
fn unsigned_zero(t: f64) -> f64 {
    if t == 0.0 {
        0.0
    } else {
        t
    }
}

/// A count written as any integral JSON number (`256` or `256.0`), as JSON Schema's `integer`.
pub(crate) fn optional_count<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    let x = Option::<f64>::deserialize(d)?;
    x.map(|x| {
        if x.fract() == 0.0 && x >= 0.0 && x <= u64::MAX as f64 {
            Ok(x as u64)
        } else {
            Err(serde::de::Error::custom(format!("{x} is not a count")))
        }
    })
    .transpose()
}

/// A count written as any integral JSON number.
pub(crate) fn count<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    optional_count(d)?.ok_or_else(|| serde::de::Error::custom("a count is required"))
}

/// Deserializes a value the schema check has passed.
///
/// # Errors
/// A field error on `path` if serde still refuses it: a mismatch between a type and its schema
/// (a bug), reported rather than hidden.
pub(crate) fn typed<T: serde::de::DeserializeOwned>(
    value: &Value,
    path: &str,
) -> Result<T, FieldError> {
    // From the borrowed value: no copy of a long `output.times`.
    T::deserialize(value).map_err(|e| {
        FieldError::new(
            if path.is_empty() {
                "request body"
            } else {
                path
            },
            e.to_string(),
        )
    })
}

/// Sorts `errors` (stably) in the order their fields appear in `value`, as the client wrote
/// them: schema faults and cross-field faults interleave as a reader of the body meets them.
pub(crate) fn in_document_order(errors: &mut [FieldError], value: &Value) {
    let rank = |field: &str| -> Vec<usize> {
        let mut at = value;
        let mut out = Vec::new();
        for name in field.split(['.', '[']) {
            let found = match at {
                Value::Object(members) => members
                    .iter()
                    .position(|(key, _)| key == name)
                    .map(|i| (i, &members[name])),
                Value::Array(items) => name
                    .trim_end_matches(']')
                    .parse::<usize>()
                    .ok()
                    .and_then(|i| items.get(i).map(|item| (i, item))),
                _ => None,
            };
            match found {
                Some((i, child)) => {
                    out.push(i);
                    at = child;
                }
                None => {
                    out.push(usize::MAX);
                    break;
                }
            }
        }
        out
    };
    errors.sort_by_cached_key(|e| rank(&e.field));
}

/// Whether `errors` hold one on `path` or below it.
pub(crate) fn touches(errors: &[FieldError], path: &str) -> bool {
    errors.iter().any(|e| {
        e.field == path
            || e.field
                .strip_prefix(path)
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    })
}

impl ShellParameters {
    /// The domain's shell; `prefix` names the body in error paths.
    ///
    /// # Errors
    /// The rules the domain adds (thickness < radius).
    pub fn to_shell(&self, prefix: &str) -> Result<Shell, Vec<FieldError>> {
        Shell::new(
            prefix,
            self.radius,
            self.thickness,
            self.density,
            self.youngs_modulus,
            self.poisson_ratio,
            self.velocity,
        )
    }
}

impl ContactParameters {
    /// The domain's contact law.
    ///
    /// # Errors
    /// The rules the domain adds (e_inf >= e0).
    pub fn to_contact(&self) -> Result<Contact, Vec<FieldError>> {
        Contact::new(self.radius, self.e0, self.e_inf, self.gamma, self.tau_eps)
    }
}

/// The component of a body's form in `model`, and the other form's.
fn forms(model: Model) -> (&'static str, &'static str) {
    match model {
        Model::Shells => ("ShellParameters", "RigidBodyParameters"),
        Model::Rigid => ("RigidBodyParameters", "ShellParameters"),
    }
}

/// The model a value names (`model`), the default when absent; `None` when `model` is invalid
/// (the schema check has said why).
fn model_of(value: &Value) -> Option<Model> {
    match value.get("model") {
        None | Some(Value::Null) => Some(Model::Shells),
        Some(Value::String(name)) => Model::from_name(name),
        Some(_) => None,
    }
}

/// The faults of a body object against the form its model takes: the oneOf of the schema with
/// the model as its discriminator. A member of the other form is named as such.
fn body_form_errors(
    validator: &Validator,
    model: Model,
    member: &Value,
    path: &str,
) -> Vec<FieldError> {
    let (own, other) = forms(model);
    let other_model = match model {
        Model::Shells => Model::Rigid,
        Model::Rigid => Model::Shells,
    };
    let errors = validator.check(own, member, path);
    // A body of its own form: the forms' schemas are closed and each requires a member the
    // other does not know, so no body holds to both.
    if errors.is_empty() {
        return errors;
    }
    let other_names = super::fields::property_names(validator, other);
    let own_names = super::fields::property_names(validator, own);
    // A whole body of the other form: one error, not one per missing field.
    if validator.holds(other, member) {
        let hint = match model {
            Model::Shells => "say \"model\": \"rigid\" for rigid bodies, or give",
            Model::Rigid => "give",
        };
        return vec![FieldError::new(
            path,
            format!(
                "is a body of the {} model ({}), but the request's model is {}: {hint} {}",
                other_model.name(),
                other_names.join(", "),
                model.name(),
                own_names.join(", ")
            ),
        )];
    }
    errors
        .into_iter()
        .map(|e| {
            let name = e
                .field
                .strip_prefix(path)
                .map(|r| r.trim_start_matches('.'));
            match name {
                Some(name)
                    if e.message.starts_with("unknown field")
                        && other_names.iter().any(|n| n == name) =>
                {
                    let hint = match model {
                        Model::Shells => " (say \"model\": \"rigid\" for a rigid body)",
                        Model::Rigid => "",
                    };
                    FieldError::new(
                        e.field,
                        format!(
                            "is a field of the {} model, not of the {} model, whose {path} \
                             takes {}{hint}",
                            other_model.name(),
                            model.name(),
                            own_names.join(", ")
                        ),
                    )
                }
                _ => e,
            }
        })
        .collect()
}

/// The scenario of a value whose `model`, `head`, `impactor` and `contact` members the schema
/// check judged (`errors`, paths under `prefix`): the bodies are judged again against the form
/// the model takes, each body and the contact are built when their own fields are valid, and
/// the rules between them are checked when the parts they involve are, so every cross-field
/// fault comes in the same answer as the field errors.
pub(crate) fn scenario_of(
    value: &Value,
    prefix: &str,
    validator: &Validator,
    errors: &mut Vec<FieldError>,
) -> Option<Scenario> {
    let path = |name: &str| {
        if prefix.is_empty() {
            name.to_owned()
        } else {
            format!("{prefix}.{name}")
        }
    };
    let model = model_of(value);
    // The model is the discriminator of the bodies' oneOf.
    if let Some(model) = model {
        for name in ["head", "impactor"] {
            if let Some(member @ Value::Object(_)) = value.get(name) {
                let at = path(name);
                errors.retain(|e| !touches(std::slice::from_ref(e), &at));
                errors.extend(body_form_errors(validator, model, member, &at));
            }
        }
    }
    let part = |name: &str, errors: &mut Vec<FieldError>| {
        let at = path(name);
        let whole = if prefix.is_empty() {
            "request body"
        } else {
            prefix
        };
        if touches(errors, &at) || errors.iter().any(|e| e.field == whole) {
            return None;
        }
        value.get(name)
    };
    let head_value = part("head", errors);
    let impactor_value = part("impactor", errors);
    let contact_value = part("contact", errors);
    let model = model?;
    let body = |name: &str, member: Option<&Value>, errors: &mut Vec<FieldError>| {
        let parameters: BodyParameters = typed(member?, &path(name))
            .map_err(|e| errors.push(e))
            .ok()?;
        parameters
            .to_body(&path(name))
            .map_err(|e| errors.extend(e))
            .ok()
    };
    let head = body("head", head_value, errors);
    let impactor = body("impactor", impactor_value, errors);
    let contact = contact_value.and_then(|member| {
        let parameters: ContactParameters = typed(member, &path("contact"))
            .map_err(|e| errors.push(e))
            .ok()?;
        parameters.to_contact().map_err(|e| errors.extend(e)).ok()
    });
    let prefixed = |e: FieldError| FieldError::new(path(&e.field), e.message);
    let built = match (head, impactor, contact) {
        (Some(Body::Shell(head)), Some(Body::Shell(impactor)), Some(contact)) => {
            Scenario::new(head, impactor, contact)
        }
        (Some(Body::Rigid(head)), Some(Body::Rigid(impactor)), Some(contact)) => {
            Scenario::rigid(head, impactor, contact)
        }
        (Some(head), Some(impactor), _) => {
            errors.extend(
                Scenario::approach_errors(head.velocity(), impactor.velocity())
                    .into_iter()
                    .map(prefixed),
            );
            return None;
        }
        _ => return None,
    };
    match built {
        Ok(scenario) if scenario.model() == model => Some(scenario),
        Ok(_) => None,
        Err(more) => {
            errors.extend(more.into_iter().map(prefixed));
            None
        }
    }
}

/// A domain body of either form.
enum Body {
    Shell(Shell),
    Rigid(RigidBody),
}

impl Body {
    fn velocity(&self) -> f64 {
        match self {
            Body::Shell(shell) => shell.velocity(),
            Body::Rigid(body) => body.velocity(),
        }
    }
}

impl BodyParameters {
    /// The domain's body; `prefix` names it in error paths.
    fn to_body(self, prefix: &str) -> Result<Body, Vec<FieldError>> {
        match self {
            BodyParameters::Shell(shell) => shell.to_shell(prefix).map(Body::Shell),
            BodyParameters::Rigid(body) => {
                RigidBody::new(prefix, body.mass, body.velocity).map(Body::Rigid)
            }
        }
    }

    /// The parameters of both bodies of a scenario.
    fn of_scenario(scenario: &Scenario) -> (Self, Self) {
        match scenario.bodies() {
            Bodies::Shells { head, impactor } => (
                BodyParameters::Shell(ShellParameters::of(head)),
                BodyParameters::Shell(ShellParameters::of(impactor)),
            ),
            Bodies::Rigid { head, impactor } => {
                let of = |b: &RigidBody| {
                    BodyParameters::Rigid(RigidBodyParameters {
                        mass: b.mass(),
                        velocity: b.velocity(),
                    })
                };
                (of(head), of(impactor))
            }
        }
    }
}

impl ImpactRequest {
    /// Validates a parsed JSON value into the domain's computation.
    ///
    /// # Errors
    /// Every violated rule, each naming its field: those of the schema, then the cross-field
    /// rules whose fields are valid.
    pub fn validate(value: &Value, validator: &Validator) -> Result<ImpactCase, Vec<FieldError>> {
        let mut errors = validator.check("ImpactRequest", value, "");
        let scenario = scenario_of(value, "", validator, &mut errors);
        if value.get("history") == Some(&Value::Bool(false))
            && value.get("output").is_some_and(|o| !o.is_null())
        {
            errors.push(FieldError::new(
                "output",
                "gives the times of the history, which \"history\": false leaves out",
            ));
        }
        if model_of(value) == Some(Model::Rigid) && value.get("head_mass").is_some() {
            errors.push(FieldError::new(
                "head_mass",
                "is not taken by the rigid model, whose head mass is head.mass (kg)",
            ));
        }
        let (Some(scenario), true) = (scenario, errors.is_empty()) else {
            in_document_order(&mut errors, value);
            return Err(errors);
        };
        let request: ImpactRequest = typed(value, "").map_err(|e| vec![e])?;
        request.to_case(scenario).map_err(|e| vec![e])
    }

    /// The domain's computation of this (schema-valid) request and its scenario.
    fn to_case(&self, scenario: Scenario) -> Result<ImpactCase, FieldError> {
        let output = match &self.output {
            None => OutputSpec::default(),
            Some(Output::Times(list)) => {
                OutputSpec::Times(list.times.iter().map(|t| unsigned_zero(t.0)).collect())
            }
            Some(Output::Grid(grid)) => OutputSpec::Grid {
                samples: grid
                    .samples
                    .map_or(OutputSpec::DEFAULT_SAMPLES, |n| n as usize),
                t_end: grid.t_end,
            },
        };
        let head_mass = match self.head_mass {
            None => HeadMass::DEFAULT,
            Some(kilograms) => HeadMass::new(kilograms)?,
        };
        Ok(ImpactCase::new(scenario, output)
            .with_head_mass(head_mass)
            .with_sensitivities(self.sensitivities == Some(true))
            .with_history(self.history != Some(false)))
    }

    /// The request of a domain computation (the inverse of validation).
    pub fn of_case(case: &ImpactCase) -> Self {
        let scenario = case.scenario();
        let output = match case.output() {
            OutputSpec::Times(times) => Output::Times(OutputTimes {
                times: times.iter().copied().map(NonNegativeTime).collect(),
            }),
            OutputSpec::Grid { samples, t_end } => Output::Grid(OutputGrid {
                samples: Some(*samples as u64),
                t_end: *t_end,
            }),
        };
        let (head, impactor) = BodyParameters::of_scenario(scenario);
        let rigid = scenario.model() == Model::Rigid;
        Self {
            model: rigid.then_some(ModelName::Rigid),
            head,
            impactor,
            contact: ContactParameters::of(scenario.contact()),
            output: case.history().then_some(output),
            head_mass: (!rigid).then(|| case.head_mass().kilograms()),
            sensitivities: case.sensitivities().then_some(true),
            history: (!case.history()).then_some(false),
        }
    }
}

impl ShellParameters {
    /// The parameters of a domain shell.
    pub fn of(shell: &Shell) -> Self {
        Self {
            radius: shell.radius(),
            thickness: shell.thickness(),
            density: shell.density(),
            youngs_modulus: shell.youngs_modulus(),
            poisson_ratio: shell.poisson_ratio(),
            velocity: shell.velocity(),
        }
    }
}

impl ContactParameters {
    /// The parameters of a domain contact law.
    pub fn of(contact: &Contact) -> Self {
        Self {
            radius: contact.radius(),
            e0: contact.e0(),
            e_inf: contact.e_inf(),
            gamma: contact.gamma(),
            tau_eps: contact.tau_eps(),
        }
    }
}

impl ScenarioRequest {
    /// Validates a parsed JSON value into a scenario; `prefix` names where it sits.
    ///
    /// # Errors
    /// Every violated rule, each naming its field.
    pub fn validate(
        value: &Value,
        prefix: &str,
        validator: &Validator,
    ) -> Result<Scenario, Vec<FieldError>> {
        let mut errors = validator.check("ScenarioRequest", value, prefix);
        let scenario = scenario_of(value, prefix, validator, &mut errors);
        match scenario {
            Some(scenario) if errors.is_empty() => Ok(scenario),
            _ => Err(errors),
        }
    }
}

impl Request for ImpactRequest {
    type Case = ImpactCase;

    fn from_value(value: Value, validator: &Validator) -> Result<ImpactCase, Vec<FieldError>> {
        ImpactRequest::validate(&value, validator)
    }
}

impl Request for ScenarioRequest {
    type Case = Scenario;

    fn from_value(value: Value, validator: &Validator) -> Result<Scenario, Vec<FieldError>> {
        ScenarioRequest::validate(&value, "", validator)
    }
}
