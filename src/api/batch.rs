//! `POST /impact/batch` (a JSON array in, a JSON array out) and `POST /impact/batch/ndjson`
//! (the same body, each item's answer streamed as one line as soon as it is known).
//!
//! Both also take the body as `application/x-ndjson`, one request a line, read and answered as
//! the lines arrive with no limit on their number ([`crate::engine::streamed`]).
//!
//! Each item is validated and solved on its own, in parallel on every free solver permit,
//! through the same cache as `POST /impact` (see [`crate::engine::jobs`]). One item's problem does not
//! fail the others: the status is 200 whenever the body itself is acceptable.

use super::cache_status::with_cache_status;
use super::documented::PostErrors;
use super::extract::JsonBody;
use super::negotiate::{self, JSON, NDJSON};
use super::represent::answer_held;
use super::state::{AppState, InFlight};
use crate::contract::many::{BatchItem, BatchRequest};
#[allow(unused_imports)]
use crate::contract::ImpactRequest;
use crate::contract::Problem;
use crate::engine::batch::{items, lines, whole, Jobs};
use crate::engine::spool;
use crate::engine::streamed::{self, Progress, StreamBounds};
use axum::body::Body;
use axum::extract::{FromRequest, Request, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use futures_util::StreamExt;
use std::convert::Infallible;
use tokio::sync::mpsc;

/// Solves many `/impact` requests at once.
///
/// The answer lists, in the order of the request, every item as `{"index", "result"}`
/// (`result` is byte for byte what `POST /impact` answers for it) or `{"index", "problem"}`
/// (the problem `POST /impact` would answer). `Accept: application/x-ndjson` (preferred over
/// JSON by quality) streams the answer as `POST /impact/batch/ndjson` does.
#[utoipa::path(
    post,
    path = "/impact/batch",
    tag = "impact",
    operation_id = "impact_batch",
    request_body(
        content = BatchRequest,
        content_type = "application/json",
        description = "A JSON array of /impact requests (0 to limits.max_batch items), each exactly a POST /impact body. (A body sent as application/x-ndjson is taken as POST /impact/batch/ndjson takes it, and answered as it answers.)"
    ),
    responses(
        (status = 200, description = "One entry per item, in the order of the request.",
            body = Vec<BatchItem>, content_type = "application/json",
            headers(
                ("Cache-Status" = String, description = "`head-impact; hit; detail=memory` when every item that reached the cache was served from it (`detail=redis` when some came from the Redis shared by the replicas), `head-impact; fwd=miss` otherwise. Per-item hits and misses are counted in head_impact_cache_hits_total / _misses_total."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 422, description = "The body is not a JSON array, holds more than limits.max_batch requests, or its answer would take more than limits.max_answer_bytes (16 KiB + 50 bytes a history sample an item; ask for application/x-ndjson, which has no such bound) (`invalid-request`, field `request body`). Problems of single items are not errors of the batch: they are answered in the item.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn batch(State(state): State<AppState>, request: Request) -> Response {
    if is_ndjson(request.headers()) {
        return streamed_in(&state, request).await;
    }
    // A batch never answers 406: what Accept does not choose is the JSON array.
    let media = negotiate::choose(request.headers(), negotiate::BATCH).unwrap_or(JSON);
    let jobs = match JsonBody::from_request(request, &state).await {
        Ok(JsonBody(bytes)) => items(state.engine(), bytes).await,
        Err(problem) => Err(problem),
    };
    let jobs = match jobs {
        Ok(jobs) => jobs,
        Err(problem) => return problem.into_response(),
    };
    if media == NDJSON {
        return ndjson_lines(&state, jobs);
    }
    match whole(state.engine(), jobs).await {
        Ok((answer, tier)) => with_cache_status(answer_held(JSON, answer), tier),
        Err(problem) => problem.into_response(),
    }
}

/// Solves many `/impact` requests at once, streaming each answer as it is known.
///
/// One JSON object per line (`application/x-ndjson`), in order of completion, every index
/// exactly once; each line is a `BatchItem`.
#[utoipa::path(
    post,
    path = "/impact/batch/ndjson",
    tag = "impact",
    operation_id = "impact_batch_ndjson",
    request_body(
        content(
            (BatchRequest = "application/json"),
            (ImpactRequest = "application/x-ndjson"),
        ),
        description = "A JSON array of /impact requests (0 to limits.max_batch items), each exactly a POST /impact body; or, as application/x-ndjson, one POST /impact body a line, any number of lines (each at most server.body_limit_bytes; blank lines are skipped and take no index), read and answered as they arrive within server.stream_timeout_ms. A streamed-in body is always answered as application/x-ndjson."
    ),
    responses(
        (status = 200, description = "One `BatchItem` per line, in order of completion.",
            body = BatchItem, content_type = "application/x-ndjson"),
        (status = 422, description = "As for POST /impact/batch.",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn batch_ndjson(State(state): State<AppState>, request: Request) -> Response {
    if is_ndjson(request.headers()) {
        return streamed_in(&state, request).await;
    }
    let jobs = match JsonBody::from_request(request, &state).await {
        Ok(JsonBody(bytes)) => items(state.engine(), bytes).await,
        Err(problem) => Err(problem),
    };
    match jobs {
        Ok(jobs) => ndjson_lines(&state, jobs),
        Err(problem) => problem.into_response(),
    }
}

/// `Content-Type: application/x-ndjson` (or `application/jsonl`): the body is one request a line.
fn is_ndjson(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|essence| {
            let essence = essence.trim();
            essence.eq_ignore_ascii_case(NDJSON)
                || essence.eq_ignore_ascii_case("application/jsonl")
        })
}

/// A batch streamed in: its lines are solved as they arrive and answered as a stream, each line
/// at most `server.body_limit_bytes`, the whole within `server.stream_timeout_ms`, ended after
/// `server.stream_idle_timeout_ms` without progress; lines the client does not read yet are
/// spooled (`server.spool_max_bytes`).
async fn streamed_in(state: &AppState, request: Request) -> Response {
    let (answers, lines) = mpsc::channel(streamed::ANSWERS_QUEUED);
    let request_permit = request
        .extensions()
        .get::<InFlight>()
        .and_then(InFlight::take);
    // The first chunk is read before the answer's head is sent: a client that sent
    // `Expect: 100-continue` (curl does for large bodies) is then told to go on at once,
    // instead of seeing the final answer first and waiting a second before sending its body.
    let mut chunks = request.into_body().into_data_stream();
    let first = chunks.next().await;
    let chunks = futures_util::stream::iter(first).chain(chunks);
    let engine = state.engine().clone();
    let bounds = stream_bounds(state);
    let body = spool::frames(
        lines,
        engine.streams(),
        engine.streams().spool_max_bytes,
        bounds.progress.clone(),
    );
    let line_limit = engine.line_limit();
    let stream = streamed::solve_stream(engine, chunks, line_limit, bounds, answers);
    tokio::spawn(async move {
        // The stream counts against server.max_in_flight until its last line, not its head only.
        let _in_flight = request_permit;
        stream.await
    });
    ndjson_answer(body)
}

/// The bounds of a stream of this server: `server.stream_timeout_ms` and
/// `server.stream_idle_timeout_ms`, from now.
fn stream_bounds(state: &AppState) -> StreamBounds {
    StreamBounds {
        timeout: Some(state.stream_timeout()),
        idle: Some(state.engine().streams().idle_timeout),
        progress: Progress::new(),
    }
}

/// The `application/x-ndjson` answer of a batch sent whole: its lines as they are solved, in
/// memory only (the body has been read: nothing waits for the client to read).
fn ndjson_lines(state: &AppState, jobs: Jobs) -> Response {
    let bounds = stream_bounds(state);
    let lines = lines(state.engine(), jobs, &bounds);
    ndjson_answer(spool::frames(
        lines,
        state.engine().streams(),
        0,
        bounds.progress,
    ))
}

/// An `application/x-ndjson` answer of `frames`.
fn ndjson_answer(frames: impl futures_util::Stream<Item = Bytes> + Send + 'static) -> Response {
    (
        [(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON))],
        Body::from_stream(frames.map(Ok::<_, Infallible>)),
    )
        .into_response()
}
