//! RFC 9457 problem details, the body of every error answer (`application/problem+json`),
//! and of the items of a batch or the points of a sweep that have no answer. Which problem it
//! is, is a [`ProblemKind`]: code compares kinds, never the text of `type`.

use super::request::RequestError;
use crate::domain::FieldError;
use serde::{Serialize, Serializer};
use utoipa::ToSchema;

/// The kinds of problem, each with its `type` URN `urn:head-impact:problem:<slug>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProblemKind {
    /// 400: the body is not JSON.
    MalformedJson,
    /// 400: the body could not be read.
    UnreadableBody,
    /// 415: the body is not declared as JSON.
    UnsupportedMediaType,
    /// 422: the JSON breaks rules of the contract.
    InvalidRequest,
    /// 422: the solver declines these parameters.
    SolverRefused,
    /// 413: the body is over the limit.
    PayloadTooLarge,
    /// 404: no such route.
    NotFound,
    /// 405: not with this method.
    MethodNotAllowed,
    /// 406: no acceptable representation.
    NotAcceptable,
    /// 408: the request took too long.
    Timeout,
    /// 503: too many requests in flight.
    Overloaded,
    /// 500: a bug.
    Internal,
    /// Any other HTTP error (`about:blank`).
    Other,
}

impl ProblemKind {
    /// The `type` member of the problem.
    pub fn uri(self) -> &'static str {
        match self {
            ProblemKind::MalformedJson => "urn:head-impact:problem:malformed-json",
            ProblemKind::UnreadableBody => "urn:head-impact:problem:unreadable-body",
            ProblemKind::UnsupportedMediaType => "urn:head-impact:problem:unsupported-media-type",
            ProblemKind::InvalidRequest => "urn:head-impact:problem:invalid-request",
            ProblemKind::SolverRefused => "urn:head-impact:problem:solver-refused",
            ProblemKind::PayloadTooLarge => "urn:head-impact:problem:payload-too-large",
            ProblemKind::NotFound => "urn:head-impact:problem:not-found",
            ProblemKind::MethodNotAllowed => "urn:head-impact:problem:method-not-allowed",
            ProblemKind::NotAcceptable => "urn:head-impact:problem:not-acceptable",
            ProblemKind::Timeout => "urn:head-impact:problem:timeout",
            ProblemKind::Overloaded => "urn:head-impact:problem:overloaded",
            ProblemKind::Internal => "urn:head-impact:problem:internal",
            ProblemKind::Other => "about:blank",
        }
    }
}

fn kind_uri<S: Serializer>(kind: &ProblemKind, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(kind.uri())
}

/// One violated rule of a request, named by the JSON path of the field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
#[schema(as = FieldError)]
pub struct FieldErrorBody {
    /// JSON path of the offending field, e.g. `head.thickness` or `output.times[3]`.
    #[schema(example = "head.thickness")]
    pub field: String,
    /// What is wrong and what is allowed.
    #[schema(example = "must be smaller than the radius 0.08 m, got 0.09 m")]
    pub message: String,
}

impl From<FieldError> for FieldErrorBody {
    fn from(e: FieldError) -> Self {
        Self {
            field: e.field,
            message: e.message,
        }
    }
}

/// An RFC 9457 problem: what went wrong, for people and for programs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
#[schema(example = json!({
    "type": "urn:head-impact:problem:invalid-request",
    "title": "The request breaks rules of the contract",
    "status": 422,
    "detail": "2 fields are invalid; see errors",
    "errors": [
        {"field": "head.thickness", "message": "must be smaller than the radius 0.08 m, got 0.09 m"},
        {"field": "contact.gamma", "message": "must satisfy 0 < gamma <= 1, got 1.5"}
    ]
}))]
pub struct Problem {
    /// URI identifying the kind of problem; one of `urn:head-impact:problem:` followed by
    /// `malformed-json`, `unreadable-body`, `unsupported-media-type`, `invalid-request`,
    /// `solver-refused`, `not-acceptable`,
    /// `payload-too-large`, `not-found`, `method-not-allowed`, `timeout`, `overloaded`,
    /// `internal`, or `about:blank` for other HTTP errors.
    #[serde(rename = "type", serialize_with = "kind_uri")]
    #[schema(value_type = String, example = "urn:head-impact:problem:invalid-request")]
    pub kind: ProblemKind,
    /// Short summary of the kind of problem; the same for every occurrence of the kind.
    #[schema(example = "The request breaks rules of the contract")]
    pub title: String,
    /// The HTTP status code of the answer.
    #[schema(example = 422, minimum = 400, maximum = 599)]
    pub status: u16,
    /// Explanation of this occurrence.
    #[schema(example = "2 fields are invalid; see errors")]
    pub detail: String,
    /// Every violated rule, each naming its field by JSON path (empty unless the problem is
    /// about fields of the request).
    pub errors: Vec<FieldErrorBody>,
}

