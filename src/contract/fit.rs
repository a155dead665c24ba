//! The `POST /fit` request and answer: the contact law's parameters identified from a measured
//! force pulse, with their uncertainty (the method is [`crate::service::fit`]'s).

use super::answer::ImpactResponse;
use super::check::Validator;
use super::impact::{in_document_order, touches, ContactParameters};
use super::impact::{BodyParameters, ImpactRequest, ModelName};
use super::request::{parse_with, RequestError};
use super::severity::AccelerationUnit;
use crate::domain::{Field, FieldError, ImpactCase, Num};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// A fitted field of the contact law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FitField {
    /// contact.radius (m).
    Radius,
    /// contact.e0 (N/m).
    E0,
    /// contact.e_inf (N/m).
    EInf,
    /// contact.gamma (1).
    Gamma,
    /// contact.tau_eps (s).
    TauEps,
}

impl FitField {
    /// The field's row of the scenario's field table.
    pub fn field(self) -> Field {
        match self {
            FitField::Radius => Field::ContactRadius,
            FitField::E0 => Field::ContactE0,
            FitField::EInf => Field::ContactEInf,
            FitField::Gamma => Field::ContactGamma,
            FitField::TauEps => Field::ContactTauEps,
        }
    }

    /// The field's name in `contact`.
    pub fn name(self) -> &'static str {
        self.field().spec().name
    }
}

/// A POST /fit request: the scenario of POST /impact with the fitted contact fields' values as
/// starting points (each may be omitted), which fields to fit, and the measured pulse.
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
    "contact": {"radius": 0.012, "e0": 4e9, "e_inf": 6e9, "gamma": 0.5, "tau_eps": 2e-6},
    "fit": ["e0", "e_inf", "gamma", "tau_eps"],
    "measured": {"csv": "time,force\n0,0\n2e-7,3150\n4e-7,5900\n6e-7,8000\n8e-7,9400\n1e-6,10300\n1.2e-6,10600\n1.4e-6,10200\n1.6e-6,9100\n1.8e-6,7300\n2e-6,4900\n2.2e-6,2100\n"}
}))]
pub struct FitRequest {
    /// Which model (no unit): `shells` (default) or `rigid`, as in POST /impact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelName>,
    /// Body 1, the head, as in POST /impact.
    pub head: BodyParameters,
    /// Body 2, the impactor, as in POST /impact.
    pub impactor: BodyParameters,
    /// The contact law: the fixed fields' values, and the fitted fields' starting points.
    pub contact: FitContact,
    /// The contact fields to fit, each once. Range: 1 to 5 of `radius`, `e0`, `e_inf`,
    /// `gamma`, `tau_eps`; the others are fixed at the given values.
    #[schema(min_items = 1, max_items = 5)]
    pub fit: Vec<FitField>,
    /// The measured force pulse.
    pub measured: Measured,
    /// Mass of the head (kg), for the fitted scenario's `severity` block. Range: > 0.
    /// Default 4.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 4.5)]
    pub head_mass: Option<f64>,
}

/// The contact law of a fit: as in POST /impact, but a fitted field may be omitted (the fit
/// then starts from a small grid of its own).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitContact {
    /// Contact-disk radius r0 (m). Range: 0 < r0 <= the smaller shell radius; required
    /// unless fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 0.012)]
    pub radius: Option<f64>,
    /// Relaxed stiffness E0 (N/m). Range: e0 > 0; required unless fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 5025000000.0)]
    pub e0: Option<f64>,
    /// Unrelaxed stiffness E_inf (N/m). Range: e_inf >= e0; required unless fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 5690000000.0)]
    pub e_inf: Option<f64>,
    /// Fractional order gamma (1). Range: 0 < gamma <= 1; required unless fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, maximum = 1.0, example = 0.6)]
    pub gamma: Option<f64>,
    /// Relaxation time tau_eps (s). Range: tau_eps > 0; required unless fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, example = 1e-6)]
    pub tau_eps: Option<f64>,
}

/// A measured pulse: `time` and `force` (and optionally `sigma`) as arrays, `csv`, or `time` and
/// the head's `acceleration` in `unit` (a drop-test record), one of the three.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Measured {
    /// The force pulse as arrays.
    Arrays(MeasuredArrays),
    /// The force pulse as CSV text.
    Csv(MeasuredCsv),
    /// The head's acceleration, fitted as the force head mass x acceleration.
    Acceleration(MeasuredAcceleration),
}

