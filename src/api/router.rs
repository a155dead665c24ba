//! The router: every route, its guard (load shedding and the request timeout) and the
//! middleware around them all.

use super::cache_status::{with_cache_status, CACHE_STATUS};
use super::negotiate::NDJSON;
use super::problem::{for_status, PROBLEM_JSON};
use super::routes::{operations, paths_of, Guard};
use super::state::{AppState, InFlight, Started};
use super::{openapi, operations};
use crate::contract::Problem;
use crate::engine::permits::panic_message;
use crate::engine::Tier;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, HeaderName, HeaderValue, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::Router;
use std::time::{Duration, Instant};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::predicate::{NotForContentType, Predicate};
use tower_http::compression::{CompressionLayer, DefaultPredicate};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnFailure, TraceLayer};
use tracing::Level;
use utoipa_axum::router::OpenApiRouter;

/// The router with every route and middleware.
pub fn app(state: AppState) -> Router {
    let docs = utoipa_swagger_ui::SwaggerUi::new("/docs")
        .config(utoipa_swagger_ui::Config::from("/openapi.json"));
    // Load shedding and the request timeout; the answers of the cached /impact operations
    // carry `Cache-Status` even then.
    let cached = middleware::from_fn_with_state(state.clone(), guard_cached);
    let guarded = middleware::from_fn_with_state(state.clone(), guard_other);
    // The document is made once, before the first request asks for it.
    let _ = state
        .inner
        .openapi
        .get_or_init(|| openapi::document_json(&state.contract().limits).into());
    let (router, _) = operations()
        .into_iter()
        .fold(
            OpenApiRouter::default(),
            |router, (guard, (schemas, paths, method))| {
                let method = match guard {
                    Guard::Cached => method.route_layer(cached.clone()),
                    Guard::Counted => method.route_layer(guarded.clone()),
                    Guard::Open => method,
                };
                router.routes((schemas, paths, method))
            },
        )
        .split_for_parts();
    let router = router
        .merge(docs)
        .fallback(operations::not_found)
        .with_state(state.clone());
    with_middleware(router, state)
}

/// Wraps the routes in the service's middleware, innermost first: problem details for every
/// error, gzip, CORS, panic catching, metrics, tracing, request ids (a client's id is kept
/// only if [`usable_request_id`] accepts it; otherwise, or when there is none, it is a fresh
/// UUID).
fn with_middleware(router: Router, state: AppState) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    let cors = cors_layer(&state.inner.cors_origins);
    let mut router = router
        // Innermost first: every error answer becomes a problem before it is compressed.
        .layer(middleware::from_fn_with_state(
            CachedPaths(paths_of(Guard::Cached).into()),
            problem_for_every_error,
        ))
        // The batch stream is not compressed: an encoder would hold its lines back. Nor are
        // answers over server.compression_max_bytes: gzip runs on the async workers that
        // answer every request, and a large answer would hold one of them for the whole of
        // its compression.
        .layer(
            CompressionLayer::new().compress_when(
                DefaultPredicate::new()
                    .and(NotForContentType::const_new(NDJSON))
                    .and(AtMost(state.inner.compression_max_bytes as u64)),
            ),
        );
    if let Some(cors) = cors {
        router = router.layer(cors);
    }
    router
        .layer(CatchPanicLayer::custom(answer_panic))
        .layer(middleware::from_fn_with_state(state, track))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|request: &Request| {
                    let id = request
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    tracing::info_span!(
                        "request",
                        method = %request.method(),
                        uri = %request.uri(),
                        request_id = %id,
                    )
                })
                .on_response(
                    |response: &Response, latency: Duration, _: &tracing::Span| {
                        // A number, so that log pipelines can aggregate it.
                        tracing::info!(
                            status = response.status().as_u16(),
                            latency_ms = latency.as_secs_f64() * 1e3,
                            "finished processing request"
                        );
                    },
                )
                .on_failure(DefaultOnFailure::new().level(Level::ERROR)),
        )
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(SetRequestIdLayer::new(request_id, MakeRequestUuid))
        .layer(middleware::from_fn(drop_unusable_request_id))
}

/// The longest client `x-request-id` kept (bytes).
const MAX_REQUEST_ID_BYTES: usize = 128;

/// Whether a client's `x-request-id` is echoed and logged as it is: at most
/// [`MAX_REQUEST_ID_BYTES`] of printable ASCII (0x21 to 0x7E, so no spaces or control bytes).
fn usable_request_id(id: &HeaderValue) -> bool {
    let bytes = id.as_bytes();
    !bytes.is_empty()
        && bytes.len() <= MAX_REQUEST_ID_BYTES
        && bytes.iter().all(|b| (0x21..=0x7E).contains(b))
}

/// Removes the `x-request-id` headers unless there is exactly one and it is usable, so that
/// the request-id layer inside gives the request a fresh UUID instead of echoing and logging
/// what the client sent.
async fn drop_unusable_request_id(mut request: Request, next: Next) -> Response {
    let headers = request.headers_mut();
    let mut ids = headers.get_all("x-request-id").iter();
    let usable = match (ids.next(), ids.next()) {
        (None, _) => true,
        (Some(id), None) => usable_request_id(id),
        (Some(_), Some(_)) => false,
    };
    if !usable {
        headers.remove("x-request-id");
    }
    next.run(request).await
}

