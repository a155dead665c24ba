//! The HTTP service: `POST /impact`, `POST /impact/batch`, `POST /impact/sweep`,
//! `POST /severity`, `POST /roots`, `POST /root-locus`, `GET /` (the page), `GET /health`,
//! `GET /metrics`, `GET /openapi.json`, `GET /docs`.
//!
//! [`app`] builds the router from an [`AppState`]; [`Application`] binds it to a socket and
//! serves it until a shutdown signal, letting requests in flight finish.

pub mod batch;
pub mod cache;
pub mod locus;
pub mod metrics;
pub mod negotiate;
pub mod openapi;
pub mod page;
pub mod problem;
pub mod represent;
pub mod roots;
pub mod routes;
pub mod schema;

use crate::config::{LogFormat, LogSettings, Settings};
use crate::model::{ImpactRequest, Limits};
use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, HeaderName, HeaderValue, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use bytes::Bytes;
use problem::{Problem, PROBLEM_JSON};
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::predicate::{NotForContentType, Predicate};
use tower_http::compression::{CompressionLayer, DefaultPredicate};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnFailure, DefaultOnResponse, TraceLayer};
use tracing::Level;

pub use cache::ResponseCache;
pub use metrics::Metrics;

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    inner: Arc<Inner>,
}

struct Inner {
    limits: Limits,
    body_limit: usize,
    request_timeout: Duration,
    in_flight: Arc<Semaphore>,
    /// The number of in-flight permits.
    max_in_flight: usize,
    solver_permits: Arc<Semaphore>,
    /// The number of solver permits.
    solver_concurrency: usize,
    /// Most requests in one POST /impact/batch.
    max_batch: usize,
    /// Most points of one POST /impact/sweep.
    max_sweep_points: usize,
    cache: ResponseCache,
    metrics: Arc<Metrics>,
    cors_origins: Vec<String>,
    health: Bytes,
    openapi: Bytes,
}

impl AppState {
    /// Fresh state (empty cache, zeroed metrics) for `settings`.
    pub fn new(settings: &Settings) -> Self {
        let health = serde_json::to_vec(&schema::Health {
            status: "ok",
            version: env!("CARGO_PKG_VERSION"),
        })
        .expect("health serializes");
        Self {
            inner: Arc::new(Inner {
                limits: settings.request_limits(),
                body_limit: settings.server.body_limit_bytes,
                request_timeout: settings.request_timeout(),
                in_flight: Arc::new(Semaphore::new(settings.server.max_in_flight)),
                max_in_flight: settings.server.max_in_flight,
                solver_permits: Arc::new(Semaphore::new(settings.solver_concurrency())),
                solver_concurrency: settings.solver_concurrency(),
                max_batch: settings.limits.max_batch,
                max_sweep_points: settings.limits.max_sweep_points,
                cache: ResponseCache::new(settings.cache.max_bytes, settings.cache_ttl()),
                metrics: Arc::new(Metrics::default()),
                cors_origins: settings.cors.allowed_origins.clone(),
                health: health.into(),
                openapi: openapi::document_json().into(),
            }),
        }
    }

    /// The metrics of this state.
    pub fn metrics(&self) -> &Metrics {
        &self.inner.metrics
    }

    /// What is in flight now.
    fn load_gauges(&self) -> metrics::LoadGauges {
        let held = |limit: usize, semaphore: &Semaphore| {
            limit.saturating_sub(semaphore.available_permits()) as u64
        };
        metrics::LoadGauges {
            requests_in_flight: held(self.inner.max_in_flight, &self.inner.in_flight),
            solver_permits_in_use: held(self.inner.solver_concurrency, &self.inner.solver_permits),
            runtime_tasks_alive: tokio::runtime::Handle::current()
                .metrics()
                .num_alive_tasks() as u64,
        }
    }
}

/// Parses, validates and solves one request body: the exact bytes of a 200 answer of
/// `POST /impact`, or the problem it would answer. This is `head-impact solve`.
///
/// # Errors
/// The [`Problem`] of a malformed (400) or invalid (422) body, or of a solver refusal (422).
pub fn solve_body(body: &[u8], limits: &Limits) -> Result<Vec<u8>, Problem> {
    let request = ImpactRequest::from_json_slice(body, limits)?;
    let response = crate::impact(&request)?;
    serde_json::to_vec(&response).map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the answer");
        Problem::internal()
    })
}

