//! The engine's shared state: the contract under the configured limits, the response cache
//! (and its Redis tier), the metrics and the solver permits. Every entry point (the HTTP
//! service, `head-impact batch`) builds one from [`Settings`] and hands it to the operations
//! of this layer.

use super::budget::Budget;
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
    /// The turn of the chunks of many-item work to wait for a solver permit
    /// ([`Engine::chunk_solver_permit`]).
    chunk_turn: tokio::sync::Mutex<()>,
    /// The whole-request computations that may hold solver permits at once
    /// ([`Engine::whole_request_permit`]).
    whole_requests: Arc<Semaphore>,
    /// The number of solver permits (`solver.max_concurrent`).
    solver_concurrency: usize,
    cache: ResponseCache,
    metrics: Arc<Metrics>,
    /// `server.answer_memory_bytes`.
    answer_memory: Budget,
    /// How streams are bounded (`server.stream_idle_timeout_ms`, the spool).
    streams: StreamSettings,
}

/// How a stream is bounded: its idle timeout and its spool.
#[derive(Debug, Clone)]
pub struct StreamSettings {
    /// Longest a stream may go without progress (`server.stream_idle_timeout_ms`).
    pub idle_timeout: Duration,
    /// Where answer lines are spooled (`server.spool_dir`; empty: the temporary directory).
    pub spool_dir: std::path::PathBuf,
    /// Most bytes one stream spools (`server.spool_max_bytes`; 0: none).
    pub spool_max_bytes: u64,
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
                chunk_turn: tokio::sync::Mutex::new(()),
                whole_requests: Arc::new(Semaphore::new(
                    settings.solver_concurrency().saturating_sub(1).max(1),
                )),
                solver_concurrency: settings.solver_concurrency(),
                cache: ResponseCache::new(settings.cache.max_bytes, settings.cache_ttl())
                    .with_redis(redis),
                metrics,
                answer_memory: Budget::new(settings.server.answer_memory_bytes),
                streams: StreamSettings {
                    idle_timeout: Duration::from_millis(settings.server.stream_idle_timeout_ms),
                    spool_dir: if settings.server.spool_dir.is_empty() {
                        std::env::temp_dir()
                    } else {
                        settings.server.spool_dir.clone().into()
                    },
                    spool_max_bytes: settings.server.spool_max_bytes,
                },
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

    /// The memory budget of answers being built or queued (`server.answer_memory_bytes`).
    pub fn answer_memory(&self) -> &Budget {
        &self.inner.answer_memory
    }

    /// How streams are bounded.
    pub fn streams(&self) -> &StreamSettings {
        &self.inner.streams
    }

    /// A solver permit (`solver.max_concurrent`), waiting for one to be free; it moves into
    /// the blocking task so that it is held while the work really runs.
    ///
    /// # Errors
    /// The semaphore is closed (never, while the engine lives).
    pub async fn solver_permit(&self) -> Result<OwnedSemaphorePermit, tokio::sync::AcquireError> {
        self.inner.solver_permits.clone().acquire_owned().await
    }

    /// A solver permit for one chunk of a batch, sweep, stream or uncertainty study. The
    /// permits are handed out first come, first served, so the chunks of a few streams
    /// queued before a small `/impact` would all be served before it; here the chunks take
    /// turns to queue, one at a time, so that a request that arrives waits for at most the
    /// chunks running and one more, however many streams are waiting.
    ///
    /// # Errors
    /// The semaphore is closed (never, while the engine lives).
    pub async fn chunk_solver_permit(
        &self,
    ) -> Result<OwnedSemaphorePermit, tokio::sync::AcquireError> {
        let _turn = self.inner.chunk_turn.lock().await;
        self.solver_permit().await
    }

    /// A solver permit for a computation that holds one for its whole request (a fit, an
    /// uncertainty study's draws, a root locus, a severity record), after a place among the
    /// `solver.max_concurrent - 1` (at least 1) such computations that may run at once: with
    /// two or more permits one is always left to the short solves of `/impact` and the chunks
    /// of batches, which a few fits of many seconds would otherwise hold up.
    ///
    /// # Errors
    /// The semaphore is closed (never, while the engine lives).
    pub async fn whole_request_permit(
        &self,
    ) -> Result<[OwnedSemaphorePermit; 2], tokio::sync::AcquireError> {
        let place = self.inner.whole_requests.clone().acquire_owned().await?;
        Ok([place, self.solver_permit().await?])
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
