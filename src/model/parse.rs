//! JSON to validated domain types, reporting every violated rule with its field path.

use super::shown::Num;
use super::{Contact, HeadMass, ImpactRequest, OutputSpec, Scenario, Shell};
use serde::Serialize;
use serde_json::{Map, Value};

/// One violated rule of a request, named by the JSON path of the field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct FieldError {
    /// JSON path of the offending field, e.g. `head.thickness` or `output.times[3]`.
    #[schema(example = "head.thickness")]
    pub field: String,
    /// What is wrong and what is allowed.
    #[schema(example = "must be smaller than the radius 0.08 m, got 0.09 m")]
    pub message: String,
}

impl FieldError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// Why a request body could not be turned into an [`ImpactRequest`].
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// The body is not JSON (HTTP 400).
    Syntax(String),
    /// The body is JSON but breaks rules of the contract (HTTP 422); all of them are listed.
    Invalid(Vec<FieldError>),
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RequestError::Syntax(message) => write!(f, "malformed JSON: {message}"),
            RequestError::Invalid(errors) => {
                write!(f, "invalid request:")?;
                for e in errors {
                    write!(f, " {e};")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for RequestError {}

/// Size limits on the output of one request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest `output.samples`.
    pub max_samples: usize,
    /// Largest number of entries of `output.times`.
    pub max_times: usize,
}

impl Default for Limits {
    /// The defaults of `config/default.toml`.
    fn default() -> Self {
        Self {
            max_samples: 65_536,
            max_times: 65_536,
        }
    }
}

/// Reads the members of one JSON object, remembering every problem.
pub(super) struct Fields<'a> {
    path: String,
    map: &'a Map<String, Value>,
    known: Vec<&'static str>,
}

impl<'a> Fields<'a> {
    pub(super) fn of(value: &'a Value, path: &str, errors: &mut Vec<FieldError>) -> Option<Self> {
        match value.as_object() {
            Some(map) => Some(Self {
                path: path.to_owned(),
                map,
                known: Vec::new(),
            }),
            None => {
                let shown = if path.is_empty() {
                    "request body"
                } else {
                    path
                };
                errors.push(FieldError::new(
                    shown,
                    format!("must be a JSON object, got {}", kind(value)),
                ));
                None
            }
        }
    }