/// The router with every route and middleware.
pub fn app(state: AppState) -> Router {
    let docs = utoipa_swagger_ui::SwaggerUi::new("/docs")
        .config(utoipa_swagger_ui::Config::from("/openapi.json"));
    let router = Router::new()
        .route(
            "/impact",
            post(routes::impact)
                .route_layer(middleware::from_fn_with_state(state.clone(), guard_impact)),
        )
        .route(
            "/impact/batch",
            post(batch::batch)
                .route_layer(middleware::from_fn_with_state(state.clone(), guard_many)),
        )
        .route(
            "/impact/sweep",
            post(batch::sweep)
                .route_layer(middleware::from_fn_with_state(state.clone(), guard_many)),
        )
        .route(
            "/severity",
            post(routes::severity).route_layer(middleware::from_fn_with_state(
                state.clone(),
                guard_severity,
            )),
        )
        .route(
            "/root-locus",
            post(locus::handler).route_layer(middleware::from_fn_with_state(
                state.clone(),
                guard_severity,
            )),
        )
        .route(
            "/roots",
            post(roots::handler).route_layer(middleware::from_fn_with_state(
                state.clone(),
                guard_severity,
            )),
        )
        .route("/", get(page::page))
        .route("/health", get(routes::health))
        .route("/metrics", get(routes::metrics))
        .route("/openapi.json", get(routes::openapi))
        .merge(docs)
        .fallback(routes::not_found)
        .with_state(state.clone());
    with_middleware(router, state)
}

/// Wraps the routes in the service's middleware, innermost first: problem details for every
/// error, gzip, CORS, panic catching, metrics, tracing, request ids.
fn with_middleware(router: Router, state: AppState) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    let cors = cors_layer(&state.inner.cors_origins);
    let mut router = router
        // Innermost first: every error answer becomes a problem before it is compressed.
        .layer(middleware::from_fn(problem_for_every_error))
        // The batch stream is not compressed: an encoder would hold its lines back.
        .layer(CompressionLayer::new().compress_when(
            DefaultPredicate::new().and(NotForContentType::const_new(batch::NDJSON)),
        ));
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
                .on_response(DefaultOnResponse::new().level(Level::INFO))
                .on_failure(DefaultOnFailure::new().level(Level::ERROR)),
        )
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(SetRequestIdLayer::new(request_id, MakeRequestUuid))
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
                HeaderName::from_static(routes::CACHE_STATUS),
                HeaderName::from_static("x-request-id"),
            ]),
    )
}

/// Load shedding and the request timeout of POST /impact; both answers carry `Cache-Status`.
async fn guard_impact(State(state): State<AppState>, request: Request, next: Next) -> Response {
    guard(&state, request, next, true).await
}

/// Load shedding and the request timeout of POST /impact/batch and /impact/sweep (shared with
/// /impact); their handlers set `Cache-Status` themselves.
async fn guard_many(State(state): State<AppState>, request: Request, next: Next) -> Response {
    guard(&state, request, next, false).await
}

/// Load shedding and the request timeout of POST /severity and POST /roots (shared with
/// /impact).
async fn guard_severity(State(state): State<AppState>, request: Request, next: Next) -> Response {
    guard(&state, request, next, false).await
}

async fn guard(state: &AppState, request: Request, next: Next, cache_status: bool) -> Response {
    let mark = |response: Response| {
        if cache_status {
            routes::with_cache_status(response, false)
        } else {
            response
        }
    };
    let Ok(_permit) = state.inner.in_flight.clone().try_acquire_owned() else {
        state.inner.metrics.overloaded();
        return mark(Problem::overloaded().into_response());
    };
    let limit = state.inner.request_timeout;
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => {
            state.inner.metrics.timed_out();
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
    state.inner.metrics.observe_request(
        &route,
        method.as_str(),
        response.status().as_u16(),
        start.elapsed(),
    );
    response
}

/// Turns every error answer that is not yet a problem (axum's 405, the docs' 404, ...) into
/// one, keeping its status and headers; answers of /impact get their `Cache-Status`.
async fn problem_for_every_error(request: Request, next: Next) -> Response {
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
        other => Problem::for_status(other),
    };
    let fresh = problem.into_response();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.remove(header::CONTENT_ENCODING);
    for (name, value) in fresh.headers() {
        parts.headers.insert(name, value.clone());
    }
    let response = Response::from_parts(parts, fresh.into_body());
    if path == "/impact" && !response.headers().contains_key(routes::CACHE_STATUS) {
        return routes::with_cache_status(response, false);
    }
    response
}

