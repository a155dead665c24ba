//! The `POST /impact/sweep` request: a base `/impact` request, the JSON path of one numeric field
//! of it, and the values that field takes (a list, or a linear or logarithmic range).
//!
//! Every point is the base with the value written into it, validated as an ordinary
//! `/impact` request ([`ImpactRequest::validate`]), so a point is exactly the request a client
//! would have sent to `POST /impact` (and shares its cache entry). A value the contract rejects
//! (`contact.gamma = 1.5`) fails only its own point. An error that every point shares word for
//! word on another field than the swept one is the base's fault and fails the whole request,
//! named `base.<field>`.

use super::check::Validator;
use super::impact::{touches, typed, ImpactRequest};
use super::request::Request;
use crate::domain::{FieldError, ImpactCase, Num};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// A POST /impact/sweep request: a base /impact request, the field to vary and its values,
/// given either as `values` or as `range` (exactly one of them). Unknown fields are rejected
/// (422).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(example = json!({
    "base": {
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
    },
    "parameter": "contact.gamma",
    "values": [0.2, 0.6, 1.0, 1.5]
}))]
pub enum SweepRequest {
    /// The values as a list.
    Values(SweepValues),
    /// The values as a range.
    Range(SweepOverRange),
}

/// A sweep over listed values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "SweepValues")]
pub struct SweepValues {
    /// The /impact request every point starts from (its `output` and `head_mass` apply to
    /// every point). Its own value of the swept field is ignored and may be absent. Range: a
    /// valid /impact request once the swept field is set; a fault on another field (an error
    /// every point shares) is a 422 naming `base.<field>`.
    #[schema(value_type = ImpactRequest)]
    pub base: Map<String, Value>,
    /// JSON path of the swept field in the base (no unit; the values are in that field's
    /// unit). Range: one of the numeric fields of an /impact request, as listed.
    #[schema(value_type = String, example = "contact.gamma")]
    pub parameter: String,
    /// The values of the swept field, in its unit (e.g. 1 for contact.gamma, s for
    /// contact.tau_eps, m/s for impactor.velocity), answered in this order. Range: 1 to
    /// limits.max_sweep_points numbers; a value the field does not admit fails only its point.
    #[schema(min_items = 1, example = json!([0.2, 0.6, 1.0]))]
    pub values: Vec<f64>,
    /// Whether each point's result includes the force history (time in s, force in N) at the
    /// base's output times. Range: true or false; default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = false)]
    pub history: Option<bool>,
}

/// A sweep over equally spaced values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "SweepOverRange")]
pub struct SweepOverRange {
    /// The /impact request every point starts from; as in `SweepValues`.
    #[schema(value_type = ImpactRequest)]
    pub base: Map<String, Value>,
    /// JSON path of the swept field in the base (no unit; the values are in that field's
    /// unit). Range: one of the numeric fields of an /impact request, as listed.
    #[schema(value_type = String, example = "contact.tau_eps")]
    pub parameter: String,
    /// Equally spaced values from `min` to `max`.
    pub range: SweepRange,
    /// Whether each point's result includes the force history (time in s, force in N) at the
    /// base's output times. Range: true or false; default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = false)]
    pub history: Option<bool>,
}

/// `points` values from `min` to `max`, both included, in the unit of the swept field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRange {
    /// First value (the unit of the swept field). Range: finite; > 0 on a log scale.
    #[schema(example = 1e-9)]
    pub min: f64,
    /// Last value (the unit of the swept field). Range: finite, > min.
    #[schema(example = 1e-3)]
    pub max: f64,
    /// Number of values, a dimensionless count (1). Range: integer from 2 to
    /// limits.max_sweep_points.
    #[serde(deserialize_with = "super::impact::count")]
    #[schema(minimum = 2, example = 7)]
    pub points: u64,
    /// Spacing; default "linear".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<RangeScale>,
}

/// How the points of a range are spaced: "linear", min + (max - min) k / (points - 1), or
/// "log", min (max / min)^(k / (points - 1)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum RangeScale {
    /// Equal differences: min + (max - min) k / (points - 1).
    Linear,
    /// Equal ratios: min (max / min)^(k / (points - 1)); min and max > 0.
    Log,
}

impl RangeScale {
    /// The `points` values from `min` to `max`, both ends exact.
    pub fn values(self, min: f64, max: f64, points: usize) -> Vec<f64> {
        if points == 1 {
            return vec![min];
        }
        let last = points - 1;
        (0..points)
            .map(|k| {
                if k == 0 {
                    min
                } else if k == last {
                    max
                } else {
                    let fraction = k as f64 / last as f64;
                    match self {
                        RangeScale::Linear => min + (max - min) * fraction,
                        RangeScale::Log => min * (max / min).powf(fraction),
                    }
                }
            })
            .collect()
    }
}

