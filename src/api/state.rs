//! What the handlers share: the contract under the configured limits, the cache, the metrics
//! and the two semaphores (requests in flight, solver permits).

use super::cache::ResponseCache;
use super::metrics::{LoadGauges, Metrics};
use super::redis_tier::RedisTier;
use crate::config::Settings;
use crate::contract::answer::Health;
use crate::contract::Contract;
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

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    pub(crate) inner: Arc<Inner>,
}

pub(crate) struct Inner {
    pub(crate) contract: Contract,
    /// The numeric fields of an /impact request with their units (for the sweep plot).
    pub(crate) numeric_fields: Vec<(String, String)>,
    pub(crate) body_limit: usize,
    pub(crate) request_timeout: Duration,
    /// Bound of a batch streamed in (`server.stream_timeout_ms`).
    pub(crate) stream_timeout: Duration,
    pub(crate) in_flight: Arc<Semaphore>,
    /// The number of in-flight permits.
    pub(crate) max_in_flight: usize,
    pub(crate) solver_permits: Arc<Semaphore>,
    /// The number of solver permits.
    pub(crate) solver_concurrency: usize,
    pub(crate) cache: ResponseCache,
    pub(crate) metrics: Arc<Metrics>,
    pub(crate) cors_origins: Vec<String>,
    pub(crate) health: Bytes,
    /// The OpenAPI document under this contract's limits, made once ([`super::router::app`]).
    pub(crate) openapi: OnceLock<Bytes>,
}

impl AppState {
    /// Fresh state (empty cache, zeroed metrics) for `settings`.
    pub fn new(settings: &Settings) -> Self {
        let limits = settings.request_limits();
        let health = serde_json::to_vec(&Health {
            status: "ok",
            version: env!("CARGO_PKG_VERSION"),
        })
        .expect("health serializes");
        let contract = Contract::new(limits);
        let metrics = Arc::new(Metrics::default());
        let redis = settings.redis_url().and_then(|url| {
            RedisTier::new(
                url,
                settings.redis_timeout(),
                settings.cache_ttl(),
                metrics.clone(),
            )
            .map_err(|e| tracing::error!(error = %e, "cache.redis_url: Redis tier off"))
            .ok()
        });
        Self {
            inner: Arc::new(Inner {
                numeric_fields: contract.numeric_fields(),
                contract,
                body_limit: settings.server.body_limit_bytes,
                request_timeout: settings.request_timeout(),
                stream_timeout: std::time::Duration::from_millis(settings.server.stream_timeout_ms),
                in_flight: Arc::new(Semaphore::new(settings.server.max_in_flight)),
                max_in_flight: settings.server.max_in_flight,
                solver_permits: Arc::new(Semaphore::new(settings.solver_concurrency())),
                solver_concurrency: settings.solver_concurrency(),
                cache: ResponseCache::new(settings.cache.max_bytes, settings.cache_ttl())
                    .with_redis(redis),
                metrics,
                cors_origins: settings.cors.allowed_origins.clone(),
                health: health.into(),
                openapi: OnceLock::new(),
            }),
        }
    }

    /// The metrics of this state.
    pub fn metrics(&self) -> &Metrics {
        &self.inner.metrics
    }

    /// The contract requests are checked against.
    pub fn contract(&self) -> &Contract {
        &self.inner.contract
    }

    /// A solver permit (`solver.max_concurrent`), waiting for one to be free; it moves into
    /// the blocking task so that it is held while the work really runs.
    pub(crate) async fn solver_permit(
        &self,
    ) -> Result<tokio::sync::OwnedSemaphorePermit, tokio::sync::AcquireError> {
        self.inner.solver_permits.clone().acquire_owned().await
    }

    /// What is in flight now.
    pub(crate) fn load_gauges(&self) -> LoadGauges {
        let held = |limit: usize, semaphore: &Semaphore| {
            limit.saturating_sub(semaphore.available_permits()) as u64
        };
        LoadGauges {
            requests_in_flight: held(self.inner.max_in_flight, &self.inner.in_flight),
            solver_permits_in_use: held(self.inner.solver_concurrency, &self.inner.solver_permits),
            runtime_tasks_alive: tokio::runtime::Handle::current()
                .metrics()
                .num_alive_tasks() as u64,
            log_lines_dropped: super::telemetry::dropped_log_lines(),
        }
    }
}
