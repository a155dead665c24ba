//! `POST /roots`: the zeros of f_hat on the principal sheet, the residues of F_bar at its
//! poles, how they were counted, and the limits of the zeros as tau_eps -> 0 and -> infinity.
//!
//! ```text
//! f_hat(p) = p (p + B1)(p + B2)(1 + (p tau_eps)^g) + (1 + (p tau_sig)^g)(W0_2 (p + B1) + W0_1 (p + B2))   (37)
//! F(t) = sum over poles of residue e^{p t}  +  cut integral                                         (MODEL.md)
//! tau_eps -> 0:        P(p) + L(p) = 0          (equal bodies: p*^2 + B* p* + xi = 0, (104))
//! tau_eps -> infinity: xi P(p) + L(p) = 0       (equal bodies: p*^2 + B* p* + 1 = 0, (105))
//! ```
//!
//! with P(p) = p (p + B1)(p + B2) and L(p) = W0_2 (p + B1) + W0_1 (p + B2) (the equal-body
//! forms divided by p + B), in units of 1/s; p* = p / Omega_inf.

use super::problem::Problem;
use super::routes::{json_answer, json_body, on_solver_pool};
use super::AppState;
use crate::model::{FieldError, ImpactRequest, Limits};
use crate::solver::{CountMethod, Solution, ZeroKind};
use axum::extract::{Request, State};
use axum::response::Response;
use bytes::Bytes;
use serde::Serialize;
use utoipa::ToSchema;

/// A complex number in 1/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct Frequency {
    /// Real part (1/s): the decay rate, negative for a stable pole.
    #[schema(example = -124564.02099337877)]
    pub re: f64,
    /// Imaginary part (1/s): the angular frequency.
    #[schema(example = 1335465.8309173551)]
    pub im: f64,
}

/// A residue of F_bar in N: F(t) contains residue * e^{p t}.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct Residue {
    /// Real part (N).
    #[schema(example = 86.33021780905038)]
    pub re: f64,
    /// Imaginary part (N).
    #[schema(example = -6133.2752081792)]
    pub im: f64,
}

/// One zero of f_hat on the principal sheet.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RootResponse {
    /// Real part (1/s).
    #[schema(example = -124564.02099337877)]
    pub re: f64,
    /// Imaginary part (1/s).
    #[schema(example = 1335465.8309173551)]
    pub im: f64,
    /// `pole`: a pole of F_bar, with its residue; `removable`: also a zero of the numerator
    /// (p = -B of equal bodies, on the cut; p = -1/tau_eps of the gamma = 1 spring), no residue.
    #[schema(example = "pole")]
    pub kind: &'static str,
    /// Residue of F_bar at the pole (N); null for a removable zero.
    pub residue: Option<Residue>,
}

/// How the zeros were counted.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct CountResponse {
    /// `argument_principle` (gamma < 1: the winding of f_hat along the boundary of the
    /// principal sheet |arg p| < pi, cut out at small and large |p|) or `polynomial_degree`
    /// (gamma = 1 or E0 = E_inf: f_hat reduces to a polynomial, no cut).
    #[schema(example = "argument_principle")]
    pub method: &'static str,
    /// Zeros counted by that method (both half-planes; removable factors divided out first).
    #[schema(example = 2)]
    pub counted: usize,
    /// Zeros within rounding of the cut that the contour stepped around instead (each is still
    /// located and, if on the principal sheet, listed as a pole).
    #[schema(example = 0)]
    pub stepped_around: usize,
    /// Poles listed in `zeros`.
    #[schema(example = 2)]
    pub poles: usize,
}

/// Zeros of the polynomials f_hat tends to at the extremes of tau_eps (1/s).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LimitZeros {
    /// tau_eps -> 0: zeros of P + L (equal bodies: the paper's (104)).
    pub tau_eps_to_zero: Vec<Frequency>,
    /// tau_eps -> infinity: zeros of xi P + L, xi = E0 / E_inf (equal bodies: (105)).
    pub tau_eps_to_infinity: Vec<Frequency>,
}

/// The answer of `POST /roots`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RootsResponse {
    /// Every zero of f_hat on the principal sheet: poles first (by decreasing real part, then
    /// imaginary part), then removable zeros.
    pub zeros: Vec<RootResponse>,
    /// How they were counted.
    pub count: CountResponse,
    /// Their limits as tau_eps -> 0 and -> infinity.
    pub limits: LimitZeros,
}