/// A measured head acceleration, as POST /severity takes it: the fit compares the model's force
/// with M1 a, M1 the head mass (`head.mass` in the rigid model, `head_mass` in the shells one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "MeasuredAcceleration")]
pub struct MeasuredAcceleration {
    /// Sample times (s). Range: finite, >= 0, strictly increasing; as many as `acceleration`,
    /// at least one more than the fitted fields, at most limits.max_times.
    #[schema(example = json!([0.0, 0.002, 0.004]))]
    pub time: Vec<f64>,
    /// The head's acceleration at each time, in `unit` (g or m/s^2). Range: finite, not all 0.
    #[schema(example = json!([0.0, 110.0, 60.0]))]
    pub acceleration: Vec<f64>,
    /// Unit of `acceleration` and `sigma` (no unit itself): "g" (9.80665 m/s^2) or "m/s2".
    pub unit: AccelerationUnit,
    /// Standard deviation of the acceleration's noise, in `unit`: one number or one per
    /// sample. Range: finite, > 0. Absent: estimated from the residuals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Sigma>,
}

/// A measured force pulse as arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "MeasuredArrays")]
pub struct MeasuredArrays {
    /// Sample times (s). Range: finite, >= 0, strictly increasing; as many as `force`, at
    /// least one more than the fitted fields, at most limits.max_times.
    #[schema(example = json!([0.0, 5e-7, 1e-6]))]
    pub time: Vec<f64>,
    /// Measured contact force at each time (N). Range: finite, not all zero.
    #[schema(example = json!([0.0, 7000.0, 10400.0]))]
    pub force: Vec<f64>,
    /// Standard deviation of the force's noise (N): one number for every sample or one per
    /// sample. Range: finite, > 0. Absent: estimated from the residuals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Sigma>,
}

/// A measured force pulse as CSV text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "MeasuredCsv")]
pub struct MeasuredCsv {
    /// The pulse as CSV text (no unit of its own; columns in s, N and N): a header
    /// `time,force` or `time,force,sigma`, then one row per sample (at least one more than
    /// the fitted fields, at most limits.max_times).
    #[schema(example = "time,force\n0,0\n5e-7,7000\n1e-6,10400\n")]
    pub csv: String,
}

/// The noise's standard deviation (N): one number, or one per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Sigma {
    /// The same for every sample (N).
    #[schema(title = "SigmaAll")]
    All(f64),
    /// One per sample (N).
    #[schema(title = "SigmaEach")]
    Each(Vec<f64>),
}

/// A validated fit request.
#[derive(Debug, Clone, PartialEq)]
pub struct FitCase {
    /// The scenario (fitted fields at their starts; an omitted start holds a placeholder) and
    /// head mass; its output is the measured times.
    pub case: ImpactCase,
    /// The fitted fields, in the order given.
    pub fit: Vec<FitField>,
    /// Whether each fitted field's start was given.
    pub given: Vec<bool>,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Measured force (N).
    pub force: Vec<f64>,
    /// Noise standard deviation per sample (N), if given.
    pub sigma: Option<Vec<f64>>,
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FittedParameter {
    /// The contact field (no unit).
    pub name: FitField,
    /// The fitted value (the field's unit: m, N/m, 1 or s).
    #[schema(example = 5.0e9)]
    pub value: f64,
    /// Its standard error (the field's unit), from the covariance (J^T J)^-1 s^2 by the
    /// delta method; null where the covariance is singular in this parameter.
    #[schema(example = 1.2e7)]
    pub standard_error: Option<f64>,
    /// The 95 % interval `[low, high]` (the field's unit), which holds `value`. Where
    /// `identifiable`: the profile-likelihood interval (the field held at each end, the other
    /// fitted fields re-fitted, the cost risen by t^2 s^2 / 2), or the covariance interval
    /// where that is narrower than a factor 1 + 1e-6 (the cost is quadratic over it).
    /// Otherwise the covariance interval, from (J^T J)^-1 s^2 in the reparametrized space (ln;
    /// logit for gamma and radius / R_min) and mapped back, not to be trusted; null where the
    /// covariance is singular or that interval spans more than a factor 1000 either way.
    #[schema(example = json!([4.98e9, 5.02e9]))]
    pub interval_95: Option<[f64; 2]>,
    /// Whether the data determine it (no unit): false where the covariance is singular in it,
    /// where the covariance interval spans more than a factor 10 either way in the
    /// reparametrized space, or where the profile's ends are not found within that range;
    /// false too where another fitted field fails one of these (the interval would hold only
    /// with that field at its fitted value). `reason` says which.
    #[schema(example = true)]
    pub identifiable: bool,
    /// Why `identifiable` is false, in words (no unit): the test that failed and, for fields
    /// the data fix only in combination, which fields to hold fixed. Null when it is true.
    #[schema(example = json!(null))]
    pub reason: Option<String>,
}

/// The answer of POST /fit.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FitResponse {
    /// The fitted parameters, in `fit` order.
    pub parameters: Vec<FittedParameter>,
    /// Correlation matrix of the estimates (1), rows and columns in `fit` order; null entries
    /// where singular.
    #[schema(example = json!([[1.0, 0.3], [0.3, 1.0]]))]
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Root mean square of the residuals F_fit - F_measured (N).
    #[schema(example = 42.0)]
    pub residual_rms: f64,
    /// Coefficient of determination 1 - SSR / SST (1).
    #[schema(example = 0.9999)]
    pub r_squared: f64,
    /// Samples less fitted parameters, a count (1).
    #[schema(example = 196)]
    pub degrees_of_freedom: usize,
    /// Levenberg-Marquardt iterations over all refined starts, a count (1).
    #[schema(example = 12)]
    pub iterations: usize,
    /// Whether the search met a convergence test (no unit); false: `contact` is the best point
    /// found.
    #[schema(example = true)]
    pub converged: bool,
    /// How the search of the best refined start ended, in words (no unit); its counts are a
    /// start's (`iterations` adds up every start's).
    #[schema(example = "the step fell below 1e-12 of the parameters")]
    pub termination: String,
    /// The fitted contact law (SI units, as in POST /impact).
    pub contact: ContactParameters,
    /// The fitted scenario's POST /impact answer, its history at the measured times.
    pub fitted: ImpactResponse,
}

