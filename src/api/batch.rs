//! `POST /impact/batch` and `POST /impact/sweep`: many `/impact` computations in one request.
//!
//! Both turn their body into a list of jobs, each a validated [`ImpactRequest`] or the problem
//! that item answers, and hand it to [`solve_jobs`]:
//!
//! - every item goes through the response cache of `POST /impact` (a repeated item is a hit,
//!   and what a batch computes later serves `/impact`); identical items of one request are
//!   solved once;
//! - the misses are solved in chunks on the blocking pool, each chunk under one solver permit
//!   (`solver.max_concurrent`), by as many workers as there are permits: a batch uses every
//!   core that is free, and between its chunks other requests get their turn (the permits are
//!   handed out first come, first served);
//! - each item's answer is reported as soon as it is known, which is what the
//!   `application/x-ndjson` stream of a batch sends.
//!
//! [`solve_batch`] is the whole batch computation without HTTP; the benchmark
//! `benches/batch.rs` measures it.

use super::cache::{Answer, InternalError};
use super::problem::Problem;
use super::routes::{
    answer_of, json_answer, json_body, panic_message, parse_off_the_workers, with_cache_status,
};
use super::AppState;
use super::{negotiate, represent};
use crate::model::response::History;
use crate::model::{ImpactRequest, Limits, SweepRequest};
use axum::body::{Body, HttpBody};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::HashMap;
use std::convert::Infallible;
use std::pin::Pin;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Instant;
use tokio::sync::mpsc;
use utoipa::ToSchema;

/// Media type of the streamed batch answer: one JSON object per line.
pub const NDJSON: &str = "application/x-ndjson";

/// Largest number of items one worker solves under one permit before it lets others queue.
const MAX_CHUNK: usize = 32;

/// What one item of a batch (or one point of a sweep) answers.
#[derive(Debug, Clone)]
pub enum ItemAnswer {
    /// The exact body `POST /impact` answers with 200 for this item.
    Solved(Bytes),
    /// The problem `POST /impact` answers for this item: invalid (422), solver refusal (422)
    /// or an internal error (500).
    Failed(Problem),
}

/// The answer of item `index`, and whether it came from the cache.
#[derive(Debug, Clone)]
pub struct ItemReport {
    /// Position of the item in the request, from 0.
    pub index: usize,
    /// Its answer.
    pub answer: ItemAnswer,
    /// `true` if the answer was served from the response cache.
    pub cache_hit: bool,
}

impl ItemReport {
    /// `{"index":i,"result":<the /impact body>}` or `{"index":i,"problem":<problem>}`.
    fn to_json(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64);
        out.extend_from_slice(format!("{{\"index\":{},", self.index).as_bytes());
        match &self.answer {
            ItemAnswer::Solved(body) => {
                out.extend_from_slice(b"\"result\":");
                out.extend_from_slice(body);
            }
            ItemAnswer::Failed(problem) => {
                out.extend_from_slice(b"\"problem\":");
                out.extend_from_slice(&problem.to_json());
            }
        }
        out.push(b'}');
        out
    }
}

/// One distinct request of a batch and the positions it occupies.
struct Job {
    request: Arc<ImpactRequest>,
    indices: Vec<usize>,
}

/// Solves `jobs` (item `i` is `jobs[i]`), sending every item's report to `sink` as soon as it
/// is known: invalid items and cache hits at once, the others as their chunk is solved.
/// Returns when every report is sent (or the receiver has gone away: then the remaining
/// chunks are not started).
pub async fn solve_jobs(
    state: &AppState,
    jobs: Vec<Result<ImpactRequest, Problem>>,
    sink: mpsc::UnboundedSender<ItemReport>,
) {
    let mut distinct: Vec<Job> = Vec::new();
    let mut position: HashMap<Arc<ImpactRequest>, usize> = HashMap::new();
    for (index, job) in jobs.into_iter().enumerate() {
        match job {
            Ok(request) => {
                let request = Arc::new(request);
                if let Some(&at) = position.get(&request) {
                    distinct[at].indices.push(index);
                } else {
                    position.insert(request.clone(), distinct.len());
                    distinct.push(Job {
                        request,
                        indices: vec![index],
                    });
                }
            }
            Err(problem) => {
                let _ = sink.send(ItemReport {
                    index,
                    answer: ItemAnswer::Failed(problem),
                    cache_hit: false,
                });
            }
        }
    }
    drop(position);
    let cache = &state.inner.cache;
    let metrics = &state.inner.metrics;
    let mut misses = Vec::new();
    for job in distinct {
        match cache.get(&job.request).await {
            Some(answer) => {
                for &index in &job.indices {
                    metrics.cache_hit();
                    let _ = sink.send(report(index, Ok(answer.clone()), true));
                }
            }
            None => misses.push(job),
        }
    }
    if misses.is_empty() {
        return;
    }
    let workers = state.inner.solver_concurrency.min(misses.len()).max(1);
    let chunk = misses.len().div_ceil(workers * 4).clamp(1, MAX_CHUNK);
    let misses = Arc::new(misses);
    let next = Arc::new(AtomicUsize::new(0));
    let mut pool = tokio::task::JoinSet::new();
    for _ in 0..workers {
        pool.spawn(worker(
            state.clone(),
            misses.clone(),
            next.clone(),
            chunk,
            sink.clone(),
        ));
    }
    drop(sink);
    while let Some(done) = pool.join_next().await {
        if let Err(e) = done {
            tracing::error!(error = %e, "a batch worker failed");
        }
    }
}