/// A validated sweep: the swept field, its values and, per value, the `/impact` computation of
/// that point or every rule it breaks.
#[derive(Debug, Clone)]
pub struct SweepCase {
    parameter: String,
    history: bool,
    points: Vec<SweepPoint>,
    /// The field that says how many points there are: `values` or `range.points`.
    count_field: &'static str,
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// The value of the swept field.
    pub value: f64,
    /// The `/impact` computation of this point, or every rule it breaks (field paths relative
    /// to the point's request, as `POST /impact` would name them).
    pub request: Result<ImpactCase, Vec<FieldError>>,
}

impl SweepCase {
    /// The swept field's JSON path, e.g. `contact.gamma`.
    pub fn parameter(&self) -> &str {
        &self.parameter
    }
    /// Whether each point's answer includes the force history.
    pub fn history(&self) -> bool {
        self.history
    }
    /// The field that says how many points there are: `values` or `range.points`.
    pub fn count_field(&self) -> &'static str {
        self.count_field
    }
    /// The points, in the order of `values` (or from `range.min` to `range.max`).
    pub fn points(&self) -> &[SweepPoint] {
        &self.points
    }
    /// Takes the points out.
    pub fn into_points(self) -> Vec<SweepPoint> {
        self.points
    }
}

impl SweepRequest {
    /// Validates a parsed JSON value; see [`SweepRequest::from_json_slice`].
    ///
    /// # Errors
    /// Every violated rule of the sweep and of its base, each naming its field.
    pub fn validate(value: &Value, validator: &Validator) -> Result<SweepCase, Vec<FieldError>> {
        let mut errors = validator.check("SweepRequest", value, "");
        // The base is judged point by point, with the swept value in it.
        errors.retain(|e| !e.field.starts_with("base.") && !e.field.starts_with("base["));
        range_rules(value, &mut errors);
        if !errors.is_empty() {
            return Err(errors);
        }
        let request: SweepRequest = typed(value, "").map_err(|e| vec![e])?;
        let (base, parameter, values, history, count_field) = match request {
            SweepRequest::Values(s) => (s.base, s.parameter, s.values, s.history, "values"),
            SweepRequest::Range(s) => {
                let scale = s.range.scale.unwrap_or(RangeScale::Linear);
                let values = scale.values(s.range.min, s.range.max, s.range.points as usize);
                (s.base, s.parameter, values, s.history, "range.points")
            }
        };
        let points: Vec<SweepPoint> = values
            .into_iter()
            .map(|value| SweepPoint {
                value,
                request: ImpactRequest::validate(&substituted(&base, &parameter, value), validator),
            })
            .collect();
        let shared = errors_of_every_point(&points, &parameter);
        if !shared.is_empty() {
            return Err(shared
                .into_iter()
                .map(|e| {
                    let field = if e.field == "request body" {
                        "base".to_owned()
                    } else {
                        format!("base.{}", e.field)
                    };
                    FieldError::new(field, e.message)
                })
                .collect());
        }
        Ok(SweepCase {
            parameter,
            history: history.unwrap_or(false),
            points,
            count_field,
        })
    }
}

/// The rules of a range JSON Schema cannot state, checked whenever `min` and `max` are valid
/// numbers: max > min, and min > 0 on a log scale.
fn range_rules(value: &Value, errors: &mut Vec<FieldError>) {
    let Some(range) = value.get("range") else {
        return;
    };
    let number = |name: &str| {
        let path = format!("range.{name}");
        (!touches(errors, &path))
            .then(|| range.get(name).and_then(Value::as_f64))
            .flatten()
    };
    let (Some(min), Some(max)) = (number("min"), number("max")) else {
        return;
    };
    if max <= min {
        errors.push(FieldError::new(
            "range.max",
            format!(
                "must be greater than range.min = {}, got {}",
                Num(min),
                Num(max)
            ),
        ));
    }
    if range.get("scale") == Some(&Value::from("log")) && min <= 0.0 {
        errors.push(FieldError::new(
            "range.min",
            format!("must be greater than 0 for a log scale, got {}", Num(min)),
        ));
    }
}

/// The base with `parameter` set to `value` ([`super::request::set_path`]: a parent object
/// that the base lacks is created, `output` for `output.t_end`).
fn substituted(base: &Map<String, Value>, parameter: &str, value: f64) -> Value {
    let mut point = base.clone();
    super::request::set_path(&mut point, parameter, Value::from(value));
    Value::Object(point)
}

/// The errors, on other fields than `parameter`, that every point has (none if any point is
/// valid): the base's own faults.
fn errors_of_every_point(points: &[SweepPoint], parameter: &str) -> Vec<FieldError> {
    let mut shared: Option<Vec<FieldError>> = None;
    for point in points {
        let Err(errors) = &point.request else {
            return Vec::new();
        };
        let others = errors.iter().filter(|e| e.field != parameter);
        shared = Some(match shared {
            None => others.cloned().collect(),
            Some(so_far) => so_far.into_iter().filter(|e| errors.contains(e)).collect(),
        });
        if shared.as_ref().is_some_and(Vec::is_empty) {
            return Vec::new();
        }
    }
    shared.unwrap_or_default()
}

