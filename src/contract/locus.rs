//! The `POST /root-locus` request and answer: the poles of F_bar as tau_eps varies (a physical
//! scenario) or as zeta varies (the paper's dimensionless equal-body form (103)); see
//! [`crate::solver::locus`] for the mathematics.

use super::check::Validator;
use super::impact::{typed, ScenarioRequest};
use super::request::Request;
use super::roots::Frequency;
use crate::domain::{FieldError, Scenario};
use crate::solver::locus::Dimensionless;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

/// A POST /root-locus request: either `scenario` with a `tau_eps` range, or `dimensionless`
/// with a `zeta` range. Both ranges are log-spaced, ends included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(example = json!({
    "dimensionless": {"b_star": 0.894427190999916, "xi": 0.1, "gamma": 1.0},
    "zeta": {"min": 0.01, "max": 100.0, "points": 41}
}))]
pub enum LocusRequest {
    /// A physical scenario over a range of tau_eps.
    Physical(LocusOverTau),
    /// The dimensionless form over a range of zeta.
    Dimensionless(LocusOverZeta),
}

/// The poles of a physical scenario as tau_eps varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "LocusOverTau")]
pub struct LocusOverTau {
    /// A scenario as in POST /roots (head, impactor, contact); `contact.tau_eps` may be left
    /// out (the swept value replaces it).
    pub scenario: ScenarioRequest,
    /// The tau_eps range, in seconds (s).
    pub tau_eps: LocusRange,
}

/// The poles of the equal-body form (103) as zeta varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "LocusOverZeta")]
pub struct LocusOverZeta {
    /// The equal-body form (103).
    pub dimensionless: DimensionlessForm,
    /// The zeta = (tau_eps Omega_inf)^(-gamma) range, dimensionless (1).
    pub zeta: LocusRange,
}

/// A log-spaced range of the swept parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LocusRange {
    /// First value (s for tau_eps, 1 for zeta). Range: finite, > 0.
    #[schema(exclusive_minimum = 0.0, example = 0.01)]
    pub min: f64,
    /// Last value (s for tau_eps, 1 for zeta). Range: finite, > min.
    #[schema(exclusive_minimum = 0.0, example = 100.0)]
    pub max: f64,
    /// Number of values, both ends included, a count (1). Range: 2 to
    /// limits.max_sweep_points.
    #[serde(deserialize_with = "super::impact::count")]
    #[schema(minimum = 2, example = 41)]
    pub points: u64,
}

/// The dimensionless equal-body form (103) of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DimensionlessForm {
    /// B* = B / Omega_inf, dimensionless (1). Range: finite, > 0.
    #[schema(exclusive_minimum = 0.0, example = 0.894427190999916)]
    pub b_star: f64,
    /// xi = E0 / E_inf = Omega_0^2 / Omega_inf^2, dimensionless (1). Range: 0 < xi <= 1.
    #[schema(exclusive_minimum = 0.0, maximum = 1.0, example = 0.1)]
    pub xi: f64,
    /// Fractional order gamma, dimensionless (1). Range: 0 < gamma <= 1.
    #[schema(exclusive_minimum = 0.0, maximum = 1.0, example = 1.0)]
    pub gamma: f64,
}

/// A validated locus request.
#[derive(Debug, Clone)]
pub enum LocusCase {
    /// A scenario with tau_eps from `min` to `max` (s).
    Physical {
        /// The scenario (its own tau_eps is replaced along the sweep).
        scenario: Scenario,
        /// First tau_eps (s).
        min: f64,
        /// Last tau_eps (s).
        max: f64,
        /// Number of values.
        points: usize,
    },
    /// Form (103) with zeta from `min` to `max`.
    Dimensionless {
        /// The form.
        form: Dimensionless,
        /// First zeta.
        min: f64,
        /// Last zeta.
        max: f64,
        /// Number of values.
        points: usize,
    },
}

impl Request for LocusRequest {
    type Case = LocusCase;