/// Takes chunks of `jobs` until none is left: each chunk is solved on the blocking pool under
/// one solver permit, its reports sent as each item is done, its answers cached.
async fn worker(
    state: AppState,
    jobs: Arc<Vec<Job>>,
    next: Arc<AtomicUsize>,
    chunk: usize,
    sink: mpsc::UnboundedSender<ItemReport>,
) {
    loop {
        if sink.is_closed() || next.load(Ordering::Relaxed) >= jobs.len() {
            return;
        }
        let Ok(permit) = state.inner.solver_permits.clone().acquire_owned().await else {
            tracing::error!("solver pool closed");
            return;
        };
        let start = next.fetch_add(chunk, Ordering::Relaxed);
        if start >= jobs.len() {
            return;
        }
        let end = (start + chunk).min(jobs.len());
        let (chunk_jobs, metrics, chunk_sink) =
            (jobs.clone(), state.inner.metrics.clone(), sink.clone());
        let solved = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let mut answers = Vec::with_capacity(end - start);
            for job in &chunk_jobs[start..end] {
                let answer = solve_now(&job.request, &metrics);
                for &index in &job.indices {
                    metrics.cache_miss();
                    let _ = chunk_sink.send(report(index, answer.clone(), false));
                }
                answers.push(answer.ok());
            }
            answers
        })
        .await;
        match solved {
            Ok(answers) => {
                for (job, answer) in jobs[start..end].iter().zip(answers) {
                    if let Some(answer) = answer {
                        state.inner.cache.insert(job.request.clone(), answer).await;
                    }
                }
            }
            Err(e) => {
                // Not reached: solve_now catches panics. Report the items rather than lose them.
                tracing::error!(error = %e, "a batch chunk failed");
                for job in &jobs[start..end] {
                    for &index in &job.indices {
                        let failure = Err(InternalError(format!("batch chunk failed: {e}")));
                        let _ = sink.send(report(index, failure, false));
                    }
                }
            }
        }
    }
}

/// One solve, timed and counted like those of `POST /impact`; a panic becomes an
/// [`InternalError`] of this item only.
fn solve_now(request: &ImpactRequest, metrics: &super::Metrics) -> Result<Answer, InternalError> {
    metrics.solver_started();
    let start = Instant::now();
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| crate::impact(request))) {
        Ok(result) => {
            metrics.solver_finished(start.elapsed(), result.is_ok());
            answer_of(result)
        }
        Err(payload) => {
            metrics.solver_failed();
            Err(InternalError(format!(
                "the solver panicked: {}",
                panic_message(payload.as_ref())
            )))
        }
    }
}

fn report(index: usize, answer: Result<Answer, InternalError>, cache_hit: bool) -> ItemReport {
    let answer = match answer {
        Ok(Answer::Solved(body)) => ItemAnswer::Solved(body),
        Ok(Answer::Refused(detail)) => ItemAnswer::Failed(Problem::solver_refused(detail.as_ref())),
        Err(e) => {
            tracing::error!(error = %e, index, "batch item failed");
            ItemAnswer::Failed(Problem::internal())
        }
    };
    ItemReport {
        index,
        answer,
        cache_hit,
    }
}

