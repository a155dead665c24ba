//! The endpoints.

use super::cache::{Answer, InternalError};
use super::negotiate::{self, vary_on_accept};
use super::problem::Problem;
use super::represent;
use super::schema::Health;
use super::AppState;
use crate::model::response::ImpactResponse;
use crate::model::{ImpactRequest, SeverityRequest};
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Uri};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use http_body_util::BodyExt;
use std::sync::Arc;
use std::time::Instant;

/// Name of the RFC 9211 header on every POST /impact answer.
pub const CACHE_STATUS: &str = "cache-status";
/// `Cache-Status` of an answer served from the cache.
pub const CACHE_HIT: &str = "head-impact; hit";
/// `Cache-Status` of an answer computed for this request (or not cacheable at all).
pub const CACHE_MISS: &str = "head-impact; fwd=miss";

/// Bodies larger than this are parsed on the blocking pool, not on an async worker.
const PARSE_INLINE_BYTES: usize = 64 * 1024;

/// Computes the contact force of one impact.
///
/// The answer is cached on the validated parameter set (numbers compared by value, field order
/// and formatting irrelevant); `Cache-Status` says whether this answer came from the cache.
#[utoipa::path(
    post,
    path = "/impact",
    tag = "impact",
    operation_id = "impact",
    request_body(
        content = super::schema::ImpactRequest,
        content_type = "application/json",
        description = "The impact scenario and output options (SI units)."
    ),
    responses(
        (status = 200, description = "The contact force history and its summary figures, as chosen by `Accept` (q-values honoured; `application/json` when absent, `*/*` or tied): `application/json`; `image/svg+xml`, the plot of the force history (time in ns/us/ms/s, force in N/kN/MN by magnitude; peak and contact end marked); `text/csv`, the history as `time,force` lines (s, N, the JSON's numbers; RFC 4180: header line, CRLF line ends). The plot and the CSV are drawn from the cached JSON answer.",
            content(
                (crate::model::response::ImpactResponse = "application/json"),
                (String = "image/svg+xml", example = json!("<svg width=\"800\" height=\"500\" viewBox=\"0 0 1600 1000\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>")),
                (String = "text/csv", example = json!("time,force\r\n0.0,0.0\r\n5.85353020518062e-7,8099.151928216747\r\n"))
            ),
            headers(
                ("Vary" = String, description = "`accept` (and `accept-encoding`): the representation depends on `Accept`."),
                ("Cache-Status" = String, description = "RFC 9211: `head-impact; hit` (served from the cache) or `head-impact; fwd=miss` (computed for this request)."),
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 400, description = "The body is not valid JSON (`malformed-json`), or could not be read (`unreadable-body`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 405, description = "Only POST is allowed on this path (`method-not-allowed`); `Allow` lists the methods.",
            body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "`Accept` allows none of the media types of the 200 answer (`not-acceptable`); the detail lists them.",
            body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "The request did not complete within server.request_timeout_ms (`timeout`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body is larger than server.body_limit_bytes (`payload-too-large`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content-Type is missing or not JSON (`unsupported-media-type`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The JSON breaks rules of the contract, every violation listed in `errors` (`invalid-request`, unknown fields and repeated names included); or the solver cannot give a trustworthy answer for these parameters (`solver-refused`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug; the cause is logged with the request id (`internal`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds to wait before retrying."))),
    )
)]
pub async fn impact(State(state): State<AppState>, request: Request) -> Response {
    let media = match negotiate::choose(request.headers(), negotiate::IMPACT) {
        Ok(media) => media,
        Err(problem) => {
            return vary_on_accept(with_cache_status(problem.into_response(), false));
        }
    };
    let (response, hit) = match answer(&state, request).await {
        // SVG and CSV are drawn from the cached JSON body: a repeat is a hit, not a new solve.
        Ok((Answer::Solved(body), hit)) => (represent::impact(media, body).await, hit),
        Ok((Answer::Refused(detail), hit)) => (
            Problem::solver_refused(detail.as_ref()).into_response(),
            hit,
        ),
        Err(problem) => (problem.into_response(), false),
    };
    vary_on_accept(with_cache_status(response, hit))
}

/// Sets `Cache-Status` on a POST /impact answer.
pub fn with_cache_status(mut response: Response, hit: bool) -> Response {
    let value = if hit { CACHE_HIT } else { CACHE_MISS };
    response
        .headers_mut()
        .insert(CACHE_STATUS, HeaderValue::from_static(value));
    response
}

