//! `POST /impact/sweep` requests: a base `/impact` request, the JSON path of one numeric field
//! of it, and the values that field takes (a list, or a linear or logarithmic range).
//!
//! Every point is the base with the value written into it, validated as an ordinary
//! `/impact` request ([`ImpactRequest::from_json_value`]), so a point is exactly the request a
//! client would have sent to `POST /impact` (and shares its cache entry). A value the contract
//! rejects (`contact.gamma = 1.5`) fails only its own point. An error that every point shares
//! word for word on another field than the swept one is the base's fault and fails the whole
//! request, named `base.<field>`.

use super::parse::{kind, Fields};
use super::shown::{self, Num};
use super::{FieldError, ImpactRequest, Limits, RequestError};
use serde_json::{Map, Value};

/// The fields a sweep may vary: every number of an `/impact` request.
pub const SWEEPABLE_FIELDS: [&str; 20] = [
    "head.radius",
    "head.thickness",
    "head.density",
    "head.youngs_modulus",
    "head.poisson_ratio",
    "head.velocity",
    "impactor.radius",
    "impactor.thickness",
    "impactor.density",
    "impactor.youngs_modulus",
    "impactor.poisson_ratio",
    "impactor.velocity",
    "contact.radius",
    "contact.e0",
    "contact.e_inf",
    "contact.gamma",
    "contact.tau_eps",
    "head_mass",
    "output.samples",
    "output.t_end",
];

/// How the points of a `range` are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// A validated sweep: the swept field, its values and, per value, the `/impact` request of
/// that point or every rule it breaks.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    parameter: &'static str,
    history: bool,
    points: Vec<SweepPoint>,
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// The value of the swept field.
    pub value: f64,
    /// The `/impact` request of this point, or every rule it breaks (field paths relative to
    /// the point's request, as `POST /impact` would name them).
    pub request: Result<ImpactRequest, Vec<FieldError>>,
}

impl SweepRequest {
    /// The swept field's JSON path, e.g. `contact.gamma`.
    pub fn parameter(&self) -> &'static str {
        self.parameter
    }
    /// Whether each point's answer includes the force history.
    pub fn history(&self) -> bool {
        self.history
    }
    /// The points, in the order of `values` (or from `range.min` to `range.max`).
    pub fn points(&self) -> &[SweepPoint] {
        &self.points
    }
    /// Takes the points out.
    pub fn into_points(self) -> Vec<SweepPoint> {
        self.points
    }

    /// Parses and validates a request body; `max_points` bounds the number of points.
    ///
    /// # Errors
    /// [`RequestError::Syntax`] if the bytes are not JSON; [`RequestError::Invalid`] with every
    /// violated rule of the sweep itself (`parameter`, `values[3]`, `range.points`, ...) or of
    /// its base (`base.head.thickness`, ...). Errors of single points are not errors here.
    pub fn from_json_slice(
        body: &[u8],
        limits: &Limits,
        max_points: usize,
    ) -> Result<Self, RequestError> {
        super::parse::validated_json(body, |value| {
            Self::from_json_value(value, limits, max_points)
        })
    }

    /// Validates a parsed JSON value; see [`SweepRequest::from_json_slice`].
    ///
    /// # Errors
    /// Every violated rule of the sweep and of its base, each naming its field.
    pub fn from_json_value(
        value: &Value,
        limits: &Limits,
        max_points: usize,
    ) -> Result<Self, Vec<FieldError>> {
        let mut errors = Vec::new();
        let Some(mut root) = Fields::of(value, "", &mut errors) else {
            return Err(errors);
        };
        let base = root.get("base");
        let parameter = root.get("parameter");
        let values = root.get("values");
        let range = root.get("range");
        let history = root.get("history");
        root.deny_unknown(&mut errors);

        let base = match base {
            None | Some(Value::Null) => {
                errors.push(FieldError::new(
                    "base",
                    "is required (an /impact request, the scenario every point starts from)",
                ));
                None
            }
            Some(Value::Object(map)) => Some(map),
            Some(other) => {
                errors.push(FieldError::new(
                    "base",
                    format!(
                        "must be a JSON object (an /impact request), got {}",
                        kind(other)
                    ),
                ));
                None
            }
        };
        let parameter = match parameter {
            None | Some(Value::Null) => {
                errors.push(FieldError::new(
                    "parameter",
                    format!(
                        "is required (the JSON path of the swept field, one of: {})",
                        SWEEPABLE_FIELDS.join(", ")
                    ),
                ));
                None
            }
            Some(Value::String(path)) => {
                let known = SWEEPABLE_FIELDS.iter().find(|f| **f == path.as_str());
                if known.is_none() {
                    errors.push(FieldError::new(
                        "parameter",
                        format!(
                            "{:?} is not a numeric field of an /impact request; expected one of: {}",
                            shown::text(path),
                            SWEEPABLE_FIELDS.join(", ")
                        ),
                    ));
                }
                known.copied()
            }
            Some(other) => {
                errors.push(FieldError::new(
                    "parameter",
                    format!(
                        "must be a string such as \"contact.gamma\", got {}",
                        kind(other)
                    ),
                ));
                None
            }
        };
        let history = match history {
            None | Some(Value::Null) => Some(false),
            Some(Value::Bool(b)) => Some(*b),
            Some(other) => {
                errors.push(FieldError::new(
                    "history",
                    format!("must be true or false, got {}", kind(other)),
                ));
                None
            }
        };
        let values = sweep_values(values, range, max_points, &mut errors);

        let (Some(base), Some(parameter), Some(history), Some(values)) =
            (base, parameter, history, values)
        else {
            return Err(errors);
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        let points: Vec<SweepPoint> = values
            .into_iter()
            .map(|value| SweepPoint {
                value,
                request: ImpactRequest::from_json_value(
                    &substituted(base, parameter, value),
                    limits,
                ),
            })
            .collect();
        let shared = errors_of_every_point(&points, parameter);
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
        Ok(Self {
            parameter,
            history,
            points,
        })
    }
}