/// Solves `jobs` and returns the reports in item order.
async fn solve_in_order(
    state: &AppState,
    jobs: Vec<Result<ImpactRequest, Problem>>,
) -> Vec<ItemReport> {
    let count = jobs.len();
    let (sink, mut reports) = mpsc::unbounded_channel();
    solve_jobs(state, jobs, sink).await;
    let mut slots: Vec<Option<ItemReport>> = vec![None; count];
    while let Some(report) = reports.recv().await {
        let index = report.index;
        slots[index] = Some(report);
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(index, slot)| {
            slot.unwrap_or_else(|| {
                tracing::error!(index, "batch item without an answer");
                ItemReport {
                    index,
                    answer: ItemAnswer::Failed(Problem::internal()),
                    cache_hit: false,
                }
            })
        })
        .collect()
}

/// The jobs of a batch body: a JSON array of `/impact` requests, at most `max_items`.
///
/// # Errors
/// 400 when the body is not JSON; 422 naming the `request body` when it is not an array or
/// holds more than `max_items` requests.
pub fn batch_jobs(
    body: &[u8],
    limits: &Limits,
    max_items: usize,
) -> Result<Vec<Result<ImpactRequest, Problem>>, Problem> {
    let (value, repeated) = crate::model::json::parse(body).map_err(Problem::malformed_json)?;
    if !repeated.is_empty() {
        return Err(Problem::invalid(repeated));
    }
    let invalid = |message: String| {
        Problem::invalid(vec![crate::model::FieldError::new("request body", message)])
    };
    let Value::Array(items) = value else {
        return Err(invalid(format!(
            "must be a JSON array of /impact requests, got {}",
            json_kind(&value)
        )));
    };
    if items.len() > max_items {
        return Err(invalid(format!(
            "holds {} requests; at most {max_items} are allowed (limits.max_batch)",
            items.len()
        )));
    }
    Ok(items
        .iter()
        .map(|item| ImpactRequest::from_json_value(item, limits).map_err(Problem::invalid))
        .collect())
}

fn json_kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The whole batch computation behind `POST /impact/batch` without HTTP: validates every item
/// of `body` (a JSON array of `/impact` requests), solves them through the cache with every
/// free solver permit, and returns the JSON answer (the array of items, in order).
///
/// # Errors
/// The problem of the whole body (see [`batch_jobs`]).
pub async fn solve_batch(state: &AppState, body: &[u8]) -> Result<Vec<u8>, Problem> {
    let jobs = batch_jobs(body, &state.inner.limits, state.inner.max_batch)?;
    let reports = solve_in_order(state, jobs).await;
    Ok(json_array(&reports))
}

fn json_array(reports: &[ItemReport]) -> Vec<u8> {
    let mut out = Vec::with_capacity(reports.len() * 12 * 1024 + 2);
    out.push(b'[');
    for (i, report) in reports.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(&report.to_json());
    }
    out.push(b']');
    out
}

/// `hit` when every item that reached the cache was served from it (and there was one).
fn all_hits(reports: &[ItemReport]) -> bool {
    let mut any = false;
    for report in reports {
        if report.cache_hit {
            any = true;
        } else if !matches!(&report.answer, ItemAnswer::Failed(p) if p.kind.ends_with(":invalid-request"))
        {
            return false;
        }
    }
    any
}

/// Whether the client asked for the streamed answer: `Accept` lists `application/x-ndjson`
/// with a quality at least that of `application/json` (and above 0).
fn wants_ndjson(headers: &HeaderMap) -> bool {
    let mut ndjson: Option<f32> = None;
    let mut json: f32 = 0.0;
    for value in headers.get_all(header::ACCEPT) {
        let Ok(text) = value.to_str() else { continue };
        for range in text.split(',') {
            let mut parts = range.split(';');
            let essence = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            let quality = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .find_map(|q| q.trim().parse::<f32>().ok())
                .unwrap_or(1.0);
            match essence.as_str() {
                NDJSON => ndjson = Some(ndjson.unwrap_or(0.0).max(quality)),
                "application/json" => json = json.max(quality),
                _ => {}
            }
        }
    }
    ndjson.is_some_and(|q| q > 0.0 && q >= json)
}

/// A JSON answer of a batch or a sweep with its `Cache-Status`.
fn json_response(body: Vec<u8>, hit: bool) -> Response {
    with_cache_status(json_answer(Ok(body.into())), hit)
}

