//! The `POST /severity` request, declared once: times and either accelerations with their unit
//! or forces with the mass they act on, and the optional SAE J211 filter.
//!
//! ```text
//! a (g) = acceleration                 (unit "g")
//!       = acceleration / g0            (unit "m/s2"),   g0 = 9.80665 m/s^2
//!       = force / (mass g0)
//! ```

use super::check::Validator;
use super::impact::typed;
use super::request::Request;
use crate::domain::{FieldError, Num};
use crate::severity::{ChannelFrequencyClass, FilterError, Pulse, PulseArray, STANDARD_GRAVITY};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::openapi::schema::{ObjectBuilder, SchemaType, Type};
use utoipa::openapi::{RefOr, Schema};
use utoipa::ToSchema;

/// A POST /severity request: an acceleration history, given either as `acceleration` with its
/// `unit` or as `force` with the `mass` it acts on. The criteria are computed on the
/// piecewise-linear interpolant of the samples, after the SAE J211 filter if `cfc` is given.
/// Unknown fields are rejected (422).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(example = json!({
    "time": [0.0, 0.002, 0.004, 0.006, 0.008, 0.010],
    "acceleration": [0.0, 40.0, 80.0, 80.0, 40.0, 0.0],
    "unit": "g"
}))]
pub enum SeverityRequest {
    /// Accelerations in g or m/s^2.
    Acceleration(AccelerationPulse),
    /// Forces on a mass.
    Force(ForcePulse),
}

/// An acceleration record: times, accelerations and their unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "AccelerationPulse")]
pub struct AccelerationPulse {
    /// Sample times, in seconds (s). Range: finite, strictly increasing, 2 to
    /// limits.max_samples entries; uniformly spaced (within a relative 1e-6) when `cfc` is
    /// given.
    #[schema(min_items = 2, example = json!([0.0, 0.001, 0.002]))]
    pub time: Vec<f64>,
    /// Acceleration at each time, in the unit of `unit` (g or m/s^2). Range: finite, one per
    /// time.
    #[schema(min_items = 2, example = json!([0.0, 50.0, 0.0]))]
    pub acceleration: Vec<f64>,
    /// Unit of `acceleration` (no unit itself). Range: exactly "g" (9.80665 m/s^2) or "m/s2".
    pub unit: AccelerationUnit,
    /// SAE J211 channel frequency class (Hz) of the filter to apply first. Range: 60, 180,
    /// 600 or 1000; absent or null: no filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cfc: Option<Cfc>,
}

/// A force record: times, forces and the mass they act on (a = force / mass).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "ForcePulse")]
pub struct ForcePulse {
    /// Sample times, in seconds (s). Range: finite, strictly increasing, 2 to
    /// limits.max_samples entries; uniformly spaced (within a relative 1e-6) when `cfc` is
    /// given.
    #[schema(min_items = 2, example = json!([0.0, 0.001, 0.002]))]
    pub time: Vec<f64>,
    /// Force at each time, in newtons (N), acting on `mass`. Range: finite, one per time.
    #[schema(min_items = 2, example = json!([0.0, 2200.0, 0.0]))]
    pub force: Vec<f64>,
    /// Mass the force acts on, in kilograms (kg). Range: finite, > 0.
    #[schema(exclusive_minimum = 0.0, example = 4.5)]
    pub mass: f64,
    /// SAE J211 channel frequency class (Hz) of the filter to apply first. Range: 60, 180,
    /// 600 or 1000; absent or null: no filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cfc: Option<Cfc>,
}

/// Unit of a given acceleration: "g" (multiples of g0 = 9.80665 m/s^2) or "m/s2".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum AccelerationUnit {
    /// Multiples of g0 = 9.80665 m/s^2.
    #[serde(rename = "g")]
    StandardGravity,
    /// m/s^2.
    #[serde(rename = "m/s2")]
    MetresPerSecondSquared,
}

/// SAE J211 channel frequency class, in hertz (Hz), of the filter applied first (2nd-order
/// Butterworth forward and backward, J211-1 Appendix C): 60, 180, 600 or 1000. The sampling
/// rate must exceed 2 x 2.0775 x CFC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "u16")]
pub struct Cfc(pub ChannelFrequencyClass);

impl TryFrom<f64> for Cfc {
    type Error = String;
    fn try_from(x: f64) -> Result<Self, String> {
        (x.fract() == 0.0 && x >= 0.0 && x <= u64::MAX as f64)
            .then(|| ChannelFrequencyClass::from_number(x as u64))
            .flatten()
            .map(Cfc)
            .ok_or_else(|| format!("{} is not a CFC class", Num(x)))
    }
}

impl From<Cfc> for u16 {
    fn from(class: Cfc) -> u16 {
        class.0.number() as u16
    }
}