/// The placeholder start of an omitted field (the service starts from a grid instead).
fn placeholder(field: FitField, contact: &Map<String, Value>, smaller_radius: f64) -> f64 {
    let get = |name: &str| contact.get(name).and_then(Value::as_f64);
    match field {
        FitField::Radius => 0.5 * smaller_radius,
        FitField::E0 => get("e_inf").map_or(1e9, |e| 0.5 * e),
        FitField::EInf => get("e0").map_or(2e9, |e| 2.0 * e),
        FitField::Gamma => 0.5,
        FitField::TauEps => 1e-6,
    }
}

impl FitRequest {
    /// Parses and validates a POST /fit body.
    ///
    /// # Errors
    /// [`RequestError::Syntax`] if the bytes are not JSON; [`RequestError::Invalid`] listing
    /// every violated rule, each naming its field.
    pub fn from_json_slice(
        body: &[u8],
        validator: &Validator,
        max_points: usize,
    ) -> Result<FitCase, RequestError> {
        parse_with(body, |value| Self::validate(&value, validator, max_points))
    }

    /// Validates a parsed JSON value; see [`FitRequest::from_json_slice`].
    ///
    /// # Errors
    /// Every violated rule, each naming its field.
    pub fn validate(
        value: &Value,
        validator: &Validator,
        max_points: usize,
    ) -> Result<FitCase, Vec<FieldError>> {
        let mut errors = validator.check("FitRequest", value, "");
        // The fitted fields.
        let mut fit: Vec<FitField> = Vec::new();
        if let (false, Some(list)) = (
            touches(&errors, "fit"),
            value.get("fit").and_then(Value::as_array),
        ) {
            for (i, item) in list.iter().enumerate() {
                if let Ok(field) = FitField::deserialize(item) {
                    if fit.contains(&field) {
                        errors.push(FieldError::new(
                            format!("fit[{i}]"),
                            format!("{} is named twice", field.name()),
                        ));
                    } else if field == FitField::Radius
                        && value.get("model").and_then(Value::as_str) == Some("rigid")
                    {
                        errors.push(FieldError::new(
                            format!("fit[{i}]"),
                            "radius cannot be fitted in the rigid model: the contact radius \
                             enters only the contact pressure, not the force",
                        ));
                    } else {
                        fit.push(field);
                    }
                }
            }
        }
        // The measured pulse.
        let measured = if touches(&errors, "measured") {
            None
        } else {
            value
                .get("measured")
                .and_then(|m| measured_of(m, fit.len(), max_points, &mut errors))
        };
        // The scenario, omitted starts filled in.
        let mut contact = value
            .get("contact")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        let smaller = ["head", "impactor"]
            .iter()
            .filter_map(|b| {
                value
                    .pointer(&format!("/{b}/radius"))
                    .and_then(Value::as_f64)
            })
            .fold(f64::INFINITY, f64::min);
        let mut given = Vec::new();
        for &field in &fit {
            given.push(contact.contains_key(field.name()));
        }
        for &field in &fit {
            if !contact.contains_key(field.name()) {
                let start = placeholder(field, &contact, smaller);
                contact.insert(field.name().to_owned(), Value::from(start));
            }
        }
        if !touches(&errors, "contact") && !touches(&errors, "fit") {
            for name in ["radius", "e0", "e_inf", "gamma", "tau_eps"] {
                if !contact.contains_key(name) {
                    errors.push(FieldError::new(
                        format!("contact.{name}"),
                        "is required unless it is fitted (named in `fit`)",
                    ));
                }
            }
        }
        let mut impact = Map::new();
        for name in ["model", "head", "impactor"] {
            if let Some(body) = value.get(name) {
                impact.insert(name.to_owned(), body.clone());
            }
        }
        impact.insert("contact".to_owned(), Value::Object(contact));
        if let Some(mass) = value.get("head_mass") {
            impact.insert("head_mass".to_owned(), mass.clone());
        }
        let case = match ImpactRequest::validate(&Value::Object(impact), validator) {
            Ok(case) => Some(case),
            Err(more) => {
                for e in more {
                    if !errors.contains(&e) {
                        errors.push(e);
                    }
                }
                None
            }
        };
        match (case, measured) {
            (Some(case), Some((time, mut force, mut sigma))) if errors.is_empty() => {
                // An acceleration becomes the force that gives it the head: M1 a.
                if let Some(scale) = acceleration_scale(value) {
                    let newtons = scale * case.head_mass().kilograms();
                    force.iter_mut().for_each(|f| *f *= newtons);
                    if let Some(sigma) = &mut sigma {
                        sigma.iter_mut().for_each(|s| *s *= newtons);
                    }
                }
                let case = ImpactCase::new(
                    *case.scenario(),
                    crate::domain::OutputSpec::Times(time.clone()),
                )
                .with_head_mass(case.head_mass());
                Ok(FitCase {
                    case,
                    fit,
                    given,
                    time,
                    force,
                    sigma,
                })
            }
            _ => {
                if errors.is_empty() {
                    errors.push(FieldError::new("measured", "is required"));
                }
                in_document_order(&mut errors, value);
                Err(errors)
            }
        }
    }
}