/// Solves many `/impact` requests at once.
///
/// The body is a JSON array of `/impact` requests (at most limits.max_batch). Each item is
/// validated and solved on its own, in parallel on every free solver permit, through the
/// same cache as `POST /impact`: the answer lists, in the order of the request, every item
/// as `{"index", "result"}` (`result` is byte for byte what `POST /impact` answers for it) or
/// `{"index", "problem"}` (the problem `POST /impact` would answer). One item's problem does
/// not fail the others: the status is 200 whenever the body itself is acceptable.
///
/// With `Accept: application/x-ndjson` the answer is streamed instead: one such object per
/// line, each sent as soon as that item is done (so in order of completion, not of index).
#[utoipa::path(
    post,
    path = "/impact/batch",
    tag = "impact",
    operation_id = "impact_batch",
    request_body(
        content = Vec<super::schema::ImpactRequest>,
        content_type = "application/json",
        description = "A JSON array of /impact requests (0 to limits.max_batch items, 1000 by default), each exactly a POST /impact body."
    ),
    responses(
        (status = 200, description = "One entry per item. `application/json` (the default): an array in the order of the request. `application/x-ndjson` (when `Accept` prefers it): one entry per line, in order of completion, every index exactly once.",
            content(
                (Vec<super::schema::BatchItem> = "application/json",
                    example = json!([
                        {"index": 0, "result": {"peak_force": 10632.696509931726, "time_of_peak": 1.0976193061460783e-6, "contact_duration": 2.3414120820722504e-6, "impulse": 0.015834818303195834, "horizon": 1.4543e-4, "history": {"time": [0.0], "force": [0.0]}, "derived": {}, "poles": [], "severity": {}}},
                        {"index": 1, "problem": {"type": "urn:head-impact:problem:invalid-request", "title": "The request breaks rules of the contract", "status": 422, "detail": "1 field is invalid; see errors", "errors": [{"field": "contact.gamma", "message": "must satisfy 0 < gamma <= 1, got 1.5"}]}}
                    ])),
                (super::schema::BatchItem = "application/x-ndjson",
                    example = json!({"index": 1, "problem": {"type": "urn:head-impact:problem:invalid-request", "title": "The request breaks rules of the contract", "status": 422, "detail": "1 field is invalid; see errors", "errors": [{"field": "contact.gamma", "message": "must satisfy 0 < gamma <= 1, got 1.5"}]}}))
            ),
            headers(
                ("Cache-Status" = String, description = "On `application/json` answers only: `head-impact; hit` when every item that reached the cache was served from it, `head-impact; fwd=miss` otherwise. Per-item hits and misses are counted in head_impact_cache_hits_total / _misses_total."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 400, description = "The body is not valid JSON (`malformed-json`), or could not be read (`unreadable-body`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 405, description = "Only POST is allowed on this path (`method-not-allowed`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "The batch did not complete within server.request_timeout_ms (`timeout`); a streamed batch only until its answer starts.",
            body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body is larger than server.body_limit_bytes (`payload-too-large`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is missing or not JSON (`unsupported-media-type`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The body is not a JSON array, or holds more than limits.max_batch requests (`invalid-request`, field `request body`). Problems of single items are not errors of the batch: they are answered in the item.",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug; the cause is logged with the request id (`internal`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds to wait before retrying."))),
    )
)]
pub async fn batch(State(state): State<AppState>, request: Request) -> Response {
    let stream = wants_ndjson(request.headers());
    let bytes = match json_body(&state, request).await {
        Ok(bytes) => bytes,
        Err(problem) => return problem.into_response(),
    };
    let (limits, max_items) = (state.inner.limits, state.inner.max_batch);
    let jobs = match parse_off_the_workers(bytes, move |b| batch_jobs(b, &limits, max_items)).await
    {
        Ok(jobs) => jobs,
        Err(problem) => return problem.into_response(),
    };
    if stream {
        let (sink, reports) = mpsc::unbounded_channel();
        let solver_state = state.clone();
        tokio::spawn(async move { solve_jobs(&solver_state, jobs, sink).await });
        return (
            [(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON))],
            Body::new(NdjsonBody { reports }),
        )
            .into_response();
    }
    let reports = solve_in_order(&state, jobs).await;
    json_response(json_array(&reports), all_hits(&reports))
}

/// The streamed batch answer: every report that is ready, one JSON object per line.
struct NdjsonBody {
    reports: mpsc::UnboundedReceiver<ItemReport>,
}

