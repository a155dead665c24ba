//! The Redis tier of the response cache (`cache.redis_url`): one Redis shared by every replica
//! behind a load balancer, so that a request solved by one replica is an answer for all of
//! them, behind each replica's own memory cache.
//!
//! Redis is an optimisation here, never a dependency, so that a dead or slow Redis costs the
//! service its sharing and nothing else:
//!
//! - every operation (connecting included) is bounded by `cache.redis_timeout_ms`; a failure or
//!   a timeout counts in `head_impact_redis_errors_total` and the request goes on as a miss;
//! - after [`FAILURES_TO_OPEN`] failures in a row the tier is not tried at all (the circuit is
//!   open, counted in `head_impact_redis_skipped_total`) for a backoff that doubles from
//!   [`FIRST_BACKOFF`] up to [`MAX_BACKOFF`]; then a single probe tries again, and its success
//!   closes the circuit. A dead Redis therefore adds its timeout to a few requests per backoff,
//!   not to every request;
//! - a dropped connection is opened again by the next operation let through (one at a time);
//! - writes run in spawned tasks, at most [`MAX_PENDING_WRITES`] at once (more are skipped), so
//!   no client waits for one; values over [`MAX_VALUE_BYTES`] are not written.
//!
//! Keys are `head-impact:<crate version>:impact:<SHA-256 of the canonical parameter words>`: a
//! new release never serves an older solver's answer. Values are bytes to this tier; what they
//! hold is the cache's business ([`super::cache`]).

use super::metrics::Metrics;
use crate::domain::ImpactCase;
use bytes::Bytes;
use redis::aio::MultiplexedConnection;
use redis::{AsyncConnectionConfig, RedisError};
use sha2::{Digest, Sha256};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;

/// Failures in a row that open the circuit.
pub const FAILURES_TO_OPEN: u32 = 3;
/// How long the circuit first stays open.
pub const FIRST_BACKOFF: Duration = Duration::from_millis(250);
/// The longest the circuit stays open before a probe.
pub const MAX_BACKOFF: Duration = Duration::from_secs(2);
/// Most writes in flight; a write beyond them is skipped.
pub const MAX_PENDING_WRITES: usize = 256;
/// Largest value written: bigger answers (about 20,000 samples and more) stay in memory only,
/// so that no write holds the shared connection longer than a lookup may wait.
pub const MAX_VALUE_BYTES: usize = 1 << 20;
/// Most keys asked for in one MGET (a batch looks its misses up in groups of this many).
const KEYS_PER_MGET: usize = 64;

/// The Redis key of `case` for the release `version`.
pub fn redis_key(version: &str, case: &ImpactCase) -> String {
    let mut hasher = Sha256::new();
    for word in case.key_words() {
        hasher.update(word.to_le_bytes());
    }
    let digest = hasher.finalize();
    let mut key = format!("head-impact:{version}:impact:");
    for byte in digest.iter() {
        key.push_str(&format!("{byte:02x}"));
    }
    key
}

/// Whether an operation may go to Redis now.
enum Admission {
    /// The circuit is closed.
    Go,
    /// The circuit was open and its backoff is over: this operation is the one probe.
    Probe,
    /// The circuit is open (or another operation is probing).
    Skip,
}

/// The circuit breaker: failures in a row, and until when the circuit is open.
#[derive(Debug)]
struct Breaker {
    epoch: Instant,
    failures: AtomicU32,
    /// Times the circuit opened since it was last closed (the backoff doubles each time).
    opened: AtomicU32,
    /// Milliseconds since `epoch` until which the circuit is open.
    open_until_ms: AtomicU64,
    probing: AtomicBool,
}

impl Breaker {
    fn new() -> Self {
        Self {
            epoch: Instant::now(),
            failures: AtomicU32::new(0),
            opened: AtomicU32::new(0),
            open_until_ms: AtomicU64::new(0),
            probing: AtomicBool::new(false),
        }
    }

    fn now_ms(&self) -> u64 {
        u64::try_from(self.epoch.elapsed().as_millis()).unwrap_or(u64::MAX)
    }