    fn path_of(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_owned()
        } else {
            format!("{}.{}", self.path, key)
        }
    }

    pub(super) fn get(&mut self, key: &'static str) -> Option<&'a Value> {
        self.known.push(key);
        self.map.get(key)
    }

    fn number(
        &mut self,
        key: &'static str,
        unit: &str,
        errors: &mut Vec<FieldError>,
    ) -> Option<f64> {
        match self.get(key) {
            None | Some(Value::Null) => {
                errors.push(FieldError::new(
                    self.path_of(key),
                    format!("is required ({unit})"),
                ));
                None
            }
            Some(value) => number_at(value, &self.path_of(key), unit, errors),
        }
    }

    fn object(&mut self, key: &'static str, errors: &mut Vec<FieldError>) -> Option<Fields<'a>> {
        match self.get(key) {
            None | Some(Value::Null) => {
                errors.push(FieldError::new(
                    self.path_of(key),
                    "is required (an object)",
                ));
                None
            }
            Some(value) => Fields::of(value, &self.path_of(key), errors),
        }
    }

    /// Reports members that the contract does not know (a misspelt key must not be ignored).
    pub(super) fn deny_unknown(&self, errors: &mut Vec<FieldError>) {
        for key in self.map.keys() {
            if !self.known.contains(&key.as_str()) {
                errors.push(FieldError::new(
                    self.path_of(&super::shown::text(key)),
                    format!("unknown field; expected one of: {}", self.known.join(", ")),
                ));
            }
        }
    }
}

/// Parses `body` and validates it with `validate`; repeated object names are listed first among
/// the violated rules.
pub(super) fn validated_json<T>(
    body: &[u8],
    validate: impl FnOnce(&Value) -> Result<T, Vec<FieldError>>,
) -> Result<T, RequestError> {
    let (value, mut errors) = super::json::parse(body).map_err(RequestError::Syntax)?;
    match validate(&value) {
        Ok(valid) if errors.is_empty() => Ok(valid),
        Ok(_) => Err(RequestError::Invalid(errors)),
        Err(more) => {
            errors.extend(more);
            Err(RequestError::Invalid(errors))
        }
    }
}

pub(super) fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

pub(super) fn number_at(
    value: &Value,
    path: &str,
    unit: &str,
    errors: &mut Vec<FieldError>,
) -> Option<f64> {
    match value.as_f64() {
        Some(x) if x.is_finite() => Some(x),
        _ => {
            errors.push(FieldError::new(
                path,
                format!("must be a finite number ({unit}), got {}", kind(value)),
            ));
            None
        }
    }
}

fn shell(fields: &mut Fields<'_>, errors: &mut Vec<FieldError>) -> Option<Shell> {
    let radius = fields.number("radius", "m", errors);
    let thickness = fields.number("thickness", "m", errors);
    let density = fields.number("density", "kg/m^3", errors);
    let youngs_modulus = fields.number("youngs_modulus", "Pa", errors);
    let poisson_ratio = fields.number("poisson_ratio", "dimensionless", errors);
    let velocity = fields.number("velocity", "m/s", errors);
    fields.deny_unknown(errors);
    let shell = Shell::new(
        &fields.path,
        radius?,
        thickness?,
        density?,
        youngs_modulus?,
        poisson_ratio?,
        velocity?,
    );
    shell.map_err(|e| errors.extend(e)).ok()
}

fn contact(fields: &mut Fields<'_>, errors: &mut Vec<FieldError>) -> Option<Contact> {
    let radius = fields.number("radius", "m", errors);
    let e0 = fields.number("e0", "N/m", errors);
    let e_inf = fields.number("e_inf", "N/m", errors);
    let gamma = fields.number("gamma", "dimensionless", errors);
    let tau_eps = fields.number("tau_eps", "s", errors);
    fields.deny_unknown(errors);
    Contact::new(radius?, e0?, e_inf?, gamma?, tau_eps?)
        .map_err(|e| errors.extend(e))
        .ok()
}

fn output(value: &Value, limits: &Limits, errors: &mut Vec<FieldError>) -> Option<OutputSpec> {
    let mut fields = Fields::of(value, "output", errors)?;
    let samples = fields.get("samples");
    let t_end = fields.get("t_end");
    let times = fields.get("times");
    fields.deny_unknown(errors);
    if let Some(times) = times {
        if samples.is_some() || t_end.is_some() {
            errors.push(FieldError::new(
                "output.times",
                "give either output.times or output.samples/output.t_end, not both",
            ));
            return None;
        }
        let Some(list) = times.as_array() else {
            errors.push(FieldError::new(
                "output.times",
                format!("must be an array of times (s), got {}", kind(times)),
            ));
            return None;
        };
        if list.is_empty() {
            errors.push(FieldError::new(
                "output.times",
                "must hold at least one time (s)",
            ));
            return None;
        }
        if list.len() > limits.max_times {
            errors.push(FieldError::new(
                "output.times",
                format!(
                    "holds {} times; at most {} are allowed",
                    list.len(),
                    limits.max_times
                ),
            ));
            return None;
        }
        let before = errors.len();
        let mut parsed = Vec::with_capacity(list.len());
        for (i, t) in list.iter().enumerate() {
            // Bounded so that a long list of bad entries gives a readable answer.
            if errors.len() - before >= 20 {
                break;
            }
            let path = format!("output.times[{i}]");
            if let Some(t) = number_at(t, &path, "s", errors) {
                if t < 0.0 {
                    errors.push(FieldError::new(
                        path,
                        format!("must be >= 0 s, got {}", Num(t)),
                    ));
                } else {
                    parsed.push(t);
                }
            }
        }
        return (errors.len() == before).then_some(OutputSpec::Times(parsed));
    }
    let mut ok = true;
    let samples = match samples {
        None | Some(Value::Null) => OutputSpec::DEFAULT_SAMPLES,
        Some(v) => match v.as_f64() {
            Some(n) if n.fract() == 0.0 && n >= 2.0 && n <= limits.max_samples as f64 => n as usize,
            _ => {
                errors.push(FieldError::new(
                    "output.samples",
                    format!(
                        "must be an integer from 2 to {}, got {}",
                        limits.max_samples,
                        super::shown::value(v)
                    ),
                ));
                ok = false;
                0
            }
        },
    };
    let t_end = match t_end {
        None | Some(Value::Null) => None,
        Some(v) => match number_at(v, "output.t_end", "s", errors) {
            Some(t) if t > 0.0 => Some(t),
            Some(t) => {
                errors.push(FieldError::new(
                    "output.t_end",
                    format!("must be > 0 s, got {}", Num(t)),
                ));
                ok = false;
                None
            }
            None => {
                ok = false;
                None
            }
        },
    };
    ok.then_some(OutputSpec::Grid { samples, t_end })
}

impl ImpactRequest {
    /// Parses and validates a request body.
    ///
    /// # Errors
    /// [`RequestError::Syntax`] if the bytes are not JSON, [`RequestError::Invalid`] with every
    /// violated rule otherwise.
    pub fn from_json_slice(body: &[u8], limits: &Limits) -> Result<Self, RequestError> {
        validated_json(body, |value| Self::from_json_value(value, limits))
    }

    /// Validates a parsed JSON value.
    ///
    /// # Errors
    /// Every violated rule, each naming its field.
    pub fn from_json_value(value: &Value, limits: &Limits) -> Result<Self, Vec<FieldError>> {
        let mut errors = Vec::new();
        let Some(mut root) = Fields::of(value, "", &mut errors) else {
            return Err(errors);
        };
        let head = root
            .object("head", &mut errors)
            .and_then(|mut f| shell(&mut f, &mut errors));
        let impactor = root
            .object("impactor", &mut errors)
            .and_then(|mut f| shell(&mut f, &mut errors));
        let contact = root
            .object("contact", &mut errors)
            .and_then(|mut f| contact(&mut f, &mut errors));
        let output = match root.get("output") {
            None | Some(Value::Null) => Some(OutputSpec::default()),
            Some(v) => output(v, limits, &mut errors),
        };
        let head_mass = match root.get("head_mass") {
            None | Some(Value::Null) => Some(HeadMass::DEFAULT),
            Some(v) => number_at(v, "head_mass", "kg", &mut errors)
                .and_then(|m| HeadMass::new(m).map_err(|e| errors.push(e)).ok()),
        };
        root.deny_unknown(&mut errors);
        if let (Some(head), Some(impactor), Some(contact), Some(output), Some(head_mass)) =
            (head, impactor, contact, output, head_mass)
        {
            match Scenario::new(head, impactor, contact) {
                Ok(scenario) if errors.is_empty() => {
                    return Ok(Self {
                        scenario,
                        output,
                        head_mass,
                    })
                }
                Ok(_) => {}
                Err(e) => errors.extend(e),
            }
        }
        Err(errors)
    }
}