impl HttpBody for NdjsonBody {
    type Data = Bytes;
    type Error = Infallible;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Bytes>, Infallible>>> {
        let reports = &mut self.get_mut().reports;
        let mut lines = Vec::new();
        // Everything already done goes out in one frame.
        while let Poll::Ready(next) = reports.poll_recv(cx) {
            match next {
                Some(report) => {
                    lines.extend_from_slice(&report.to_json());
                    lines.push(b'\n');
                    if lines.len() > 256 * 1024 {
                        break;
                    }
                }
                None if lines.is_empty() => return Poll::Ready(None),
                None => break,
            }
        }
        if lines.is_empty() {
            Poll::Pending
        } else {
            Poll::Ready(Some(Ok(http_body::Frame::data(lines.into()))))
        }
    }
}

/// The summary of one sweep point, read back from the cached `/impact` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SweepResult {
    /// Largest contact force on [0, contact_duration] (N). Range: >= 0.
    #[schema(example = 10632.696509931726)]
    pub peak_force: f64,
    /// Time at which the peak force is reached (s). Range: >= 0.
    #[schema(example = 1.0976193061460783e-6)]
    pub time_of_peak: f64,
    /// First time after t = 0 at which the force returns to zero (s); `null` if it does not
    /// within the horizon. Range: > 0 or null.
    #[schema(example = 2.3414120820722504e-6)]
    pub contact_duration: Option<f64>,
    /// Integral of the contact force over the contact (N s). Range: >= 0 for a contact that
    /// pushes.
    #[schema(example = 0.015834818303195834)]
    pub impulse: f64,
    /// The force history at the base's output times (time in s, force in N); only when the
    /// sweep asks for `"history": true`.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub history: Option<History>,
}

/// The summary of a cached body, ignoring the history.
#[derive(Deserialize)]
struct Summary {
    peak_force: f64,
    time_of_peak: f64,
    contact_duration: Option<f64>,
    impulse: f64,
}

/// One point of a sweep: the value and either its result or its problem.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum SweepPointAnswer {
    /// The point was solved.
    Solved {
        /// The value of the swept field at this point (its unit).
        #[schema(example = 0.6)]
        value: f64,
        /// The summary figures of this point.
        result: SweepResult,
    },
    /// The point is invalid or the solver declined it.
    Failed {
        /// The value of the swept field at this point (its unit).
        #[schema(example = 1.5)]
        value: f64,
        /// What `POST /impact` would answer for this point; `errors` name the fields as in
        /// an /impact request (`contact.gamma`).
        problem: Problem,
    },
}

/// The answer of `POST /impact/sweep`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({
    "parameter": "contact.gamma",
    "points": [
        {"value": 0.6, "result": {"peak_force": 10632.696509931726, "time_of_peak": 1.0976193061460783e-6,
            "contact_duration": 2.3414120820722504e-6, "impulse": 0.015834818303195834}},
        {"value": 1.5, "problem": {"type": "urn:head-impact:problem:invalid-request",
            "title": "The request breaks rules of the contract", "status": 422,
            "detail": "1 field is invalid; see errors",
            "errors": [{"field": "contact.gamma", "message": "must satisfy 0 < gamma <= 1, got 1.5"}]}}
    ]
}))]
pub struct SweepResponse {
    /// The swept field, as given.
    #[schema(example = "contact.gamma")]
    pub parameter: String,
    /// One entry per value, in the order of `values` (from `range.min` to `range.max`).
    pub points: Vec<SweepPointAnswer>,
}

/// The sweep answer of `points` and their reports (in the same order).
fn sweep_answer(
    parameter: &str,
    history: bool,
    values: &[f64],
    reports: &[ItemReport],
) -> Result<SweepResponse, Problem> {
    let points = values
        .iter()
        .zip(reports)
        .map(|(&value, report)| match &report.answer {
            ItemAnswer::Solved(body) => {
                let result = if history {
                    serde_json::from_slice::<SweepResult>(body)
                } else {
                    serde_json::from_slice::<Summary>(body).map(|s| SweepResult {
                        peak_force: s.peak_force,
                        time_of_peak: s.time_of_peak,
                        contact_duration: s.contact_duration,
                        impulse: s.impulse,
                        history: None,
                    })
                };
                result
                    .map(|result| SweepPointAnswer::Solved { value, result })
                    .map_err(|e| {
                        tracing::error!(error = %e, "cannot read a cached /impact body");
                        Problem::internal()
                    })
            }
            ItemAnswer::Failed(problem) => Ok(SweepPointAnswer::Failed {
                value,
                problem: problem.clone(),
            }),
        })
        .collect::<Result<_, _>>()?;
    Ok(SweepResponse {
        parameter: parameter.to_owned(),
        points,
    })
}