impl utoipa::PartialSchema for Cfc {
    #[allow(deprecated)] // 3.0-style `example`, as every other field of the document
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(SchemaType::Type(Type::Integer))
            .enum_values(Some([60, 180, 600, 1000]))
            .description(Some(
                "SAE J211 channel frequency class, in hertz (Hz), of the filter applied first \
                 (2nd-order Butterworth forward and backward, J211-1 Appendix C). Range: 60, \
                 180, 600 or 1000; the sampling rate must exceed 2 x 2.0775 x CFC.",
            ))
            .example(Some(1000.into()))
            .into()
    }
}

impl ToSchema for Cfc {}

/// What a validated request gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeverityInput {
    /// An acceleration in this unit.
    Acceleration(AccelerationUnit),
    /// A force (N) on a body of this mass (kg).
    Force {
        /// Mass (kg), > 0.
        mass: f64,
    },
}

/// A validated `POST /severity` request: the pulse in g (already filtered when a CFC class was
/// asked for).
#[derive(Debug, Clone, PartialEq)]
pub struct SeverityCase {
    pulse: Pulse,
    input: SeverityInput,
    filter: Option<ChannelFrequencyClass>,
}

impl SeverityCase {
    /// The pulse the criteria are computed on (g, filtered if asked).
    pub fn pulse(&self) -> &Pulse {
        &self.pulse
    }
    /// What the request gave.
    pub fn input(&self) -> SeverityInput {
        self.input
    }
    /// The CFC filter applied, if any.
    pub fn filter(&self) -> Option<ChannelFrequencyClass> {
        self.filter
    }
}

impl SeverityRequest {
    /// The rules JSON Schema cannot state (equal lengths, increasing times, a sampling the
    /// filter admits), then the pulse in g.
    fn into_case(self) -> Result<SeverityCase, Vec<FieldError>> {
        let (time, values, values_field, input, cfc) = match self {
            SeverityRequest::Acceleration(p) => (
                p.time,
                p.acceleration,
                "acceleration",
                SeverityInput::Acceleration(p.unit),
                p.cfc,
            ),
            SeverityRequest::Force(p) => (
                p.time,
                p.force,
                "force",
                SeverityInput::Force { mass: p.mass },
                p.cfc,
            ),
        };
        let mut errors = Vec::new();
        if values.len() != time.len() {
            errors.push(FieldError::new(
                values_field,
                format!(
                    "holds {} values but time holds {}; they must have the same length",
                    values.len(),
                    time.len()
                ),
            ));
        }
        if let Some(k) = (1..time.len()).find(|&k| time[k] <= time[k - 1]) {
            errors.push(FieldError::new(
                format!("time[{k}]"),
                format!(
                    "times must be strictly increasing: {} s is not greater than time[{}] = {} s",
                    Num(time[k]),
                    k - 1,
                    Num(time[k - 1])
                ),
            ));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let to_g = match input {
            SeverityInput::Acceleration(AccelerationUnit::StandardGravity) => 1.0,
            SeverityInput::Acceleration(AccelerationUnit::MetresPerSecondSquared) => {
                1.0 / STANDARD_GRAVITY
            }
            SeverityInput::Force { mass } => 1.0 / (mass * STANDARD_GRAVITY),
        };
        let acceleration: Vec<f64> = values.iter().map(|v| v * to_g).collect();
        if let Some(k) = acceleration.iter().position(|a| !a.is_finite()) {
            return Err(vec![FieldError::new(
                format!("{values_field}[{k}]"),
                "the acceleration it gives overflows the floating-point range",
            )]);
        }
        let pulse = Pulse::new(time, acceleration).map_err(|list| {
            list.into_iter()
                .map(|e| {
                    let field = match e.array() {
                        PulseArray::Time => "time",
                        PulseArray::Values => values_field,
                    };
                    FieldError::new(field, e.to_string())
                })
                .collect::<Vec<_>>()
        })?;
        let filter = cfc.map(|c| c.0);
        let pulse = match filter {
            None => pulse,
            Some(class) => pulse.filtered(class).map_err(|e| {
                let field = match e {
                    FilterError::NonUniform { .. } => "time",
                    FilterError::TooSlow { .. } => "cfc",
                };
                vec![FieldError::new(field, e.to_string())]
            })?,
        };
        Ok(SeverityCase {
            pulse,
            input,
            filter,
        })
    }
}

impl Request for SeverityRequest {
    type Case = SeverityCase;

    fn from_value(value: Value, validator: &Validator) -> Result<SeverityCase, Vec<FieldError>> {
        let errors = validator.check("SeverityRequest", &value, "");
        if !errors.is_empty() {
            return Err(errors);
        }
        let request: SeverityRequest = typed(&value, "").map_err(|e| vec![e])?;
        request.into_case()
    }
}