    fn admit(&self) -> Admission {
        if self.failures.load(Ordering::Relaxed) < FAILURES_TO_OPEN {
            return Admission::Go;
        }
        if self.now_ms() < self.open_until_ms.load(Ordering::Relaxed) {
            return Admission::Skip;
        }
        match self
            .probing
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
        {
            Ok(_) => Admission::Probe,
            Err(_) => Admission::Skip,
        }
    }

    fn succeeded(&self, probe: bool) {
        self.failures.store(0, Ordering::Relaxed);
        self.opened.store(0, Ordering::Relaxed);
        if probe {
            self.probing.store(false, Ordering::Release);
        }
    }

    fn failed(&self, probe: bool) {
        let failures = self.failures.fetch_add(1, Ordering::Relaxed) + 1;
        // The circuit opens when the count reaches the threshold, and again when a probe fails;
        // the failures of operations already in flight when it opened do not lengthen it.
        if failures == FAILURES_TO_OPEN || probe {
            let opened = self.opened.fetch_add(1, Ordering::Relaxed);
            let backoff = FIRST_BACKOFF
                .saturating_mul(1 << opened.min(8))
                .min(MAX_BACKOFF);
            let until = self.now_ms() + u64::try_from(backoff.as_millis()).unwrap_or(u64::MAX);
            self.open_until_ms.store(until, Ordering::Relaxed);
            tracing::warn!(
                backoff_ms = backoff.as_millis() as u64,
                "Redis failed {failures} times in a row: not tried until the backoff is over"
            );
        }
        if probe {
            self.probing.store(false, Ordering::Release);
        }
    }
}

/// Resets the "connecting" flag however the connecting operation ends (a timeout drops it).
struct Connecting<'a>(&'a AtomicBool);

impl Drop for Connecting<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// The Redis tier: a lazily (re)opened multiplexed connection behind a circuit breaker.
#[derive(Clone)]
pub struct RedisTier {
    inner: Arc<TierInner>,
}

struct TierInner {
    client: redis::Client,
    timeout: Duration,
    /// Expiry of written values (`cache.ttl_seconds`), if any.
    ttl: Option<Duration>,
    version: &'static str,
    connection: RwLock<Option<MultiplexedConnection>>,
    connecting: AtomicBool,
    breaker: Breaker,
    writes: Arc<Semaphore>,
    metrics: Arc<Metrics>,
}

impl std::fmt::Debug for RedisTier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RedisTier")
            .field("timeout", &self.inner.timeout)
            .finish_non_exhaustive()
    }
}

impl RedisTier {
    /// A tier for the Redis at `url`; nothing is connected until the first operation.
    ///
    /// # Errors
    /// The URL is not one the client can use (the configuration checks this first).
    pub fn new(
        url: &str,
        timeout: Duration,
        ttl: Option<Duration>,
        metrics: Arc<Metrics>,
    ) -> Result<Self, RedisError> {
        Ok(Self {
            inner: Arc::new(TierInner {
                client: redis::Client::open(url)?,
                timeout,
                ttl,
                version: env!("CARGO_PKG_VERSION"),
                connection: RwLock::new(None),
                connecting: AtomicBool::new(false),
                breaker: Breaker::new(),
                writes: Arc::new(Semaphore::new(MAX_PENDING_WRITES)),
                metrics,
            }),
        })
    }

    /// The Redis key of `case`.
    pub fn key(&self, case: &ImpactCase) -> String {
        redis_key(self.inner.version, case)
    }

    /// The stored value of `case`, if Redis has one and answers in time (a miss is counted
    /// here; the caller says with [`RedisTier::found`] whether the value was usable).
    pub async fn get(&self, case: &ImpactCase) -> Option<Bytes> {
        let key = self.key(case);
        let value = self
            .inner
            .run(move |mut connection| async move {
                redis::cmd("GET")
                    .arg(key)
                    .query_async::<Option<Vec<u8>>>(&mut connection)
                    .await
            })
            .await?;
        self.inner.present(value)
    }

