//! Answers as HTTP responses: the body in its negotiated media type, or its problem.

use super::negotiate::{CSV, CSV_CONTENT_TYPE, JSON, SVG};
use crate::contract::Problem;
use crate::engine::budget::{HeldAnswer, Reservation};
use crate::engine::Encoding;
use axum::body::Body;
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

/// [`answer_in`] of an answer that holds bytes of the answer memory budget until it has been
/// written to the client (or the connection is gone).
pub fn answer_held(media: &'static str, answer: HeldAnswer) -> Response {
    let mut response = answer_in(media, Bytes::new());
    *response.body_mut() = Body::new(HeldBody {
        body: answer.body,
        _held: answer.held,
    });
    response
}

/// Most bytes of one frame of a [`HeldBody`].
const HELD_FRAME_BYTES: usize = 256 * 1024;

/// A body that keeps its reservation until its last frame has been taken. It is given in
/// frames of [`HELD_FRAME_BYTES`]: hyper takes the next frame only once its write buffer has
/// room, so the reservation lasts while the answer waits for the client (one frame of
/// 23 MB would be taken, and the body dropped, at once).
struct HeldBody {
    body: Bytes,
    _held: Reservation,
}

impl http_body::Body for HeldBody {
    type Data = Bytes;
    type Error = std::convert::Infallible;

    fn poll_frame(
        mut self: std::pin::Pin<&mut Self>,
        _: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Option<Result<http_body::Frame<Bytes>, Self::Error>>> {
        if self.body.is_empty() {
            return std::task::Poll::Ready(None);
        }
        let take = self.body.len().min(HELD_FRAME_BYTES);
        let frame = self.body.split_to(take);
        std::task::Poll::Ready(Some(Ok(http_body::Frame::data(frame))))
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_empty()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        http_body::SizeHint::with_exact(self.body.len() as u64)
    }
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