impl Problem {
    /// A problem without field errors.
    pub fn new(status: u16, kind: ProblemKind, title: &str, detail: impl Into<String>) -> Self {
        Self {
            kind,
            title: title.to_owned(),
            status,
            detail: detail.into(),
            errors: Vec::new(),
        }
    }

    /// 400: the body is not JSON.
    pub fn malformed_json(detail: impl Into<String>) -> Self {
        Self::new(
            400,
            ProblemKind::MalformedJson,
            "The request body is not valid JSON",
            detail,
        )
    }

    /// 422: the body is JSON but breaks rules; all of them are listed.
    pub fn invalid(errors: Vec<FieldError>) -> Self {
        let detail = match errors.len() {
            1 => "1 field is invalid; see errors".to_owned(),
            n => format!("{n} fields are invalid; see errors"),
        };
        Self {
            errors: errors.into_iter().map(FieldErrorBody::from).collect(),
            ..Self::new(
                422,
                ProblemKind::InvalidRequest,
                "The request breaks rules of the contract",
                detail,
            )
        }
    }

    /// 422: the solver declines to answer for these (valid) parameters.
    pub fn solver_refused(detail: impl Into<String>) -> Self {
        Self::new(
            422,
            ProblemKind::SolverRefused,
            "The solver cannot give a trustworthy answer for these parameters",
            detail,
        )
    }

    /// 415: missing or non-JSON `Content-Type`.
    pub fn unsupported_media_type(got: Option<&str>) -> Self {
        let detail = match got {
            Some(t) => format!("Content-Type must be application/json, got {t:?}"),
            None => "Content-Type must be application/json; the request has none".to_owned(),
        };
        Self::new(
            415,
            ProblemKind::UnsupportedMediaType,
            "The request body must be JSON",
            detail,
        )
    }

    /// 413: body over the configured limit.
    pub fn payload_too_large(limit: usize) -> Self {
        Self::new(
            413,
            ProblemKind::PayloadTooLarge,
            "The request body is too large",
            format!("the body limit is {limit} bytes"),
        )
    }

    /// 400: the body could not be read (client went away mid-body, bad chunking, ...).
    pub fn unreadable_body(detail: impl Into<String>) -> Self {
        Self::new(
            400,
            ProblemKind::UnreadableBody,
            "The request body could not be read",
            detail,
        )
    }

    /// 404: no such route.
    pub fn not_found(path: &str) -> Self {
        Self::new(
            404,
            ProblemKind::NotFound,
            "No such resource",
            format!("there is nothing at {path}; see /openapi.json for the routes"),
        )
    }

    /// 405: the route exists but not with this method.
    pub fn method_not_allowed(allow: Option<&str>) -> Self {
        let detail = match allow {
            Some(a) if !a.is_empty() => format!("allowed methods: {a}"),
            _ => "this path does not accept this method; the Allow header lists those it does"
                .to_owned(),
        };
        Self::new(
            405,
            ProblemKind::MethodNotAllowed,
            "Method not allowed",
            detail,
        )
    }

    /// 408: the request took longer than the configured timeout.
    pub fn timeout(limit_ms: u64) -> Self {
        Self::new(
            408,
            ProblemKind::Timeout,
            "The request took too long",
            format!("the request did not complete within {limit_ms} ms"),
        )
    }

    /// 503: too many requests in flight; `Retry-After` is set.
    pub fn overloaded() -> Self {
        Self::new(
            503,
            ProblemKind::Overloaded,
            "The service is overloaded",
            "too many requests are in flight; retry later",
        )
    }

    /// 500: a bug. The cause is logged, never shown.
    pub fn internal() -> Self {
        Self::new(
            500,
            ProblemKind::Internal,
            "Internal server error",
            "the server failed to answer; the cause is logged",
        )
    }

    /// A problem for any other error status, with the status's reason phrase.
    pub fn for_status(status: u16, reason: &str) -> Self {
        Self::new(status, ProblemKind::Other, reason, reason)
    }

    /// 406: `Accept` allows none of `offered`.
    pub fn not_acceptable(offered: &[&str]) -> Self {
        Self::new(
            406,
            ProblemKind::NotAcceptable,
            "None of the media types this operation answers is acceptable",
            format!(
                "Accept allows none of {}; errors are application/problem+json whatever Accept says",
                offered.join(", ")
            ),
        )
    }

    /// The serialized body.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("a problem serializes")
    }
}

impl From<RequestError> for Problem {
    fn from(e: RequestError) -> Self {
        match e {
            RequestError::Syntax(message) => Problem::malformed_json(message),
            RequestError::Invalid(errors) => Problem::invalid(errors),
        }
    }
}

impl From<crate::solver::SolveError> for Problem {
    fn from(e: crate::solver::SolveError) -> Self {
        Problem::solver_refused(e.to_string())
    }
}