    /// The stored values of `cases`, in order (`None` for each one Redis has not, or could
    /// not give in time), as [`RedisTier::get`].
    pub async fn get_many(&self, cases: &[&ImpactCase]) -> Vec<Option<Bytes>> {
        let mut answers = Vec::with_capacity(cases.len());
        for group in cases.chunks(KEYS_PER_MGET) {
            let keys: Vec<String> = group.iter().map(|case| self.key(case)).collect();
            let values = self
                .inner
                .run(move |mut connection| async move {
                    redis::cmd("MGET")
                        .arg(keys)
                        .query_async::<Vec<Option<Vec<u8>>>>(&mut connection)
                        .await
                })
                .await;
            match values {
                Some(values) if values.len() == group.len() => {
                    answers.extend(values.into_iter().map(|v| self.inner.present(v)));
                }
                _ => answers.extend(group.iter().map(|_| None)),
            }
        }
        answers
    }

    /// Counts a value [`RedisTier::get`] returned: a hit if the cache could use it, an error
    /// if not (a value this release did not write).
    pub fn found(&self, usable: bool) {
        if usable {
            self.inner.metrics.redis_hit();
        } else {
            tracing::warn!("a Redis value of this release's key space is not an answer");
            self.inner.metrics.redis_error();
        }
    }

    /// Writes `value` for `case` in a spawned task (skipped when [`MAX_PENDING_WRITES`] are
    /// in flight, the value is over [`MAX_VALUE_BYTES`] or the circuit is open); the caller
    /// does not wait. `value` is not made when no write may start.
    pub fn put(&self, case: &ImpactCase, value: impl FnOnce() -> Vec<u8>) {
        let Ok(permit) = self.inner.writes.clone().try_acquire_owned() else {
            self.inner.metrics.redis_skipped();
            return;
        };
        let (key, value) = (self.key(case), value());
        if value.len() > MAX_VALUE_BYTES {
            self.inner.metrics.redis_skipped();
            return;
        }
        let inner = self.inner.clone();
        tokio::spawn(async move {
            let _permit = permit;
            let ttl = inner.ttl;
            inner
                .run(move |mut connection| async move {
                    let mut set = redis::cmd("SET");
                    set.arg(key).arg(value);
                    if let Some(ttl) = ttl {
                        set.arg("EX").arg(ttl.as_secs().max(1));
                    }
                    set.query_async::<()>(&mut connection).await
                })
                .await;
        });
    }
}

impl TierInner {
    /// Counts a lookup that found nothing; the value of one that did.
    fn present(&self, value: Option<Vec<u8>>) -> Option<Bytes> {
        if value.is_none() {
            self.metrics.redis_miss();
        }
        value.map(Bytes::from)
    }

    /// Runs `operation` on the connection, within the timeout and through the breaker; `None`
    /// when it was skipped, failed or timed out.
    async fn run<T, F, Fut>(&self, operation: F) -> Option<T>
    where
        F: FnOnce(MultiplexedConnection) -> Fut,
        Fut: std::future::Future<Output = redis::RedisResult<T>>,
    {
        let probe = match self.breaker.admit() {
            Admission::Go => false,
            Admission::Probe => true,
            Admission::Skip => {
                self.metrics.redis_skipped();
                return None;
            }
        };
        let attempt = tokio::time::timeout(self.timeout, async {
            match self.connection().await? {
                Some(connection) => operation(connection).await.map(Some),
                None => Ok(None),
            }
        })
        .await;
        match attempt {
            Ok(Ok(Some(value))) => {
                self.breaker.succeeded(probe);
                Some(value)
            }
            Ok(Ok(None)) => {
                // Another operation is connecting: this one goes on without Redis.
                if probe {
                    self.breaker.probing.store(false, Ordering::Release);
                }
                self.metrics.redis_skipped();
                None
            }
            Ok(Err(e)) => {
                tracing::debug!(error = %e, "Redis operation failed");
                if e.is_io_error() || e.is_connection_dropped() || e.is_unrecoverable_error() {
                    // The next operation opens a new connection.
                    *self.connection.write().unwrap_or_else(|e| e.into_inner()) = None;
                }
                self.metrics.redis_error();
                self.breaker.failed(probe);
                None
            }
            Err(_) => {
                tracing::debug!(
                    timeout_ms = self.timeout.as_millis() as u64,
                    "Redis operation timed out"
                );
                self.metrics.redis_error();
                self.breaker.failed(probe);
                None
            }
        }
    }