/// Validates a POST /roots body: the scenario of POST /impact, without `output` or
/// `head_mass` (they mean nothing here and are reported rather than ignored).
///
/// # Errors
/// A 400 problem for malformed JSON, a 422 problem listing every violated rule.
pub fn parse(body: &[u8], limits: &Limits) -> Result<ImpactRequest, Problem> {
    let (value, mut errors) = crate::model::json::parse(body).map_err(Problem::malformed_json)?;
    if let Some(object) = value.as_object() {
        for field in ["output", "head_mass"] {
            if object.contains_key(field) {
                errors.push(FieldError::new(
                    field,
                    "not used by POST /roots (the zeros depend on the scenario only)",
                ));
            }
        }
    }
    match ImpactRequest::from_json_value(&value, limits) {
        Ok(request) if errors.is_empty() => Ok(request),
        Ok(_) => Err(Problem::invalid(errors)),
        Err(more) => {
            errors.extend(more);
            Err(Problem::invalid(errors))
        }
    }
}

/// The roots of a validated scenario.
///
/// # Errors
/// [`crate::SolveError`] when the zeros cannot be counted and located.
pub fn roots(request: &ImpactRequest) -> Result<RootsResponse, crate::SolveError> {
    let solution = Solution::new(request.scenario())?;
    let census = solution.census();
    let zeros: Vec<RootResponse> = solution
        .zeros()
        .into_iter()
        .map(|z| RootResponse {
            re: z.p.re,
            im: z.p.im,
            kind: match z.kind {
                ZeroKind::Pole => "pole",
                ZeroKind::Removable => "removable",
            },
            residue: z.residue.map(|r| Residue { re: r.re, im: r.im }),
        })
        .collect();
    let (to_zero, to_infinity) = solution.limiting_zeros()?;
    let frequencies = |v: Vec<num_complex::Complex64>| {
        v.into_iter()
            .map(|p| Frequency { re: p.re, im: p.im })
            .collect()
    };
    Ok(RootsResponse {
        count: CountResponse {
            method: match census.method {
                CountMethod::ArgumentPrinciple => "argument_principle",
                CountMethod::PolynomialDegree => "polynomial_degree",
            },
            counted: census.counted,
            stepped_around: census.stepped_around,
            poles: zeros.iter().filter(|z| z.kind == "pole").count(),
        },
        zeros,
        limits: LimitZeros {
            tau_eps_to_zero: frequencies(to_zero),
            tau_eps_to_infinity: frequencies(to_infinity),
        },
    })
}

/// The zeros of f_hat for a scenario.
#[utoipa::path(
    post,
    path = "/roots",
    tag = "impact",
    operation_id = "roots",
    request_body(
        content = super::schema::RootsRequest,
        content_type = "application/json",
        description = "The scenario of POST /impact (head, impactor, contact; SI units), without output or head_mass."
    ),
    responses(
        (status = 200, description = "The zeros of f_hat on the principal sheet, their residues, their count and their limits.",
            body = RootsResponse, content_type = "application/json",
            headers(("x-request-id" = String, description = "The request's id (the client's, or a new UUID)."))),
        (status = 400, description = "The body is not valid JSON (`malformed-json`), or could not be read (`unreadable-body`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 405, description = "Only POST is allowed on this path (`method-not-allowed`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "The request did not complete within server.request_timeout_ms (`timeout`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body is larger than server.body_limit_bytes (`payload-too-large`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is missing or not JSON (`unsupported-media-type`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A rule is violated (`invalid-request`, every field listed, `output` and `head_mass` included), or the zeros cannot be counted and located for these parameters (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "An internal error (`internal`); details are logged, not returned.",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn handler(State(state): State<AppState>, request: Request) -> Response {
    json_answer(answer(&state, request).await)
}

/// Parses the body, then does the work on the blocking pool under the solver concurrency
/// limit.
async fn answer(state: &AppState, request: Request) -> Result<Bytes, Problem> {
    let bytes = json_body(state, request).await?;
    let request = parse(&bytes, &state.inner.limits)?;
    on_solver_pool(state, "roots", move || {
        roots(&request).map_err(Problem::from)
    })
    .await
}