async fn answer(state: &AppState, request: Request) -> Result<(Answer, bool), Problem> {
    let bytes = json_body(state, request).await?;
    let key = match state.inner.cache.parsed(&bytes).await {
        Some(key) => key,
        None => {
            let limits = state.inner.limits;
            let parsed = parse_off_the_workers(bytes.clone(), move |body| {
                ImpactRequest::from_json_slice(body, &limits).map_err(Problem::from)
            })
            .await?;
            let key = Arc::new(parsed);
            state.inner.cache.remember(bytes, key.clone()).await;
            key
        }
    };
    let (answer, hit) = state
        .inner
        .cache
        .get_or_compute(key.clone(), solve(state.clone(), key))
        .await
        .map_err(|e| {
            tracing::error!(error = %e, "solve failed");
            Problem::internal()
        })?;
    if hit {
        state.inner.metrics.cache_hit();
    } else {
        state.inner.metrics.cache_miss();
    }
    Ok((answer, hit))
}

/// Accepts `application/json` and `application/<anything>+json`, with parameters.
fn check_content_type(headers: &HeaderMap) -> Result<(), Problem> {
    let Some(value) = headers.get(header::CONTENT_TYPE) else {
        return Err(Problem::unsupported_media_type(None));
    };
    let text = value.to_str().unwrap_or("(not text)");
    let essence = text
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    let json = essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"));
    if json {
        Ok(())
    } else {
        Err(Problem::unsupported_media_type(Some(text)))
    }
}

async fn read_body(headers: &HeaderMap, body: Body, limit: usize) -> Result<Bytes, Problem> {
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        return Err(Problem::payload_too_large(limit));
    }
    match http_body_util::Limited::new(body, limit).collect().await {
        Ok(collected) => Ok(collected.to_bytes()),
        Err(e) if e.is::<http_body_util::LengthLimitError>() => {
            Err(Problem::payload_too_large(limit))
        }
        Err(e) => Err(Problem::unreadable_body(e.to_string())),
    }
}

/// Solves `request` with [`crate::impact`] via [`solve_blocking`].
async fn solve(state: AppState, request: Arc<ImpactRequest>) -> Result<Answer, InternalError> {
    solve_blocking(&state, move || crate::impact(&request)).await
}

/// Runs `solver` on the blocking pool under the solver concurrency limit and serializes its
/// answer. The permit moves into the blocking task, so it is held for as long as the solve
/// really runs, even if the request that started it has gone away. A panic becomes an
/// [`InternalError`] carrying the panic message (answered as a generic 500).
pub(crate) async fn solve_blocking<F>(state: &AppState, solver: F) -> Result<Answer, InternalError>
where
    F: FnOnce() -> Result<ImpactResponse, crate::SolveError> + Send + 'static,
{
    let permit = state
        .inner
        .solver_permits
        .clone()
        .acquire_owned()
        .await
        .map_err(|e| InternalError(format!("solver pool closed: {e}")))?;
    let metrics = state.inner.metrics.clone();
    let job = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        metrics.solver_started();
        let start = Instant::now();
        let result = solver();
        metrics.solver_finished(start.elapsed(), result.is_ok());
        answer_of(result)
    });
    match job.await {
        Ok(result) => result,
        Err(e) => {
            state.inner.metrics.solver_failed();
            let cause = if e.is_panic() {
                format!(
                    "the solver panicked: {}",
                    panic_message(e.into_panic().as_ref())
                )
            } else {
                format!("the solver task was cancelled: {e}")
            };
            Err(InternalError(cause))
        }
    }
}

/// The cacheable [`Answer`] of one solver result: the exact 200 body of POST /impact, or the
/// refusal's explanation.
///
/// # Errors
/// The answer cannot be serialized (a bug).
pub(crate) fn answer_of(
    result: Result<ImpactResponse, crate::SolveError>,
) -> Result<Answer, InternalError> {
    match result {
        Ok(response) => serde_json::to_vec(&response)
            .map(|mut body| {
                // The cache weighs bodies by length: a Vec's spare capacity (up to half of it
                // after doubling) would be memory it does not count.
                body.shrink_to_fit();
                Answer::Solved(body.into())
            })
            .map_err(|e| InternalError(format!("cannot serialize the answer: {e}"))),
        Err(refusal) => Ok(Answer::Refused(refusal.to_string().into())),
    }
}

/// The text of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(non-text panic payload)")
}

/// Head injury criteria of any acceleration pulse.
///
/// HIC15 and HIC36 (exact on the piecewise-linear interpolant of the samples), the Gadd
/// Severity Index, the 3 ms clips, the peak, and AIS risk from published HIC15 curves; after
/// the SAE J211 CFC filter when `cfc` is given. Not cached.
#[utoipa::path(
    post,
    path = "/severity",
    tag = "severity",
    operation_id = "severity",
    request_body(
        content = super::schema::SeverityRequest,
        content_type = "application/json",
        description = "Times (s) and either accelerations (g or m/s2) or forces (N) with a mass (kg)."
    ),
    responses(
        (status = 200, description = "The criteria.",
            body = crate::model::response::SeverityResponse, content_type = "application/json",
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
        (status = 422, description = "The JSON breaks rules of the contract, every violation listed in `errors` (`invalid-request`): non-finite values, times not strictly increasing, length mismatch, fewer than 2 or more than limits.max_samples samples, mass <= 0, unknown unit or CFC class, non-uniform sampling or too low a sampling rate for the filter, unknown fields.",
            body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug; the cause is logged with the request id (`internal`).",
            body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many requests in flight (`overloaded`); retry after `Retry-After` seconds.",
            body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds to wait before retrying."))),
    )
)]
pub async fn severity(State(state): State<AppState>, request: Request) -> Response {
    json_answer(severity_answer(&state, request).await)
}