type Pulse = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);

/// The pulse of `measured` (schema-valid), checked; `None` with its errors pushed.
fn measured_of(
    measured: &Value,
    parameters: usize,
    max_points: usize,
    errors: &mut Vec<FieldError>,
) -> Option<Pulse> {
    let numbers = |name: &str| -> Option<Vec<f64>> {
        measured
            .get(name)
            .and_then(Value::as_array)
            .map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect())
    };
    let before = errors.len();
    let acceleration = measured.get("acceleration").is_some();
    let (time, force, sigma, at) = if let Some(csv) = measured.get("csv").and_then(Value::as_str) {
        for other in ["time", "force", "sigma"] {
            if measured.get(other).is_some() {
                errors.push(FieldError::new(
                    format!("measured.{other}"),
                    "must not be given beside measured.csv",
                ));
            }
        }
        let (time, force, sigma) = parse_csv(csv, errors)?;
        (time, force, sigma, ["measured.csv"; 3])
    } else {
        let values = if acceleration {
            "acceleration"
        } else {
            "force"
        };
        let (Some(time), Some(force)) = (numbers("time"), numbers(values)) else {
            errors.push(FieldError::new(
                "measured",
                "must hold `time` and `force` (arrays), `csv`, or `time`, `acceleration` and \
                 `unit`",
            ));
            return None;
        };
        let sigma = match measured.get("sigma") {
            None | Some(Value::Null) => None,
            Some(Value::Array(_)) => numbers("sigma"),
            Some(v) => Some(vec![v.as_f64().unwrap_or(f64::NAN); time.len()]),
        };
        let values = if acceleration {
            "measured.acceleration"
        } else {
            "measured.force"
        };
        (
            time,
            force,
            sigma,
            ["measured.time", values, "measured.sigma"],
        )
    };
    let unit = if acceleration { "the unit" } else { "N" };
    let n = time.len();
    if force.len() != n {
        errors.push(FieldError::new(
            at[1],
            format!(
                "must have as many entries as time ({n}), got {}",
                force.len()
            ),
        ));
    }
    if let Some(s) = &sigma {
        if s.len() != n {
            errors.push(FieldError::new(
                at[2],
                format!("must have as many entries as time ({n}), got {}", s.len()),
            ));
        }
        if let Some(k) = s.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            errors.push(FieldError::new(
                at[2],
                format!("entry {k} must be a finite number > 0 ({unit})"),
            ));
        }
    }
    if n < parameters + 1 || n < 2 {
        errors.push(FieldError::new(
            at[0],
            format!(
                "must have at least {} samples (the fitted fields + 1), got {n}",
                (parameters + 1).max(2)
            ),
        ));
    }
    if n > max_points {
        errors.push(FieldError::new(
            at[0],
            format!("must have at most limits.max_times = {max_points} samples, got {n}"),
        ));
    }
    if let Some(k) = time.iter().position(|t| !(t.is_finite() && *t >= 0.0)) {
        errors.push(FieldError::new(
            at[0],
            format!(
                "entry {k} must be a finite time >= 0 (s), got {}",
                Num(time[k])
            ),
        ));
    } else if let Some(k) = time.windows(2).position(|w| w[1] <= w[0]) {
        errors.push(FieldError::new(
            at[0],
            format!(
                "must be strictly increasing: entry {} = {} s follows {} s",
                k + 1,
                Num(time[k + 1]),
                Num(time[k])
            ),
        ));
    }
    if let Some(k) = force.iter().position(|f| !f.is_finite()) {
        errors.push(FieldError::new(
            at[1],
            format!("entry {k} must be a finite number ({unit})"),
        ));
    } else if force.iter().all(|f| *f == 0.0) {
        errors.push(FieldError::new(
            at[1],
            "is zero throughout: there is no pulse to fit",
        ));
    }
    (errors.len() == before).then_some((time, force, sigma))
}