    /// Validates a POST /root-locus value, reporting every violated rule.
    fn from_value(mut value: Value, validator: &Validator) -> Result<LocusCase, Vec<FieldError>> {
        let mut errors = Vec::new();
        // The swept tau_eps replaces the scenario's; it may be left out there.
        let min = value.pointer("/tau_eps/min").cloned();
        if let (Some(contact), Some(min)) = (
            value
                .pointer_mut("/scenario/contact")
                .and_then(Value::as_object_mut),
            min,
        ) {
            contact.entry("tau_eps").or_insert(min);
        }
        errors.extend(validator.check("LocusRequest", &value, ""));
        for name in ["tau_eps", "zeta"] {
            if let (Some(a), Some(b)) = (
                value
                    .pointer(&format!("/{name}/min"))
                    .and_then(Value::as_f64),
                value
                    .pointer(&format!("/{name}/max"))
                    .and_then(Value::as_f64),
            ) {
                if b <= a
                    && !errors.iter().any(|e| {
                        e.field == format!("{name}.min") || e.field == format!("{name}.max")
                    })
                {
                    errors.push(FieldError::new(
                        format!("{name}.max"),
                        "must be greater than min",
                    ));
                }
            }
        }
        let scenario = match value.get("scenario") {
            Some(scenario) if errors.iter().all(|e| !e.field.starts_with("scenario")) => {
                match ScenarioRequest::validate(scenario, "scenario", validator) {
                    Ok(scenario) => Some(scenario),
                    Err(more) => {
                        errors.extend(more);
                        None
                    }
                }
            }
            _ => None,
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        let request: LocusRequest = typed(&value, "").map_err(|e| vec![e])?;
        Ok(match (request, scenario) {
            (LocusRequest::Physical(p), Some(scenario)) => LocusCase::Physical {
                scenario,
                min: p.tau_eps.min,
                max: p.tau_eps.max,
                points: p.tau_eps.points as usize,
            },
            (LocusRequest::Dimensionless(d), _) => LocusCase::Dimensionless {
                form: Dimensionless {
                    b_star: d.dimensionless.b_star,
                    xi: d.dimensionless.xi,
                    gamma: d.dimensionless.gamma,
                },
                min: d.zeta.min,
                max: d.zeta.max,
                points: d.zeta.points as usize,
            },
            (LocusRequest::Physical(_), None) => {
                return Err(vec![FieldError::new("scenario", "is required")])
            }
        })
    }
}

/// One sample of the locus.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LocusStep {
    /// The swept parameter: tau_eps (s) or zeta (1).
    #[schema(example = 1e-6)]
    pub value: f64,
    /// The poles on the principal sheet at this value (1/s, or p* = p / Omega_inf).
    pub poles: Vec<Frequency>,
}

/// One point of a branch.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BranchPoint {
    /// The swept parameter: tau_eps (s) or zeta (1).
    #[schema(example = 1e-6)]
    pub value: f64,
    /// Real part (1/s, or dimensionless).
    #[schema(example = -124564.02)]
    pub re: f64,
    /// Imaginary part (1/s, or dimensionless).
    #[schema(example = 1335465.83)]
    pub im: f64,
}

/// An interval of the swept parameter over which no pole oscillates (aperiodic motion).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AperiodicInterval {
    /// Start (s for tau_eps, 1 for zeta); the sweep's own end if the interval reaches it.
    #[schema(example = 0.12)]
    pub from: f64,
    /// End (same unit).
    #[schema(example = 3.4)]
    pub to: f64,
}

/// The answer of `POST /root-locus`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LocusResponse {
    /// `tau_eps` (s) or `zeta` (dimensionless).
    #[schema(example = "zeta")]
    pub parameter: &'static str,
    /// Unit of the poles: `1/s`, or `1` (p* = p / Omega_inf) for the dimensionless form.
    #[schema(example = "1")]
    pub pole_unit: &'static str,
    /// The poles at each of the log-spaced values.
    pub steps: Vec<LocusStep>,
    /// The poles joined into continuous branches (each pole matched to the nearest pole of the
    /// previous step); a branch starts or ends where the number of poles changes.
    pub branches: Vec<Vec<BranchPoint>>,
    /// Where no pole oscillates, ends located by bisection (to rounding), including intervals
    /// narrower than the grid step for gamma = 1; see the module docs for gamma < 1.
    pub aperiodic_intervals: Vec<AperiodicInterval>,
}