fn cors_layer(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(origins.iter().filter_map(|o| HeaderValue::from_str(o).ok()))
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::POST])
            .allow_headers([
                header::CONTENT_TYPE,
                HeaderName::from_static("x-request-id"),
            ])
            .expose_headers([
                HeaderName::from_static(CACHE_STATUS),
                HeaderName::from_static("x-request-id"),
            ]),
    )
}

/// Load shedding and the request timeout of POST /impact, /impact/svg and /impact/csv; both
/// answers carry `Cache-Status`.
async fn guard_cached(State(state): State<AppState>, request: Request, next: Next) -> Response {
    guard(&state, request, next, true).await
}

/// Load shedding and the request timeout of the other POST operations (one count shared with
/// /impact); batch and sweep set `Cache-Status` themselves.
async fn guard_other(State(state): State<AppState>, request: Request, next: Next) -> Response {
    guard(&state, request, next, false).await
}

async fn guard(state: &AppState, request: Request, next: Next, cache_status: bool) -> Response {
    let mark = |response: Response| {
        if cache_status {
            with_cache_status(response, Tier::Miss)
        } else {
            response
        }
    };
    let Ok(permit) = state.inner.in_flight.clone().try_acquire_owned() else {
        state.metrics().overloaded();
        return mark(Problem::overloaded().into_response());
    };
    // Held until the answer's head is ready, or longer by a handler that takes it (a batch
    // streamed in keeps it until its last line).
    let permit = InFlight::new(permit);
    let mut request = request;
    request.extensions_mut().insert(permit.clone());
    request.extensions_mut().insert(Started(Instant::now()));
    let limit = state.inner.request_timeout;
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => {
            state.metrics().timed_out();
            let ms = u64::try_from(limit.as_millis()).unwrap_or(u64::MAX);
            mark(Problem::timeout(ms).into_response())
        }
    }
}

/// Counts and times every answer by route template, method and status.
async fn track(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let start = Instant::now();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |p| p.as_str())
        .to_owned();
    let method = request.method().clone();
    let response = next.run(request).await;
    state.metrics().observe_request(
        &route,
        method.as_str(),
        response.status().as_u16(),
        start.elapsed(),
    );
    response
}

/// Turns every error answer that is not yet a problem (axum's 405, the docs' 404, ...) into
/// one, keeping its status and headers; answers of /impact get their `Cache-Status`.
async fn problem_for_every_error(
    State(CachedPaths(cached)): State<CachedPaths>,
    request: Request,
    next: Next,
) -> Response {
    let path = request.uri().path().to_owned();
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if is_problem {
        return response;
    }
    let (mut parts, _) = response.into_parts();
    let problem = match status {
        StatusCode::NOT_FOUND => Problem::not_found(&path),
        StatusCode::METHOD_NOT_ALLOWED => Problem::method_not_allowed(
            parts
                .headers
                .get(header::ALLOW)
                .and_then(|v| v.to_str().ok()),
        ),
        StatusCode::INTERNAL_SERVER_ERROR => Problem::internal(),
        other => for_status(other),
    };
    let fresh = problem.into_response();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.remove(header::CONTENT_ENCODING);
    for (name, value) in fresh.headers() {
        parts.headers.insert(name, value.clone());
    }
    let response = Response::from_parts(parts, fresh.into_body());
    if cached.contains(&path) && !response.headers().contains_key(CACHE_STATUS) {
        return with_cache_status(response, Tier::Miss);
    }
    response
}

/// Compress only answers of known size up to this many bytes (0: none).
#[derive(Clone, Copy)]
struct AtMost(u64);

impl Predicate for AtMost {
    fn should_compress<B>(&self, response: &axum::http::Response<B>) -> bool
    where
        B: axum::body::HttpBody,
    {
        response
            .body()
            .size_hint()
            .exact()
            .is_some_and(|size| size <= self.0)
    }
}

/// The paths of the operations whose every answer carries `Cache-Status`.
#[derive(Clone)]
struct CachedPaths(std::sync::Arc<[String]>);

fn answer_panic(payload: Box<dyn std::any::Any + Send + 'static>) -> Response {
    tracing::error!(panic = panic_message(payload.as_ref()), "handler panicked");
    Problem::internal().into_response()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Settings;
    use axum::body::Body;
    use axum::routing::get;
    use http_body_util::BodyExt;
    use tower::ServiceExt;

    async fn problem_of(response: Response) -> serde_json::Value {
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
        let bytes = response.into_body().collect().await.unwrap().to_bytes();
        serde_json::from_slice(&bytes).unwrap()
    }

    #[tokio::test]
    async fn a_panicking_handler_is_a_generic_500_problem() {
        let state = AppState::new(&Settings::default());
        let router = Router::new().route(
            "/boom",
            get(|| async {
                panic!("secret detail");
                #[allow(unreachable_code)]
                ()
            }),
        );
        let response = with_middleware(router, state)
            .oneshot(Request::get("/boom").body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::INTERNAL_SERVER_ERROR);
        let problem = problem_of(response).await;
        assert_eq!(problem["type"], "urn:head-impact:problem:internal");
        assert!(!problem.to_string().contains("secret detail"));
    }
}
