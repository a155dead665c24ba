//! RFC 9457 problem details, the body of every error answer (`application/problem+json`).

use crate::model::{FieldError, RequestError};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Seconds a client is asked to wait after a 503 (`Retry-After`).
pub const RETRY_AFTER_SECONDS: u64 = 1;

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
    /// `malformed-json`, `unsupported-media-type`, `invalid-request`, `solver-refused`,
    /// `payload-too-large`, `not-found`, `method-not-allowed`, `timeout`, `overloaded`,
    /// `internal`, or `about:blank` for other HTTP errors.
    #[serde(rename = "type")]
    #[schema(example = "urn:head-impact:problem:invalid-request")]
    pub kind: String,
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
    pub errors: Vec<FieldError>,
}

fn urn(slug: &str) -> String {
    format!("urn:head-impact:problem:{slug}")
}

impl Problem {
    /// A problem without field errors.
    pub fn new(status: StatusCode, slug: &str, title: &str, detail: impl Into<String>) -> Self {
        Self {
            kind: urn(slug),
            title: title.to_owned(),
            status: status.as_u16(),
            detail: detail.into(),
            errors: Vec::new(),
        }
    }

    /// 400: the body is not JSON.
    pub fn malformed_json(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-json",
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
            errors,
            ..Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-request",
                "The request breaks rules of the contract",
                detail,
            )
        }
    }

    /// 422: the solver declines to answer for these (valid) parameters.
    pub fn solver_refused(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "solver-refused",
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
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
            "The request body must be JSON",
            detail,
        )
    }

    /// 413: body over the configured limit.
    pub fn payload_too_large(limit: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload-too-large",
            "The request body is too large",
            format!("the body limit is {limit} bytes"),
        )
    }

    /// 400: the body could not be read (client went away mid-body, bad chunking, ...).
    pub fn unreadable_body(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "unreadable-body",
            "The request body could not be read",
            detail,
        )
    }

    /// 404: no such route.
    pub fn not_found(path: &str) -> Self {
        Self::new(
            StatusCode::NOT_FOUND,
            "not-found",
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
            StatusCode::METHOD_NOT_ALLOWED,
            "method-not-allowed",
            "Method not allowed",
            detail,
        )
    }

    /// 408: the request took longer than the configured timeout.
    pub fn timeout(limit_ms: u64) -> Self {
        Self::new(
            StatusCode::REQUEST_TIMEOUT,
            "timeout",
            "The request took too long",
            format!("the request did not complete within {limit_ms} ms"),
        )
    }

    /// 503: too many requests in flight; `Retry-After` is set.
    pub fn overloaded() -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "overloaded",
            "The service is overloaded",
            "too many requests are in flight; retry later",
        )
    }

    /// 500: a bug. The cause is logged, never shown.
    pub fn internal() -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal server error",
            "the server failed to answer; the cause is logged",
        )
    }

    /// A problem for any other error status, with the status's reason phrase.
    pub fn for_status(status: StatusCode) -> Self {
        let title = status.canonical_reason().unwrap_or("Error");
        Self {
            kind: "about:blank".to_owned(),
            ..Self::new(status, "", title, title)
        }
    }

    /// The HTTP status.
    pub fn status_code(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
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

impl From<crate::SolveError> for Problem {
    fn from(e: crate::SolveError) -> Self {
        Problem::solver_refused(e.to_string())
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = self.status_code();
        let mut response = (
            status,
            [(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON))],
            self.to_json(),
        )
            .into_response();
        if status == StatusCode::SERVICE_UNAVAILABLE {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(RETRY_AFTER_SECONDS));
        }
        response
    }
}
