//! `POST /root-locus`: the poles of F_bar as tau_eps varies (a physical scenario) or as zeta
//! varies (the paper's dimensionless equal-body form (103)), joined into branches, with the
//! aperiodic intervals; see [`crate::solver::locus`] for the mathematics.

use super::problem::Problem;
use super::roots::Frequency;
use super::routes::{encoded_on_solver_pool, json_body};
use super::AppState;
use super::{negotiate, represent};
use crate::model::{FieldError, ImpactRequest, Limits};
use crate::solver::locus::{self, Dimensionless, Locus, Physical};
use axum::extract::{Request, State};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;

/// A validated locus request.
#[derive(Debug, Clone)]
pub enum LocusRequest {
    /// A scenario with tau_eps from `min` to `max` (s).
    Physical {
        scenario: crate::model::Scenario,
        min: f64,
        max: f64,
        points: usize,
    },
    /// Form (103) with zeta from `min` to `max`.
    Dimensionless {
        form: Dimensionless,
        min: f64,
        max: f64,
        points: usize,
    },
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

/// Reads `{min, max, points}` at `path`, pushing field errors.
fn range(
    value: Option<&Value>,
    path: &str,
    max_points: usize,
    errors: &mut Vec<FieldError>,
) -> Option<(f64, f64, usize)> {
    let Some(object) = value.and_then(Value::as_object) else {
        errors.push(FieldError::new(
            path,
            "required: an object {\"min\", \"max\", \"points\"}",
        ));
        return None;
    };
    for key in object.keys() {
        if !["min", "max", "points"].contains(&key.as_str()) {
            errors.push(FieldError::new(
                format!("{path}.{}", crate::model::shown::text(key)),
                "unknown field",
            ));
        }
    }
    let number = |key: &str, errors: &mut Vec<FieldError>| {
        let v = object.get(key).and_then(Value::as_f64);
        match v {
            Some(v) if v.is_finite() && v > 0.0 => Some(v),
            _ => {
                errors.push(FieldError::new(
                    format!("{path}.{key}"),
                    "required: a finite number > 0",
                ));
                None
            }
        }
    };
    let min = number("min", errors);
    let max = number("max", errors);
    let points = match object.get("points").and_then(Value::as_u64) {
        Some(n) if n >= 2 && n as usize <= max_points => Some(n as usize),
        _ => {
            errors.push(FieldError::new(
                format!("{path}.points"),
                format!("required: an integer from 2 to {max_points} (limits.max_sweep_points)"),
            ));
            None
        }
    };
    if let (Some(a), Some(b)) = (min, max) {
        if b <= a {
            errors.push(FieldError::new(
                format!("{path}.max"),
                "must be greater than min",
            ));
            return None;
        }
    }
    Some((min?, max?, points?))
}

/// Validates a POST /root-locus body, reporting every violated rule.
///
/// # Errors
/// A 400 problem for malformed JSON, a 422 problem listing every violation.
pub fn parse(body: &[u8], limits: &Limits, max_points: usize) -> Result<LocusRequest, Problem> {
    let (value, mut errors) = crate::model::json::parse(body).map_err(Problem::malformed_json)?;
    let Some(object) = value.as_object() else {
        errors.push(FieldError::new(
            "request body",
            "must be an object with either scenario and tau_eps, or dimensionless and zeta",
        ));
        return Err(Problem::invalid(errors));
    };
    for key in object.keys() {
        if !["scenario", "tau_eps", "dimensionless", "zeta"].contains(&key.as_str()) {
            errors.push(FieldError::new(
                crate::model::shown::text(key),
                "unknown field",
            ));
        }
    }
    let physical = object.contains_key("scenario");
    let dimensionless = object.contains_key("dimensionless");
    if physical == dimensionless {
        errors.push(FieldError::new(
            "request body",
            "give exactly one of scenario (with tau_eps) or dimensionless (with zeta)",
        ));
        return Err(Problem::invalid(errors));
    }
    if physical {
        let sweep = range(object.get("tau_eps"), "tau_eps", max_points, &mut errors);
        let mut scenario = object["scenario"].clone();
        if let Some(fields) = scenario.as_object() {
            for field in ["output", "head_mass"] {
                if fields.contains_key(field) {
                    errors.push(FieldError::new(
                        format!("scenario.{field}"),
                        "not used by POST /root-locus (the poles depend on the scenario only)",
                    ));
                }
            }
        }
        // The swept tau_eps replaces the scenario's; it may be left out there.
        if let (Some(contact), Some((min, _, _))) = (
            scenario.get_mut("contact").and_then(Value::as_object_mut),
            sweep,
        ) {
            contact.entry("tau_eps").or_insert(serde_json::json!(min));
        }
        let parsed = ImpactRequest::from_json_value(&scenario, limits);
        match parsed {
            Err(more) => errors.extend(
                more.into_iter()
                    .map(|e| FieldError::new(format!("scenario.{}", e.field), e.message)),
            ),
            Ok(request) if errors.is_empty() => {
                let (min, max, points) = sweep.expect("no errors");
                return Ok(LocusRequest::Physical {
                    scenario: *request.scenario(),
                    min,
                    max,
                    points,
                });
            }
            Ok(_) => {}
        }
        return Err(Problem::invalid(errors));
    }
    let sweep = range(object.get("zeta"), "zeta", max_points, &mut errors);
    let form = object["dimensionless"].as_object();
    let Some(form) = form else {
        errors.push(FieldError::new(
            "dimensionless",
            "required: an object {\"b_star\", \"xi\", \"gamma\"}",
        ));
        return Err(Problem::invalid(errors));
    };
    for key in form.keys() {
        if !["b_star", "xi", "gamma"].contains(&key.as_str()) {
            errors.push(FieldError::new(
                format!("dimensionless.{}", crate::model::shown::text(key)),
                "unknown field",
            ));
        }
    }
    let mut field =
        |key: &str, ok: fn(f64) -> bool, rule: &str| match form.get(key).and_then(Value::as_f64) {
            Some(v) if v.is_finite() && ok(v) => Some(v),
            _ => {
                errors.push(FieldError::new(format!("dimensionless.{key}"), rule));
                None
            }
        };
    let b_star = field("b_star", |v| v > 0.0, "required: a finite number > 0");
    let xi = field("xi", |v| v > 0.0 && v <= 1.0, "required: 0 < xi <= 1");
    let gamma = field("gamma", |v| v > 0.0 && v <= 1.0, "required: 0 < gamma <= 1");
    match (b_star, xi, gamma, sweep) {
        (Some(b_star), Some(xi), Some(gamma), Some((min, max, points))) if errors.is_empty() => {
            Ok(LocusRequest::Dimensionless {
                form: Dimensionless { b_star, xi, gamma },
                min,
                max,
                points,
            })
        }
        _ => Err(Problem::invalid(errors)),
    }
}

/// The locus of a validated request.
///
/// # Errors
/// [`crate::SolveError`] when the poles cannot be counted and located at some value.
pub fn root_locus(request: &LocusRequest) -> Result<LocusResponse, crate::SolveError> {
    let (parameter, pole_unit, result): (_, _, Locus) = match request {
        LocusRequest::Physical {
            scenario,
            min,
            max,
            points,
        } => (
            "tau_eps",
            "1/s",
            locus::locus(&Physical::new(scenario), *min, *max, *points)?,
        ),
        LocusRequest::Dimensionless {
            form,
            min,
            max,
            points,
        } => ("zeta", "1", locus::locus(form, *min, *max, *points)?),
    };
    let frequency = |p: &num_complex::Complex64| Frequency { re: p.re, im: p.im };
    Ok(LocusResponse {
        parameter,
        pole_unit,
        branches: result
            .branches
            .iter()
            .map(|b| {
                b.points
                    .iter()
                    .map(|(k, p)| BranchPoint {
                        value: result.steps[*k].value,
                        re: p.re,
                        im: p.im,
                    })
                    .collect()
            })
            .collect(),
        aperiodic_intervals: result
            .aperiodic
            .iter()
            .map(|&(from, to)| AperiodicInterval { from, to })
            .collect(),
        steps: result
            .steps
            .iter()
            .map(|s| LocusStep {
                value: s.value,
                poles: s.poles.iter().map(frequency).collect(),
            })
            .collect(),
    })
}

/// The poles of F_bar along a sweep of tau_eps or zeta.
#[utoipa::path(
    post,
    path = "/root-locus",
    tag = "impact",
    operation_id = "root_locus",
    request_body(
        content = super::schema::LocusRequestSchema,
        content_type = "application/json",
        description = "Either a scenario (head, impactor, contact; its tau_eps may be left out) with a tau_eps range (s), or the dimensionless equal-body form (b_star, xi, gamma) with a zeta range; both log-spaced."
    ),
    responses(
        (status = 200, description = "As chosen by `Accept` (`application/json` when absent, `*/*` or tied). `application/json`: the poles at each value, their branches and the aperiodic intervals. `image/svg+xml`: the poles in the complex plane (the paper's Figs. 5-6 style), one line per branch, its start and end marked, poles at values inside an aperiodic interval marked and every interval named in the legend.",
            content(
                (LocusResponse = "application/json"),
                (String = "image/svg+xml", example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>"))
            ),
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 400, description = "The body is not valid JSON (`malformed-json`), or could not be read (`unreadable-body`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 405, description = "Only POST is allowed on this path (`method-not-allowed`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "`Accept` allows none of the media types of the 200 answer (`not-acceptable`); the detail lists them.",
            body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "The request did not complete within server.request_timeout_ms (`timeout`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body is larger than server.body_limit_bytes (`payload-too-large`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is missing or not JSON (`unsupported-media-type`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A rule is violated (`invalid-request`, every field listed), or the poles cannot be located at some value (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "An internal error (`internal`); details are logged, not returned.",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn handler(State(state): State<AppState>, request: Request) -> Response {
    let response = match negotiate::choose(request.headers(), negotiate::PLOTTED) {
        Ok(media) => match answer(&state, request, media).await {
            Ok(body) => represent::answer_in(media, body),
            Err(problem) => problem.into_response(),
        },
        Err(problem) => problem.into_response(),
    };
    negotiate::vary_on_accept(response)
}

/// Parses the body, then does the work (and draws the plot if asked for `image/svg+xml`) on
/// the blocking pool under the solver concurrency limit.
async fn answer(state: &AppState, request: Request, media: &'static str) -> Result<Bytes, Problem> {
    let bytes = json_body(state, request).await?;
    let request = parse(&bytes, &state.inner.limits, state.inner.max_sweep_points)?;
    encoded_on_solver_pool(state, "root-locus", move || {
        let locus = root_locus(&request).map_err(Problem::from)?;
        if media == negotiate::SVG {
            return represent::locus_svg(&locus);
        }
        serde_json::to_vec(&locus).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, "cannot serialize the locus");
            Problem::internal()
        })
    })
    .await
}
