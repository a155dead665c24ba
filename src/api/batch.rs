//! `POST /impact/batch` (a JSON array in, a JSON array out) and `POST /impact/batch/ndjson`
//! (the same body, each item's answer streamed as one line as soon as it is known).
//!
//! Both also take the body as `application/x-ndjson`, one request a line, read and answered as
//! the lines arrive with no limit on their number ([`super::streamed`]).
//!
//! Each item is validated and solved on its own, in parallel on every free solver permit,
//! through the same cache as `POST /impact` (see [`super::jobs`]). One item's problem does not
//! fail the others: the status is 200 whenever the body itself is acceptable.

use super::cache::with_cache_status;
use super::documented::PostErrors;
use super::extract::{parse_off_the_workers, JsonBody};
use super::jobs::{all_hits, solve_in_order, solve_jobs, ItemReport};
use super::negotiate::{self, JSON, NDJSON};
use super::represent::answer_in;
use super::state::{AppState, InFlight};
use super::streamed;
use crate::contract::many::{BatchItem, BatchRequest};
#[allow(unused_imports)]
use crate::contract::ImpactRequest;
use crate::contract::Problem;
use crate::domain::ImpactCase;
use axum::body::Body;
use axum::extract::{FromRequest, Request, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use futures_util::StreamExt;
use std::convert::Infallible;
use tokio::sync::mpsc;

/// Most bytes of ready lines sent in one frame of the stream.
const FRAME_BYTES: usize = 256 * 1024;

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
        (status = 422, description = "The body is not a JSON array, or holds more than limits.max_batch requests (`invalid-request`, field `request body`). Problems of single items are not errors of the batch: they are answered in the item.",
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
    let body = JsonBody::from_request(request, &state).await;
    let jobs = match jobs(&state, body).await {
        Ok(jobs) => jobs,
        Err(problem) => return problem.into_response(),
    };
    if media == NDJSON {
        return stream(&state, jobs);
    }
    let reports = solve_in_order(&state, jobs).await;
    with_cache_status(
        answer_in(JSON, json_array(&reports).into()),
        all_hits(&reports),
    )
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
    let body = JsonBody::from_request(request, &state).await;
    match jobs(&state, body).await {
        Ok(jobs) => stream(&state, jobs),
        Err(problem) => problem.into_response(),
    }
}

async fn jobs(
    state: &AppState,
    body: Result<JsonBody, Problem>,
) -> Result<Vec<Result<ImpactCase, Problem>>, Problem> {
    let JsonBody(bytes) = body?;
    let parser = state.clone();
    parse_off_the_workers(bytes, move |b| {
        crate::service::batch::batch_items(b, &parser.inner.contract)
    })
    .await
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
/// at most `server.body_limit_bytes`, the whole within `server.stream_timeout_ms`.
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
    let (line_limit, timeout) = (state.inner.body_limit, state.inner.stream_timeout);
    let stream = streamed::solve_stream(state.clone(), chunks, line_limit, timeout, answers);
    tokio::spawn(async move {
        // The stream counts against server.max_in_flight until its last line, not its head only.
        let _in_flight = request_permit;
        stream.await
    });
    ndjson_answer(lines)
}

/// The streamed answer of a batch sent whole: each item's line as soon as it is known.
fn stream(state: &AppState, jobs: Vec<Result<ImpactCase, Problem>>) -> Response {
    let (sink, mut reports) = mpsc::unbounded_channel();
    let (lines_in, lines) = mpsc::channel(streamed::ANSWERS_QUEUED);
    let solver_state = state.clone();
    tokio::spawn(async move { solve_jobs(&solver_state, jobs, sink).await });
    tokio::spawn(async move {
        while let Some(report) = reports.recv().await {
            if lines_in.send(report.to_line()).await.is_err() {
                return;
            }
        }
    });
    ndjson_answer(lines)
}

/// An `application/x-ndjson` answer of `lines`: every line that is ready goes out in one frame.
fn ndjson_answer(lines: mpsc::Receiver<Vec<u8>>) -> Response {
    let frames = futures_util::stream::unfold(lines, |mut lines| async move {
        let mut frame = lines.recv().await?;
        while frame.len() < FRAME_BYTES {
            match lines.try_recv() {
                Ok(line) => frame.extend_from_slice(&line),
                Err(_) => break,
            }
        }
        Some((Ok::<_, Infallible>(Bytes::from(frame)), lines))
    });
    (
        [(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON))],
        Body::from_stream(frames),
    )
        .into_response()
}

/// The JSON array of the reports, in order.
pub fn json_array(reports: &[ItemReport]) -> Vec<u8> {
    let length: usize = reports.iter().map(|r| r.json_len_hint() + 1).sum();
    let mut out = Vec::with_capacity(length + 2);
    out.push(b'[');
    for (i, report) in reports.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        report.write_json(&mut out);
    }
    out.push(b']');
    out
}

/// The whole batch computation behind `POST /impact/batch` with this state's cache and pool:
/// the JSON answer of `body`. The benchmark `benches/batch.rs` measures it.
///
/// # Errors
/// The problem of the whole body.
pub async fn solve_batch(state: &AppState, body: &[u8]) -> Result<Vec<u8>, Problem> {
    let jobs = crate::service::batch::batch_items(body, &state.inner.contract)?;
    let reports = solve_in_order(state, jobs).await;
    Ok(json_array(&reports))
}