/// Parses and evaluates one POST /severity body on the blocking pool, under the solver
/// concurrency limit (a long record costs milliseconds of CPU).
async fn severity_answer(state: &AppState, request: Request) -> Result<Bytes, Problem> {
    let bytes = json_body(state, request).await?;
    let limits = state.inner.limits;
    on_solver_pool(state, "severity", move || {
        let request = SeverityRequest::from_json_slice(&bytes, &limits)?;
        Ok(crate::severity(&request))
    })
    .await
}

/// A 200 `application/json` answer with `body`, or the problem.
pub(crate) fn json_answer(result: Result<Bytes, Problem>) -> Response {
    match result {
        Ok(body) => (
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            )],
            body,
        )
            .into_response(),
        Err(problem) => problem.into_response(),
    }
}

/// Runs `parse` on `bytes`, on the blocking pool when the body is large.
pub(crate) async fn parse_off_the_workers<T, F>(bytes: Bytes, parse: F) -> Result<T, Problem>
where
    T: Send + 'static,
    F: FnOnce(&[u8]) -> Result<T, Problem> + Send + 'static,
{
    if bytes.len() <= PARSE_INLINE_BYTES {
        return parse(&bytes);
    }
    tokio::task::spawn_blocking(move || parse(&bytes))
        .await
        .map_err(|e| {
            tracing::error!(error = %e, "request parsing task failed");
            Problem::internal()
        })?
}

/// The body of a JSON request, its content type and size limit checked.
pub(crate) async fn json_body(state: &AppState, request: Request) -> Result<Bytes, Problem> {
    let (parts, body) = request.into_parts();
    check_content_type(&parts.headers)?;
    read_body(&parts.headers, body, state.inner.body_limit).await
}

/// Runs `work` on the blocking pool under the solver concurrency limit (the permit moves into
/// the task, so it is held while the work really runs) and serializes its answer; `what`
/// names the work in the logs.
pub(crate) async fn on_solver_pool<T, F>(
    state: &AppState,
    what: &'static str,
    work: F,
) -> Result<Bytes, Problem>
where
    T: serde::Serialize,
    F: FnOnce() -> Result<T, Problem> + Send + 'static,
{
    encoded_on_solver_pool(state, what, move || {
        let answer = work()?;
        serde_json::to_vec(&answer).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, what, "cannot serialize the answer");
            Problem::internal()
        })
    })
    .await
}

/// [`on_solver_pool`] for work that encodes its own answer (JSON, SVG, ...).
pub(crate) async fn encoded_on_solver_pool<F>(
    state: &AppState,
    what: &'static str,
    work: F,
) -> Result<Bytes, Problem>
where
    F: FnOnce() -> Result<Bytes, Problem> + Send + 'static,
{
    let permit = state
        .inner
        .solver_permits
        .clone()
        .acquire_owned()
        .await
        .map_err(|e| {
            tracing::error!(error = %e, "solver pool closed");
            Problem::internal()
        })?;
    let job = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        work()
    });
    job.await.map_err(|e| {
        tracing::error!(error = %e, what, "blocking task failed");
        Problem::internal()
    })?
}

/// Liveness: answers while the process serves.
#[utoipa::path(
    get,
    path = "/health",
    tag = "operations",
    operation_id = "health",
    responses(
        (status = 200, description = "The service is up.", body = Health),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn health(State(state): State<AppState>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        state.inner.health.clone(),
    )
        .into_response()
}

/// Prometheus metrics (text exposition format 0.0.4).
#[utoipa::path(
    get,
    path = "/metrics",
    tag = "operations",
    operation_id = "metrics",
    responses(
        (status = 200, description = "Request counts and latency histograms per route, method and status; cache hits, misses, entries and bytes; solver runs and time.",
            body = String, content_type = "text/plain; version=0.0.4"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn metrics(State(state): State<AppState>) -> Response {
    let gauges = state.inner.cache.gauges().await;
    let now = state.load_gauges();
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
        )],
        state.inner.metrics.render(gauges, now),
    )
        .into_response()
}

/// This OpenAPI 3.1 document (the committed `openapi/openapi.json`).
#[utoipa::path(
    get,
    path = "/openapi.json",
    tag = "operations",
    operation_id = "openapi",
    responses(
        (status = 200, description = "The OpenAPI document.", body = Object, content_type = "application/json"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn openapi(State(state): State<AppState>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        state.inner.openapi.clone(),
    )
        .into_response()
}

/// 404 for every unknown path.
pub async fn not_found(uri: Uri) -> Problem {
    Problem::not_found(uri.path())
}