/// The m/s^2 of one unit of a measured acceleration (`None` for a measured force).
fn acceleration_scale(value: &Value) -> Option<f64> {
    let measured = value.get("measured")?;
    measured.get("acceleration")?;
    let unit: AccelerationUnit = serde_json::from_value(measured.get("unit")?.clone()).ok()?;
    Some(match unit {
        AccelerationUnit::StandardGravity => crate::severity::STANDARD_GRAVITY,
        AccelerationUnit::MetresPerSecondSquared => 1.0,
    })
}

/// The columns of `time,force[,sigma]` CSV text.
fn parse_csv(text: &str, errors: &mut Vec<FieldError>) -> Option<Pulse> {
    let mut lines = text
        .lines()
        .map(str::trim)
        .enumerate()
        .filter(|(_, l)| !l.is_empty());
    let header: Vec<String> = match lines.next() {
        Some((_, h)) => h
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect(),
        None => {
            errors.push(FieldError::new("measured.csv", "is empty"));
            return None;
        }
    };
    let with_sigma = match header.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["time", "force"] => false,
        ["time", "force", "sigma"] => true,
        _ => {
            errors.push(FieldError::new(
                "measured.csv",
                format!(
                    "the header must be `time,force` or `time,force,sigma`, got `{}`",
                    header.join(",")
                ),
            ));
            return None;
        }
    };
    let (mut time, mut force, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        let parsed: Vec<f64> = cells.iter().filter_map(|c| c.parse().ok()).collect();
        if cells.len() != header.len() || parsed.len() != cells.len() {
            errors.push(FieldError::new(
                "measured.csv",
                format!(
                    "line {}: expected {} numbers separated by commas, got `{row}`",
                    line + 1,
                    header.len()
                ),
            ));
            return None;
        }
        time.push(parsed[0]);
        force.push(parsed[1]);
        if with_sigma {
            sigma.push(parsed[2]);
        }
    }
    Some((time, force, with_sigma.then_some(sigma)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_are_read_and_bad_rows_named() {
        let mut errors = Vec::new();
        let (t, f, s) = parse_csv("time,force,sigma\n0,0,1\n1e-6, 5 ,2\n", &mut errors).unwrap();
        assert_eq!(
            (t, f, s),
            (vec![0.0, 1e-6], vec![0.0, 5.0], Some(vec![1.0, 2.0]))
        );
        assert!(parse_csv("time,force\n0,x\n", &mut errors).is_none());
        assert!(errors[0].message.contains("line 2"), "{errors:?}");
    }
}