    /// The open connection, or a new one; `None` while another operation is connecting.
    async fn connection(&self) -> redis::RedisResult<Option<MultiplexedConnection>> {
        if let Some(connection) = self
            .connection
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
        {
            return Ok(Some(connection));
        }
        if self
            .connecting
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
            .is_err()
        {
            return Ok(None);
        }
        let _connecting = Connecting(&self.connecting);
        let config = AsyncConnectionConfig::new()
            .set_connection_timeout(self.timeout)
            .set_response_timeout(self.timeout);
        let connection = self
            .client
            .get_multiplexed_async_connection_with_config(&config)
            .await?;
        *self.connection.write().unwrap_or_else(|e| e.into_inner()) = Some(connection.clone());
        tracing::info!("connected to Redis");
        Ok(Some(connection))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::Request;
    use crate::contract::{Contract, ImpactRequest, Limits};

    fn case(body: &str) -> ImpactCase {
        let contract = Contract::new(Limits::default());
        ImpactRequest::from_json_slice(body.as_bytes(), &contract.validator).unwrap()
    }

    /// Case 0 of the reference file, compact JSON.
    fn reference_body() -> String {
        let cases: serde_json::Value =
            serde_json::from_str(include_str!("../../tests/data/impact_cases.json")).unwrap();
        cases["cases"][0]["request"].to_string()
    }

    #[test]
    fn the_key_is_the_parameter_set_and_the_release() {
        let body = reference_body();
        let a = case(&body);
        let mut request: serde_json::Value = serde_json::from_str(&body).unwrap();
        // Equal by value: the same key.
        request["head"]["density"] = serde_json::json!(1.9e3);
        request["head"]["velocity"] = serde_json::json!(-0.0);
        let same = case(&request.to_string());
        request["impactor"]["velocity"] = serde_json::json!(3.000001);
        let other = case(&request.to_string());
        let mut request: serde_json::Value = serde_json::from_str(&body).unwrap();
        request["output"] = serde_json::json!({ "times": [1e-7] });
        let times = case(&request.to_string());
        let key = redis_key("0.1.0", &a);
        assert_eq!(key, redis_key("0.1.0", &same));
        assert!(key.starts_with("head-impact:0.1.0:impact:"), "{key}");
        assert_eq!(key.len(), "head-impact:0.1.0:impact:".len() + 64);
        assert_ne!(key, redis_key("0.1.0", &other));
        assert_ne!(key, redis_key("0.1.0", &times));
        // Another release: the same parameters, another key.
        assert_ne!(key, redis_key("0.1.1", &a));
        assert_eq!(
            redis_key("0.1.1", &a).rsplit(':').next(),
            key.rsplit(':').next()
        );
    }

    #[test]
    fn the_circuit_opens_after_failures_in_a_row_and_lets_one_probe_through() {
        let breaker = Breaker::new();
        for _ in 0..FAILURES_TO_OPEN - 1 {
            breaker.failed(false);
            assert!(matches!(breaker.admit(), Admission::Go));
        }
        breaker.failed(false);
        assert!(matches!(breaker.admit(), Admission::Skip));
        // The backoff over: one probe, the others still skip.
        breaker.open_until_ms.store(0, Ordering::Relaxed);
        assert!(matches!(breaker.admit(), Admission::Probe));
        assert!(matches!(breaker.admit(), Admission::Skip));
        // A failed probe opens it again, for twice as long.
        breaker.failed(true);
        let open_for = breaker.open_until_ms.load(Ordering::Relaxed) - breaker.now_ms();
        assert!(open_for > FIRST_BACKOFF.as_millis() as u64, "{open_for}");
        assert!(matches!(breaker.admit(), Admission::Skip));
        breaker.open_until_ms.store(0, Ordering::Relaxed);
        assert!(matches!(breaker.admit(), Admission::Probe));
        breaker.succeeded(true);
        assert!(matches!(breaker.admit(), Admission::Go));
    }
}
