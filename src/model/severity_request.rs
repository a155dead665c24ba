//! `POST /severity` request: JSON to a validated acceleration pulse, every violated rule
//! reported with its field.
//!
//! ```text
//! {"time": [s...], "acceleration": [...], "unit": "g" | "m/s2", "cfc": 60|180|600|1000}
//! {"time": [s...], "force": [N...], "mass": kg, "cfc": ...}
//! a (g) = acceleration                 (unit "g")
//!       = acceleration / g0            (unit "m/s2"),   g0 = 9.80665 m/s^2
//!       = force / (mass g0)
//! ```

use super::parse::{kind, number_at, Fields};
use super::shown::{self, Num};
use super::{FieldError, Limits, RequestError};
use crate::severity::{ChannelFrequencyClass, FilterError, Pulse, PulseArray, STANDARD_GRAVITY};
use serde_json::Value;

/// Unit of a given acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelerationUnit {
    /// Multiples of g0 = 9.80665 m/s^2.
    StandardGravity,
    /// m/s^2.
    MetresPerSecondSquared,
}

/// What the request gave.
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
pub struct SeverityRequest {
    pulse: Pulse,
    input: SeverityInput,
    filter: Option<ChannelFrequencyClass>,
}

/// At most this many errors about the entries of one array are listed.
const MAX_ENTRY_ERRORS: usize = 20;

impl SeverityRequest {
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

    /// Parses and validates a request body.
    ///
    /// # Errors
    /// [`RequestError::Syntax`] if the bytes are not JSON, [`RequestError::Invalid`] with every
    /// violated rule otherwise.
    pub fn from_json_slice(body: &[u8], limits: &Limits) -> Result<Self, RequestError> {
        super::parse::validated_json(body, |value| Self::from_json_value(value, limits))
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
        let time = root.get("time");
        let acceleration = root.get("acceleration");
        let unit = root.get("unit");
        let force = root.get("force");
        let mass = root.get("mass");
        let cfc = root.get("cfc");
        root.deny_unknown(&mut errors);
        let present = |v: Option<&Value>| v.is_some_and(|v| !v.is_null());

        let time = match time {
            Some(v) if !v.is_null() => numbers(v, "time", "s", limits, &mut errors),
            _ => {
                errors.push(FieldError::new(
                    "time",
                    "is required (an array of strictly increasing times in s)",
                ));
                None
            }
        };

        let (values_field, input, values) = match (present(acceleration), present(force)) {
            (true, true) => {
                errors.push(FieldError::new(
                    "force",
                    "give either acceleration (with unit) or force (with mass), not both",
                ));
                ("acceleration", None, None)
            }
            (false, false) => {
                errors.push(FieldError::new(
                    "acceleration",
                    "is required: give acceleration (with unit) or force (N, with mass)",
                ));
                ("acceleration", None, None)
            }
            (true, false) => {
                if present(mass) {
                    errors.push(FieldError::new(
                        "mass",
                        "only goes with force; an acceleration needs none",
                    ));
                }
                let unit = acceleration_unit(unit, &mut errors);
                let values = numbers(
                    acceleration.unwrap_or(&Value::Null),
                    "acceleration",
                    "g or m/s2",
                    limits,
                    &mut errors,
                );
                (
                    "acceleration",
                    unit.map(SeverityInput::Acceleration),
                    values,
                )
            }
            (false, true) => {
                if present(unit) {
                    errors.push(FieldError::new(
                        "unit",
                        "only goes with acceleration; force is always in N",
                    ));
                }
                let mass = match mass {
                    Some(v) if !v.is_null() => match number_at(v, "mass", "kg", &mut errors) {
                        Some(m) if m > 0.0 => Some(m),
                        Some(m) => {
                            errors.push(FieldError::new(
                                "mass",
                                format!(
                                    "must be a finite number greater than 0 (kg), got {}",
                                    Num(m)
                                ),
                            ));
                            None
                        }
                        None => None,
                    },
                    _ => {
                        errors.push(FieldError::new(
                            "mass",
                            "is required with force (kg, > 0): a = force / mass",
                        ));
                        None
                    }
                };
                let values = numbers(
                    force.unwrap_or(&Value::Null),
                    "force",
                    "N",
                    limits,
                    &mut errors,
                );
                (
                    "force",
                    mass.map(|mass| SeverityInput::Force { mass }),
                    values,
                )
            }
        };

        let filter = match cfc {
            None | Some(Value::Null) => Some(None),
            Some(v) => match v.as_u64().and_then(ChannelFrequencyClass::from_number) {
                Some(class) => Some(Some(class)),
                None => {
                    errors.push(FieldError::new(
                        "cfc",
                        format!(
                            "must be an SAE J211 channel frequency class: 60, 180, 600 or 1000, got {}",
                            shown::value(v)
                        ),
                    ));
                    None
                }
            },
        };

        if let (Some(time), Some(values)) = (&time, &values) {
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
        }
        let (Some(time), Some(values), Some(input), Some(filter)) = (time, values, input, filter)
        else {
            return Err(errors);
        };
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
        Ok(Self {
            pulse,
            input,
            filter,
        })
    }
}

fn acceleration_unit(
    unit: Option<&Value>,
    errors: &mut Vec<FieldError>,
) -> Option<AccelerationUnit> {
    match unit {
        None | Some(Value::Null) => {
            errors.push(FieldError::new(
                "unit",
                "is required with acceleration: \"g\" or \"m/s2\"",
            ));
            None
        }
        Some(Value::String(s)) if s == "g" => Some(AccelerationUnit::StandardGravity),
        Some(Value::String(s)) if s == "m/s2" => Some(AccelerationUnit::MetresPerSecondSquared),
        Some(other) => {
            errors.push(FieldError::new(
                "unit",
                format!("must be \"g\" or \"m/s2\", got {}", shown::value(other)),
            ));
            None
        }
    }
}

/// An array of finite numbers with at least 2 and at most limits.max_samples entries.
fn numbers(
    value: &Value,
    field: &str,
    unit: &str,
    limits: &Limits,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<f64>> {
    let Some(list) = value.as_array() else {
        errors.push(FieldError::new(
            field,
            format!("must be an array of numbers ({unit}), got {}", kind(value)),
        ));
        return None;
    };
    if list.len() < 2 {
        errors.push(FieldError::new(
            field,
            format!("must hold at least 2 samples, got {}", list.len()),
        ));
        return None;
    }
    if list.len() > limits.max_samples {
        errors.push(FieldError::new(
            field,
            format!(
                "holds {} samples; at most {} (limits.max_samples) are allowed",
                list.len(),
                limits.max_samples
            ),
        ));
        return None;
    }
    let before = errors.len();
    let mut out = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        if errors.len() - before >= MAX_ENTRY_ERRORS {
            break;
        }
        if let Some(x) = number_at(v, &format!("{field}[{i}]"), unit, errors) {
            out.push(x);
        }
    }
    (errors.len() == before).then_some(out)
}