impl Request for SweepRequest {
    type Case = SweepCase;

    fn from_value(value: Value, validator: &Validator) -> Result<SweepCase, Vec<FieldError>> {
        SweepRequest::validate(&value, validator)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn base() -> Value {
        json!({
            "head": {"radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6.5e9,
                     "poisson_ratio": 0.22, "velocity": 0.0},
            "impactor": {"radius": 0.08, "thickness": 0.007, "density": 1900,
                         "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 3.0},
            "contact": {"radius": 0.012, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.6,
                        "tau_eps": 1e-6}
        })
    }

    fn parse(body: Value) -> Result<SweepCase, Vec<FieldError>> {
        let limits = crate::contract::Limits {
            max_sweep_points: 100,
            ..crate::contract::Limits::default()
        };
        SweepRequest::validate(&body, &crate::contract::Contract::new(limits).validator)
    }

    fn fields(errors: &[FieldError]) -> Vec<&str> {
        errors.iter().map(|e| e.field.as_str()).collect()
    }

    #[test]
    fn ranges_end_exactly_at_min_and_max() {
        let log = RangeScale::Log.values(1e-9, 1e-3, 7);
        assert_eq!((log[0], log[6]), (1e-9, 1e-3));
        for (k, v) in log.iter().enumerate() {
            let want = 10f64.powi(k as i32 - 9);
            assert!((v - want).abs() <= 1e-14 * want, "{k}: {v} vs {want}");
        }
        let linear = RangeScale::Linear.values(0.2, 1.0, 5);
        assert_eq!(linear.len(), 5);
        assert_eq!((linear[0], linear[4]), (0.2, 1.0));
        assert!((linear[2] - 0.6).abs() < 1e-15);
    }

    #[test]
    fn an_invalid_value_fails_only_its_point() {
        let sweep = parse(json!({"base": base(), "parameter": "contact.gamma",
                                 "values": [0.5, 1.5, 1.0]}))
        .unwrap();
        let points = sweep.points();
        assert!(points[0].request.is_ok() && points[2].request.is_ok());
        let errors = points[1].request.as_ref().unwrap_err();
        assert_eq!(fields(errors), ["contact.gamma"]);
    }

    #[test]
    fn a_missing_parent_object_is_created() {
        let sweep = parse(json!({"base": base(), "parameter": "output.t_end",
                                 "values": [1e-6]}))
        .unwrap();
        let request = sweep.points()[0].request.as_ref().unwrap();
        assert_eq!(
            request.output(),
            &crate::domain::OutputSpec::Grid {
                samples: 256,
                t_end: Some(1e-6)
            }
        );
    }

    #[test]
    fn base_faults_shared_by_every_point_fail_the_request() {
        let mut bad = base();
        bad["head"]["thickness"] = json!(0.09);
        bad["contact"]["colour"] = json!("red");
        let errors = parse(json!({"base": bad, "parameter": "contact.gamma",
                                  "values": [0.5, 1.5]}))
        .unwrap_err();
        assert_eq!(
            fields(&errors),
            ["base.head.thickness", "base.contact.colour"]
        );
        // The base's own value of the swept field does not matter, nor does its absence.
        let mut without = base();
        without["contact"].as_object_mut().unwrap().remove("gamma");
        assert!(parse(json!({"base": without, "parameter": "contact.gamma",
                             "values": [0.5]}))
        .is_ok());
    }

    #[test]
    fn sweep_rules_name_their_fields() {
        let cases = [
            (
                json!({"base": base(), "parameter": "contact.colour", "values": [1]}),
                vec!["parameter"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma"}),
                vec!["values"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma", "values": [1],
                    "range": {"min": 0.1, "max": 1, "points": 3}}),
                vec!["range"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma", "values": [0.5, "x"]}),
                vec!["values[1]"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma", "values": []}),
                vec!["values"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma",
                    "range": {"min": 0.1, "max": 1, "points": 101}}),
                vec!["range.points"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma",
                    "range": {"min": 0.1, "max": 1, "points": 2.5}}),
                vec!["range.points"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma",
                    "range": {"min": 0, "max": 1, "points": 3, "scale": "log"}}),
                vec!["range.min"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma",
                    "range": {"min": 1, "max": 0.5, "points": 3, "scale": "cubic"}}),
                vec!["range.scale", "range.max"],
            ),
            (
                json!({"base": base(), "parameter": "contact.gamma",
                    "range": {"min": 0.1, "max": 1, "points": 3, "step": 2}}),
                vec!["range.step"],
            ),
            (
                json!({"base": 3, "parameter": "contact.gamma", "values": [1], "history": "yes",
                    "extra": 1}),
                vec!["extra", "base", "history"],
            ),
        ];
        for (body, want) in cases {
            let errors = parse(body.clone()).unwrap_err();
            let mut got = fields(&errors);
            got.sort_unstable();
            let mut want = want;
            want.sort_unstable();
            assert_eq!(got, want, "{body}: {errors:?}");
        }
    }
}
