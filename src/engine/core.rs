//! The engine's shared state: the contract under the configured limits, the response cache
//! (and its Redis tier), the metrics and the solver permits. Every entry point (the HTTP
//! service, `head-impact batch`) builds one from [`Settings`] and hands it to the operations
//! of this layer.

use super::cache::ResponseCache;
use super::metrics::{LoadGauges, Metrics};
use super::redis_tier::RedisTier;
use crate::config::Settings;
use crate::contract::Contract;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// What every operation of one running service shares; cheap to clone.
#[derive(Clone)]
pub struct Engine {
    inner: Arc<Inner>,
}

struct Inner {
    contract: Contract,
    /// The numeric fields of an /impact request with their units (for the sweep plot).
    numeric_fields: Vec<(String, String)>,
    /// Most bytes of one line of a streamed batch (`server.body_limit_bytes`).
    line_limit: usize,
    solver_permits: Arc<Semaphore>,
    /// The number of solver permits (`solver.max_concurrent`).
    solver_concurrency: usize,
    cache: ResponseCache,
    metrics: Arc<Metrics>,
}

impl Engine {
    /// A fresh engine (empty cache, zeroed metrics) for `settings`, with the Redis tier when
    /// `cache.redis_url` is set (logged and left off if the URL is unusable).
    pub fn new(settings: &Settings) -> Self {
        let contract = Contract::new(settings.request_limits());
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
                line_limit: settings.server.body_limit_bytes,
                solver_permits: Arc::new(Semaphore::new(settings.solver_concurrency())),
                solver_concurrency: settings.solver_concurrency(),
                cache: ResponseCache::new(settings.cache.max_bytes, settings.cache_ttl())
                    .with_redis(redis),
                metrics,
            }),
        }
    }

    /// The contract requests are checked against.
    pub fn contract(&self) -> &Contract {
        &self.inner.contract
    }

    /// The unit of the numeric request field at `path` (`""` if it has none).
    pub fn unit_of(&self, path: &str) -> &str {
        self.inner
            .numeric_fields
            .iter()
            .find(|(field, _)| field == path)
            .map_or("", |(_, unit)| unit.as_str())
    }

    /// The metrics this engine counts into.
    pub fn metrics(&self) -> &Metrics {
        &self.inner.metrics
    }

    /// The metrics, shared.
    pub(crate) fn metrics_handle(&self) -> Arc<Metrics> {
        self.inner.metrics.clone()
    }

    /// The response cache.
    pub fn cache(&self) -> &ResponseCache {
        &self.inner.cache
    }

    /// Most bytes of one line of a streamed batch.
    pub fn line_limit(&self) -> usize {
        self.inner.line_limit
    }

    /// A solver permit (`solver.max_concurrent`), waiting for one to be free; it moves into
    /// the blocking task so that it is held while the work really runs.
    ///
    /// # Errors
    /// The semaphore is closed (never, while the engine lives).
    pub async fn solver_permit(&self) -> Result<OwnedSemaphorePermit, tokio::sync::AcquireError> {
        self.inner.solver_permits.clone().acquire_owned().await
    }

    /// The number of solver permits (`solver.max_concurrent`).
    pub fn solver_concurrency(&self) -> usize {
        self.inner.solver_concurrency
    }

    /// Solver permits free now.
    pub fn solver_permits_free(&self) -> usize {
        self.inner.solver_permits.available_permits()
    }

    /// What is in flight now, `requests_in_flight` given by the caller (the engine does not
    /// count requests).
    pub fn load_gauges(&self, requests_in_flight: u64) -> LoadGauges {
        let held = self
            .inner
            .solver_concurrency
            .saturating_sub(self.inner.solver_permits.available_permits());
        LoadGauges {
            requests_in_flight,
            solver_permits_in_use: held as u64,
            runtime_tasks_alive: tokio::runtime::Handle::current()
                .metrics()
                .num_alive_tasks() as u64,
            log_lines_dropped: crate::telemetry::dropped_log_lines(),
        }
    }
}

/// The time left before `deadline`, if there is one: `None` waits for ever.
pub type Deadline = Option<tokio::time::Instant>;

/// `future`, or `None` if `deadline` passes first.
pub async fn within<F: std::future::Future>(deadline: Deadline, future: F) -> Option<F::Output> {
    match deadline {
        Some(at) => tokio::time::timeout_at(at, future).await.ok(),
        None => Some(future.await),
    }
}

/// The deadline `timeout` after now, if there is a timeout.
pub fn deadline_after(timeout: Option<Duration>) -> Deadline {
    timeout.map(|t| tokio::time::Instant::now() + t)
}
