//! Answers as HTTP responses: the body in its negotiated media type, or its problem.

use super::negotiate::{CSV, CSV_CONTENT_TYPE, JSON, SVG};
use crate::contract::Problem;
use crate::engine::Encoding;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;

/// A 200 answer with `body` in `media` (one of [`super::negotiate`]'s types).
pub fn answer_in(media: &'static str, body: Bytes) -> Response {
    let content_type = match media {
        JSON => JSON,
        CSV => CSV_CONTENT_TYPE,
        _ => SVG,
    };
    (
        [(header::CONTENT_TYPE, HeaderValue::from_static(content_type))],
        body,
    )
        .into_response()
}

/// The 200 answer of `result` in `media`, or its problem.
pub fn answer_or_problem(media: &'static str, result: Result<Bytes, Problem>) -> Response {
    match result {
        Ok(body) => answer_in(media, body),
        Err(problem) => problem.into_response(),
    }
}

/// The engine's encoding of `media` (one of [`super::negotiate`]'s types).
pub fn encoding_of(media: &'static str) -> Encoding {
    match media {
        JSON => Encoding::Json,
        CSV => Encoding::Csv,
        _ => Encoding::Svg,
    }
}