/// The values of `values` or `range`, exactly one of which must be given.
fn sweep_values(
    values: Option<&Value>,
    range: Option<&Value>,
    max_points: usize,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<f64>> {
    let values = values.filter(|v| !v.is_null());
    let range = range.filter(|v| !v.is_null());
    match (values, range) {
        (Some(_), Some(_)) => {
            errors.push(FieldError::new(
                "range",
                "give either values or range, not both",
            ));
            None
        }
        (None, None) => {
            errors.push(FieldError::new(
                "values",
                "give the swept values as values: [...] or as range: {min, max, points, scale}",
            ));
            None
        }
        (Some(values), None) => list_values(values, max_points, errors),
        (None, Some(range)) => range_values(range, max_points, errors),
    }
}

fn list_values(
    values: &Value,
    max_points: usize,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<f64>> {
    let Some(list) = values.as_array() else {
        errors.push(FieldError::new(
            "values",
            format!("must be an array of numbers, got {}", kind(values)),
        ));
        return None;
    };
    if list.is_empty() || list.len() > max_points {
        errors.push(FieldError::new(
            "values",
            format!(
                "must hold 1 to {max_points} numbers (limits.max_sweep_points), got {}",
                list.len()
            ),
        ));
        return None;
    }
    let before = errors.len();
    let mut parsed = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        match v.as_f64() {
            Some(x) => parsed.push(x),
            None if errors.len() - before < 20 => errors.push(FieldError::new(
                format!("values[{i}]"),
                format!("must be a number, got {}", kind(v)),
            )),
            None => {}
        }
    }
    (errors.len() == before).then_some(parsed)
}

fn range_values(
    range: &Value,
    max_points: usize,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<f64>> {
    let mut fields = Fields::of(range, "range", errors)?;
    let min = fields.get("min");
    let max = fields.get("max");
    let points = fields.get("points");
    let scale = fields.get("scale");
    fields.deny_unknown(errors);
    let before = errors.len();
    let mut number = |value: Option<&Value>, name: &str| match value.and_then(Value::as_f64) {
        Some(x) => Some(x),
        None => {
            let got = value.map_or("nothing", kind);
            errors.push(FieldError::new(
                format!("range.{name}"),
                format!("is required, a number in the unit of the swept field; got {got}"),
            ));
            None
        }
    };
    let min = number(min, "min");
    let max = number(max, "max");
    let points = match points.map(|v| (v, v.as_f64())) {
        Some((_, Some(n))) if n.fract() == 0.0 && n >= 2.0 && n <= max_points as f64 => {
            Some(n as usize)
        }
        other => {
            let got = other.map_or_else(|| "nothing".to_owned(), |(v, _)| shown::value(v));
            errors.push(FieldError::new(
                "range.points",
                format!(
                    "must be an integer from 2 to {max_points} (limits.max_sweep_points), got {got}"
                ),
            ));
            None
        }
    };
    let scale = match scale {
        None | Some(Value::Null) => Some(RangeScale::Linear),
        Some(Value::String(s)) if s == "linear" => Some(RangeScale::Linear),
        Some(Value::String(s)) if s == "log" => Some(RangeScale::Log),
        Some(other) => {
            errors.push(FieldError::new(
                "range.scale",
                format!("must be \"linear\" or \"log\", got {}", shown::value(other)),
            ));
            None
        }
    };
    if let (Some(min), Some(max)) = (min, max) {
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
        if scale == Some(RangeScale::Log) && min <= 0.0 {
            errors.push(FieldError::new(
                "range.min",
                format!("must be greater than 0 for a log scale, got {}", Num(min)),
            ));
        }
    }
    if errors.len() != before {
        return None;
    }
    Some(scale?.values(min?, max?, points?))
}

/// The base with `parameter` set to `value`. A parent object that the base lacks is created
/// (`output` for `output.t_end`); one that is not an object is left alone, so that the point's
/// validation reports it.
fn substituted(base: &Map<String, Value>, parameter: &str, value: f64) -> Value {
    let mut point = base.clone();
    let number = Value::from(value);
    match parameter.split_once('.') {
        None => {
            point.insert(parameter.to_owned(), number);
        }
        Some((parent, key)) => {
            let slot = point
                .entry(parent.to_owned())
                .or_insert_with(|| Value::Object(Map::new()));
            if slot.is_null() {
                *slot = Value::Object(Map::new());
            }
            if let Some(object) = slot.as_object_mut() {
                object.insert(key.to_owned(), number);
            }
        }
    }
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

    fn parse(body: Value) -> Result<SweepRequest, Vec<FieldError>> {
        SweepRequest::from_json_value(&body, &Limits::default(), 100)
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
            &crate::model::OutputSpec::Grid {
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