fn answer_panic(payload: Box<dyn std::any::Any + Send + 'static>) -> Response {
    tracing::error!(
        panic = routes::panic_message(payload.as_ref()),
        "handler panicked"
    );
    Problem::internal().into_response()
}

/// The server: a bound socket and the router.
pub struct Application {
    listener: tokio::net::TcpListener,
    router: Router,
    local_addr: SocketAddr,
}

impl Application {
    /// Binds `settings.server.bind` (port 0 picks a free port) with fresh state.
    ///
    /// # Errors
    /// The address cannot be bound.
    pub async fn build(settings: &Settings) -> std::io::Result<Self> {
        let listener = tokio::net::TcpListener::bind(settings.server.bind).await?;
        let local_addr = listener.local_addr()?;
        Ok(Self {
            listener,
            router: app(AppState::new(settings)),
            local_addr,
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.local_addr.port()
    }

    /// Serves until SIGTERM or Ctrl-C, then lets requests in flight finish.
    ///
    /// # Errors
    /// The server fails (I/O).
    pub async fn run_until_stopped(self) -> std::io::Result<()> {
        self.run_until(shutdown_signal()).await
    }

    /// Serves until `shutdown` completes, then stops accepting connections and returns once
    /// the requests in flight have been answered.
    ///
    /// # Errors
    /// The server fails (I/O).
    pub async fn run_until(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        tracing::info!(address = %self.local_addr, "listening");
        axum::serve(self.listener, self.router)
            .with_graceful_shutdown(shutdown)
            .await?;
        tracing::info!("stopped");
        Ok(())
    }
}

/// Completes on Ctrl-C or (on Unix) SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(error = %e, "cannot listen for Ctrl-C");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => tracing::info!("Ctrl-C received, finishing requests in flight"),
        () = terminate => tracing::info!("SIGTERM received, finishing requests in flight"),
    }
}

/// Installs the global tracing subscriber for `log` (text or JSON lines on stderr).
///
/// # Errors
/// `log.level` is not a valid filter, or a subscriber is already installed.
pub fn init_tracing(log: &LogSettings) -> anyhow::Result<()> {
    let filter = tracing_subscriber::EnvFilter::builder().parse(&log.level)?;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match log.format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().flatten_event(true).try_init(),
    }
    .map_err(|e| anyhow::anyhow!("cannot install the logger: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::Body;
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

    #[tokio::test]
    async fn a_panicking_solve_is_an_internal_error_and_counted() {
        let state = AppState::new(&Settings::default());
        let result = routes::solve_blocking(&state, || panic!("solver bug")).await;
        let error = result.unwrap_err();
        assert!(error.0.contains("solver bug"), "{error}");
        let text = state.metrics().render(
            metrics::CacheGauges::default(),
            metrics::LoadGauges::default(),
        );
        assert!(text.contains("head_impact_solver_failures_total 1"));
        // The permit came back: another solve can run at once.
        assert_eq!(
            state.inner.solver_permits.available_permits(),
            Settings::default().solver_concurrency()
        );
    }

    #[tokio::test]
    async fn a_solver_refusal_is_a_cached_answer_not_an_error() {
        let state = AppState::new(&Settings::default());
        let answer = routes::solve_blocking(&state, || Err(crate::SolveError::MultipleZero))
            .await
            .unwrap();
        let cache::Answer::Refused(detail) = answer else {
            panic!("a refusal is an answer");
        };
        assert_eq!(detail.as_ref(), crate::SolveError::MultipleZero.to_string());
        let response = Problem::solver_refused(detail.as_ref()).into_response();
        assert_eq!(response.status(), StatusCode::UNPROCESSABLE_ENTITY);
        let problem = problem_of(response).await;
        assert_eq!(problem["type"], "urn:head-impact:problem:solver-refused");
        assert_eq!(
            problem["title"],
            "The solver cannot give a trustworthy answer for these parameters"
        );
    }
}
