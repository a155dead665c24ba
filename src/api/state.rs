//! What the handlers share: the [`Engine`] and what only HTTP needs (the body limit, the
//! request and stream timeouts, the requests in flight, CORS, the prepared `/health` and
//! OpenAPI bodies).

use crate::config::Settings;
use crate::contract::answer::Health;
use crate::contract::Contract;
use crate::engine::metrics::LoadGauges;
use crate::engine::{Engine, Metrics};
use bytes::Bytes;
use std::sync::Arc;
use std::sync::OnceLock;
use std::time::Duration;
use tokio::sync::Semaphore;

/// The `server.max_in_flight` permit of one request, in its extensions: the guard holds it
/// until the answer's head is ready; a handler whose work goes on after that takes it.
#[derive(Clone)]
pub struct InFlight(Arc<std::sync::Mutex<Option<tokio::sync::OwnedSemaphorePermit>>>);

impl InFlight {
    pub(crate) fn new(permit: tokio::sync::OwnedSemaphorePermit) -> Self {
        Self(Arc::new(std::sync::Mutex::new(Some(permit))))
    }

    /// The permit, now the caller's to hold (`None` if already taken).
    pub fn take(&self) -> Option<tokio::sync::OwnedSemaphorePermit> {
        self.0.lock().ok().and_then(|mut held| held.take())
    }
}

/// When the guard took the request, in its extensions: the request timeout runs from here.
#[derive(Debug, Clone, Copy)]
pub struct Started(pub std::time::Instant);

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    engine: Engine,
    pub(crate) inner: Arc<Inner>,
}

pub(crate) struct Inner {
    pub(crate) body_limit: usize,
    pub(crate) request_timeout: Duration,
    /// Bound of a batch streamed in (`server.stream_timeout_ms`).
    pub(crate) stream_timeout: Duration,
    pub(crate) in_flight: Arc<Semaphore>,
    /// The number of in-flight permits.
    pub(crate) max_in_flight: usize,
    pub(crate) cors_origins: Vec<String>,
    /// Largest answer compressed (`server.compression_max_bytes`).
    pub(crate) compression_max_bytes: usize,
    pub(crate) health: Bytes,
    /// The OpenAPI document under this contract's limits, made once ([`super::router::app`]).
    pub(crate) openapi: OnceLock<Bytes>,
}

impl AppState {
    /// Fresh state (a new engine: empty cache, zeroed metrics) for `settings`.
    pub fn new(settings: &Settings) -> Self {
        let health = serde_json::to_vec(&Health {
            status: "ok",
            version: env!("CARGO_PKG_VERSION"),
        })
        .expect("health serializes");
        Self {
            engine: Engine::new(settings),
            inner: Arc::new(Inner {
                body_limit: settings.server.body_limit_bytes,
                request_timeout: settings.request_timeout(),
                stream_timeout: Duration::from_millis(settings.server.stream_timeout_ms),
                in_flight: Arc::new(Semaphore::new(settings.server.max_in_flight)),
                max_in_flight: settings.server.max_in_flight,
                cors_origins: settings.cors.allowed_origins.clone(),
                compression_max_bytes: settings.server.compression_max_bytes,
                health: health.into(),
                openapi: OnceLock::new(),
            }),
        }
    }

    /// The engine every operation runs on.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The metrics of this state.
    pub fn metrics(&self) -> &Metrics {
        self.engine.metrics()
    }

    /// The contract requests are checked against.
    pub fn contract(&self) -> &Contract {
        self.engine.contract()
    }

    /// Most bytes of a request body (`server.body_limit_bytes`).
    pub fn body_limit(&self) -> usize {
        self.inner.body_limit
    }

    /// Bound of one request (`server.request_timeout_ms`): past it the guard answers 408.
    pub fn request_timeout(&self) -> Duration {
        self.inner.request_timeout
    }

    /// Bound of a batch streamed in (`server.stream_timeout_ms`).
    pub fn stream_timeout(&self) -> Duration {
        self.inner.stream_timeout
    }

    /// What is in flight now.
    pub(crate) fn load_gauges(&self) -> LoadGauges {
        let held = self
            .inner
            .max_in_flight
            .saturating_sub(self.inner.in_flight.available_permits());
        self.engine.load_gauges(held as u64)
    }
}