/// Solves one scenario for many values of one of its fields.
///
/// Each point is the `base` request with the swept field set to the point's value, validated
/// and solved exactly as `POST /impact` would (through the same cache, so a repeated point is
/// a hit), in parallel on every free solver permit. A value the contract rejects fails only
/// its own point, with the problem `POST /impact` would answer (its `errors` name the field,
/// e.g. `contact.gamma`). Faults of the sweep itself, or of the base on any other field (an
/// error every point shares), are a 422 for the whole request.
#[utoipa::path(
    post,
    path = "/impact/sweep",
    tag = "impact",
    operation_id = "impact_sweep",
    request_body(
        content = super::schema::SweepRequest,
        content_type = "application/json",
        description = "A base /impact request, the swept field and its values (a list or a range)."
    ),
    responses(
        (status = 200, description = "As chosen by `Accept` (`application/json` when absent, `*/*` or tied). `application/json`: one entry per value, in order: `result` (the summary figures, and the history if asked) or `problem` (why that point has no answer). `image/svg+xml`: the force history of every point, one curve per value, the legend naming the field and each value with its unit (the paper's Fig. 7 style); points without an answer are listed as such.",
            content(
                (SweepResponse = "application/json"),
                (String = "image/svg+xml", example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>"))
            ),
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("Cache-Status" = String, description = "`head-impact; hit` when every valid point was served from the cache, `head-impact; fwd=miss` otherwise. Per-point hits and misses are counted in head_impact_cache_hits_total / _misses_total."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 400, description = "The body is not valid JSON (`malformed-json`), or could not be read (`unreadable-body`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 405, description = "Only POST is allowed on this path (`method-not-allowed`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "`Accept` allows none of the media types of the 200 answer (`not-acceptable`); the detail lists them.",
            body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "The sweep did not complete within server.request_timeout_ms (`timeout`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body is larger than server.body_limit_bytes (`payload-too-large`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is missing or not JSON (`unsupported-media-type`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The sweep breaks rules of the contract, every violation in `errors` (`invalid-request`): `parameter` not a numeric field, neither or both of `values` and `range`, a non-number in `values`, more than limits.max_sweep_points points, `range.min`/`range.max`/`range.points`/`range.scale` invalid, `history` not a boolean, unknown fields, or a fault of the base on another field than the swept one (`base.head.thickness`, ...).",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug; the cause is logged with the request id (`internal`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds to wait before retrying."))),
    )
)]
pub async fn sweep(State(state): State<AppState>, request: Request) -> Response {
    let response = match negotiate::choose(request.headers(), negotiate::PLOTTED) {
        Ok(media) => match sweep_body(&state, request, media).await {
            Ok((body, hit)) => with_cache_status(represent::answer_in(media, body), hit),
            Err(problem) => problem.into_response(),
        },
        Err(problem) => problem.into_response(),
    };
    negotiate::vary_on_accept(response)
}

/// The sweep's answer in `media` (JSON, or the SVG plot of every point's history) and whether
/// every valid point was a cache hit.
async fn sweep_body(
    state: &AppState,
    request: Request,
    media: &'static str,
) -> Result<(Bytes, bool), Problem> {
    let bytes = json_body(state, request).await?;
    let (limits, max_points) = (state.inner.limits, state.inner.max_sweep_points);
    let sweep = parse_off_the_workers(bytes, move |b| {
        SweepRequest::from_json_slice(b, &limits, max_points).map_err(Problem::from)
    })
    .await?;
    // The plot draws the histories, which every cached /impact body holds anyway.
    let svg = media == negotiate::SVG;
    let (parameter, history) = (sweep.parameter(), sweep.history() || svg);
    let (values, jobs): (Vec<f64>, Vec<_>) = sweep
        .into_points()
        .into_iter()
        .map(|p| (p.value, p.request.map_err(Problem::invalid)))
        .unzip();
    let reports = solve_in_order(state, jobs).await;
    let hit = all_hits(&reports);
    // Reading back the cached bodies costs microseconds per point: off the async workers.
    let body = tokio::task::spawn_blocking(move || {
        let answer = sweep_answer(parameter, history, &values, &reports)?;
        if svg {
            return represent::sweep_svg(&answer);
        }
        serde_json::to_vec(&answer).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, "cannot serialize the sweep answer");
            Problem::internal()
        })
    })
    .await
    .map_err(|e| {
        tracing::error!(error = %e, "sweep assembly task failed");
        Problem::internal()
    })??;
    Ok((body, hit))
}
