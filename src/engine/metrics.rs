//! The service's metrics: a [`prometheus_client`] registry written in the Prometheus text
//! format (version 0.0.4), which `GET /metrics` exposes.
//!
//! The hot path is atomics only: counters are `prometheus_client` counters, and the latency
//! histograms are atomic ([`super::histogram`]). The per-request series (labelled by the
//! caller's route template, method and status) live in one map under a read-write lock: a
//! request takes the read lock, and the write lock only the first time its labels are seen.
//! Every label set is bounded: routes are templates, methods other than the nine standard ones
//! are all `other` ([`method_label`]), statuses are three digits.

use super::histogram::{AtomicHistogram, SharedHistogram};
use super::process::ProcessCollector;
use prometheus_client::encoding::{prometheus_text, EncodeLabelSet, EncodeMetric, MetricEncoder};
use prometheus_client::metrics::counter::{ConstCounter, Counter};
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::info::Info;
use prometheus_client::metrics::MetricType;
use prometheus_client::registry::Registry;
use std::hash::{Hash, Hasher, RandomState};
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, RwLock};
use std::time::Duration;

/// Key of the per-request series: route template, method, status.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct RequestKey {
    route: String,
    method: String,
    status: u16,
}

impl Hash for RequestKey {
    fn hash<H: Hasher>(&self, state: &mut H) {
        RequestProbe(&self.route, &self.method, self.status).hash(state);
    }
}

/// A borrowed [`RequestKey`] to look a series up without allocating.
struct RequestProbe<'a>(&'a str, &'a str, u16);

impl Hash for RequestProbe<'_> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.hash(state);
        self.1.hash(state);
        self.2.hash(state);
    }
}

impl hashbrown::Equivalent<RequestKey> for RequestProbe<'_> {
    fn equivalent(&self, key: &RequestKey) -> bool {
        self.0 == key.route && self.1 == key.method && self.2 == key.status
    }
}

impl RequestKey {
    fn labels(&self) -> impl EncodeLabelSet + '_ {
        (
            [
                ("route", self.route.as_str()),
                ("method", self.method.as_str()),
            ],
            [("status", self.status)],
        )
    }
}

/// The methods that keep their own `method` label; every other one is `other`.
const KNOWN_METHODS: [&str; 9] = [
    "GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS", "PATCH", "TRACE", "CONNECT",
];

/// The `method` label of a request: its method if it is one of [`KNOWN_METHODS`], else
/// `other`. A client chooses the method, so the label set stays bounded only this way.
pub fn method_label(method: &str) -> &str {
    KNOWN_METHODS
        .into_iter()
        .find(|&known| known == method)
        .unwrap_or("other")
}

/// Every per-request series: its latency histogram, whose count is also the request counter.
#[derive(Debug, Default)]
struct RequestSeries {
    map: RwLock<hashbrown::HashMap<RequestKey, AtomicHistogram, RandomState>>,
}

impl RequestSeries {
    fn observe(&self, route: &str, method: &str, status: u16, seconds: f64) {
        let probe = RequestProbe(route, method, status);
        {
            let map = self.map.read().unwrap_or_else(|e| e.into_inner());
            if let Some(series) = map.get(&probe) {
                series.observe(seconds);
                return;
            }
        }
        let key = RequestKey {
            route: route.to_owned(),
            method: method.to_owned(),
            status,
        };
        let mut map = self.map.write().unwrap_or_else(|e| e.into_inner());
        map.entry(key).or_default().observe(seconds);
    }

    /// Encodes every series, in the order of their keys, as counters (`counts`) or histograms.
    fn encode(&self, mut encoder: MetricEncoder, counts: bool) -> Result<(), std::fmt::Error> {
        let map = self.map.read().unwrap_or_else(|e| e.into_inner());
        let mut series: Vec<_> = map.iter().collect();
        series.sort_unstable_by(|a, b| a.0.cmp(b.0));
        for (key, histogram) in series {
            let labels = key.labels();
            let family = encoder.encode_family(&labels)?;
            if counts {
                ConstCounter::new(histogram.count()).encode(family)?;
            } else {
                histogram.encode_into(family)?;
            }
        }
        Ok(())
    }
}

/// One view of [`RequestSeries`] for the registry: the request counter, or the histogram.
#[derive(Debug)]
struct Requests {
    series: Arc<RequestSeries>,
    counts: bool,
}

impl EncodeMetric for Requests {
    fn encode(&self, encoder: MetricEncoder) -> Result<(), std::fmt::Error> {
        self.series.encode(encoder, self.counts)
    }

    fn metric_type(&self) -> MetricType {
        if self.counts {
            MetricType::Counter
        } else {
            MetricType::Histogram
        }
    }
}

/// A gauge of a figure read at scrape time.
type ScrapeGauge = Gauge<u64, AtomicU64>;

/// Every metric of one running service.
#[derive(Debug)]
pub struct Metrics {
    registry: Registry,
    requests: Arc<RequestSeries>,
    cache_hits: Counter,
    cache_misses: Counter,
    solver_runs: Counter,
    solver_refusals: Counter,
    solver_failures: Counter,
    solver_seconds: SharedHistogram,
    overloaded: Counter,
    connections_refused: Counter,
    timeouts: Counter,
    cache_entries: ScrapeGauge,
    cache_weighted_bytes: ScrapeGauge,
    cache_capacity_bytes: ScrapeGauge,
    requests_in_flight: ScrapeGauge,
    solver_permits_in_use: ScrapeGauge,
    runtime_tasks_alive: ScrapeGauge,
    log_lines_dropped: Counter,
    redis_hits: Counter,
    redis_misses: Counter,
    redis_errors: Counter,
    redis_skipped: Counter,
}

/// Cache figures read at scrape time.
#[derive(Debug, Clone, Copy, Default)]
pub struct CacheGauges {
    pub entries: u64,
    pub weighted_bytes: u64,
    pub capacity_bytes: u64,
}

/// Load figures read at scrape time: what is in flight now.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadGauges {
    /// POST requests being handled, counted against server.max_in_flight.
    pub requests_in_flight: u64,
    /// Solver permits held (solves, severity evaluations, batch chunks running or waiting to
    /// finish on the blocking pool).
    pub solver_permits_in_use: u64,
    /// Tasks alive on the async runtime (connections, requests, the server itself).
    pub runtime_tasks_alive: u64,
    /// Log lines dropped so far because the log sink did not keep up.
    pub log_lines_dropped: u64,
}

impl Default for Metrics {
    /// Every series at zero, registered in the order of the exposition. The registry adds
    /// `_total` to counter names and a full stop to help texts.
    fn default() -> Self {
        let mut registry = Registry::default();
        let requests = Arc::new(RequestSeries::default());
        registry.register(
            "head_impact_http_requests",
            "HTTP requests answered, by route template, method and status",
            Requests {
                series: requests.clone(),
                counts: true,
            },
        );
        registry.register(
            "head_impact_http_request_duration_seconds",
            "Time from request to response head, by route template, method and status",
            Requests {
                series: requests.clone(),
                counts: false,
            },
        );
        let mut counter = |name: &str, help: &str| {
            let c = Counter::default();
            registry.register(name, help, c.clone());
            c
        };
        let cache_hits = counter(
            "head_impact_cache_hits",
            "Answers served from the response cache: POST /impact, and each item of /impact/batch and point of /impact/sweep",
        );
        let cache_misses = counter(
            "head_impact_cache_misses",
            "Requests not found in the response cache: POST /impact, and each item of /impact/batch and point of /impact/sweep",
        );
        let mut gauge = |name: &str, help: &str| {
            let g = ScrapeGauge::default();
            registry.register(name, help, g.clone());
            g
        };
        let cache_entries = gauge("head_impact_cache_entries", "Entries in the response cache");
        let cache_weighted_bytes = gauge(
            "head_impact_cache_weighted_bytes",
            "Bytes the response cache holds (bodies and keys)",
        );
        let cache_capacity_bytes = gauge(
            "head_impact_cache_capacity_bytes",
            "Memory budget of the response cache",
        );
        let requests_in_flight = gauge(
            "head_impact_requests_in_flight",
            "POST requests being handled now (limit server.max_in_flight)",
        );
        let solver_permits_in_use = gauge(
            "head_impact_solver_permits_in_use",
            "Solver permits held now (limit solver.max_concurrent)",
        );
        let runtime_tasks_alive = gauge(
            "head_impact_runtime_tasks_alive",
            "Tasks alive on the async runtime now (connections and requests included)",
        );
        let mut counter = |name: &str, help: &str| {
            let c = Counter::default();
            registry.register(name, help, c.clone());
            c
        };
        let solver_runs = counter("head_impact_solver_runs", "Solves started");
        let log_lines_dropped = counter(
            "head_impact_log_lines_dropped",
            "Log lines dropped because the log sink did not keep up",
        );
        let solver_refusals = counter(
            "head_impact_solver_refusals",
            "Solves that declined to answer (422)",
        );
        let solver_failures = counter("head_impact_solver_failures", "Solves that panicked (500)");
        let solver_seconds = SharedHistogram::default();
        registry.register(
            "head_impact_solver_duration_seconds",
            "Time spent in the solver per solve",
            solver_seconds.clone(),
        );
        let mut counter = |name: &str, help: &str| {
            let c = Counter::default();
            registry.register(name, help, c.clone());
            c
        };
        let overloaded = counter("head_impact_overloaded", "POST requests shed with 503");
        let connections_refused = counter(
            "head_impact_connections_refused",
            "Connections closed on arrival because server.max_connections were open",
        );
        let timeouts = counter(
            "head_impact_timeouts",
            "POST requests answered 408 after the request timeout",
        );
        let redis_hits = counter(
            "head_impact_redis_hits",
            "Lookups answered by the Redis tier (cache.redis_url); each is also a head_impact_cache_hits_total",
        );
        let redis_misses = counter(
            "head_impact_redis_misses",
            "Lookups the Redis tier had no answer for",
        );
        let redis_errors = counter(
            "head_impact_redis_errors",
            "Redis operations that failed or timed out (cache.redis_timeout_ms); the request went on without Redis",
        );
        let redis_skipped = counter(
            "head_impact_redis_skipped",
            "Redis operations not tried: circuit open after failures in a row, reconnect under way, too many writes in flight, or a value over 1 MiB",
        );
        registry.register(
            "head_impact_build",
            "The running build: its crate version",
            Info::new([("version", env!("CARGO_PKG_VERSION"))]),
        );
        registry.register_collector(Box::new(ProcessCollector));
        Metrics {
            registry,
            requests,
            cache_hits,
            cache_misses,
            solver_runs,
            solver_refusals,
            solver_failures,
            solver_seconds,
            overloaded,
            connections_refused,
            timeouts,
            cache_entries,
            cache_weighted_bytes,
            cache_capacity_bytes,
            requests_in_flight,
            solver_permits_in_use,
            runtime_tasks_alive,
            log_lines_dropped,
            redis_hits,
            redis_misses,
            redis_errors,
            redis_skipped,
        }
    }
}

impl Metrics {
    /// Records one answered request. A method other than the nine of RFC 9110 and RFC 5789
    /// is counted as `other` ([`method_label`]), so that made-up methods add no series.
    pub fn observe_request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        self.requests
            .observe(route, method_label(method), status, elapsed.as_secs_f64());
    }

    /// A cache hit of POST /impact.
    pub fn cache_hit(&self) {
        self.cache_hits.inc();
    }

    /// A cache miss of POST /impact.
    pub fn cache_miss(&self) {
        self.cache_misses.inc();
    }

    /// A lookup answered by Redis.
    pub fn redis_hit(&self) {
        self.redis_hits.inc();
    }

    /// A lookup Redis had no answer for.
    pub fn redis_miss(&self) {
        self.redis_misses.inc();
    }

    /// A Redis operation that failed or timed out.
    pub fn redis_error(&self) {
        self.redis_errors.inc();
    }

    /// A Redis operation not tried (circuit open, reconnect under way, writes full).
    pub fn redis_skipped(&self) {
        self.redis_skipped.inc();
    }

    /// A solve starts.
    pub fn solver_started(&self) {
        self.solver_runs.inc();
    }

    /// A solve returned after `elapsed`; `answered` is false when the solver declined.
    pub fn solver_finished(&self, elapsed: Duration, answered: bool) {
        if !answered {
            self.solver_refusals.inc();
        }
        self.solver_seconds.0.observe(elapsed.as_secs_f64());
    }

    /// A solve panicked or its task was lost.
    pub fn solver_failed(&self) {
        self.solver_failures.inc();
    }

    /// A request shed with 503.
    pub fn overloaded(&self) {
        self.overloaded.inc();
    }

    /// A connection closed on arrival (server.max_connections were open).
    pub fn connection_refused(&self) {
        self.connections_refused.inc();
    }

    /// A request that hit the timeout.
    pub fn timed_out(&self) {
        self.timeouts.inc();
    }

    /// Solves started so far.
    pub fn solver_runs(&self) -> u64 {
        self.solver_runs.get()
    }

    /// The text exposition (Prometheus text format 0.0.4: `text/plain; version=0.0.4`), with the figures
    /// read at scrape time and the process's own (`process_*`, from `/proc/self` on Linux).
    pub fn render(&self, cache: CacheGauges, now: LoadGauges) -> String {
        self.cache_entries.set(cache.entries);
        self.cache_weighted_bytes.set(cache.weighted_bytes);
        self.cache_capacity_bytes.set(cache.capacity_bytes);
        self.requests_in_flight.set(now.requests_in_flight);
        self.solver_permits_in_use.set(now.solver_permits_in_use);
        self.runtime_tasks_alive.set(now.runtime_tasks_alive);
        // A count kept by the log writer: the counter catches up to it.
        let dropped = now.log_lines_dropped;
        self.log_lines_dropped
            .inc_by(dropped.saturating_sub(self.log_lines_dropped.get()));
        let mut out = String::with_capacity(8192);
        // Writing to a String cannot fail, and every metric above encodes without error.
        let _ = prometheus_text::encode(&mut out, &self.registry);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn made_up_methods_share_the_other_label() {
        let m = Metrics::default();
        m.observe_request("/health", "GET", 200, Duration::from_millis(1));
        m.observe_request("/health", "BREW", 405, Duration::from_millis(1));
        m.observe_request(
            "/health",
            &"X".repeat(30_000),
            405,
            Duration::from_millis(1),
        );
        m.observe_request("/health", "get", 405, Duration::from_millis(1));
        let text = m.render(CacheGauges::default(), LoadGauges::default());
        assert!(text.contains(
            "head_impact_http_requests_total{route=\"/health\",method=\"other\",status=\"405\"} 3"
        ));
        assert!(text.contains("method=\"GET\""));
        assert!(!text.contains("BREW") && !text.contains("XXXX") && !text.contains("\"get\""));
    }

    #[test]
    fn histogram_buckets_are_cumulative() {
        let m = Metrics::default();
        m.observe_request("/health", "GET", 200, Duration::from_micros(20));
        m.observe_request("/health", "GET", 200, Duration::from_secs(20));
        let text = m.render(CacheGauges::default(), LoadGauges::default());
        assert!(text.contains(
            "head_impact_http_requests_total{route=\"/health\",method=\"GET\",status=\"200\"} 2"
        ));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"1e-05\"} 0"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"2.5e-05\"} 1"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"10\"} 1"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"+Inf\"} 2"));
        assert!(text.contains("head_impact_http_request_duration_seconds_count{route=\"/health\",method=\"GET\",status=\"200\"} 2"));
    }

    #[test]
    fn names_types_and_help_are_those_of_the_text_format() {
        let m = Metrics::default();
        m.cache_hit();
        m.solver_started();
        m.solver_finished(Duration::from_millis(3), false);
        m.observe_request("/b", "POST", 200, Duration::from_millis(1));
        m.observe_request("/a", "POST", 422, Duration::from_millis(1));
        m.observe_request("/a", "GET", 200, Duration::from_millis(1));
        let text = m.render(
            CacheGauges {
                entries: 3,
                weighted_bytes: 4,
                capacity_bytes: 5,
            },
            LoadGauges {
                requests_in_flight: 6,
                solver_permits_in_use: 7,
                runtime_tasks_alive: 8,
                log_lines_dropped: 0,
            },
        );
        for line in [
            "# HELP head_impact_http_requests_total HTTP requests answered, by route template, method and status.",
            "# TYPE head_impact_http_requests_total counter",
            "# TYPE head_impact_http_request_duration_seconds histogram",
            "# HELP head_impact_cache_hits_total Answers served from the response cache: POST /impact, and each item of /impact/batch and point of /impact/sweep.",
            "# TYPE head_impact_cache_hits_total counter",
            "head_impact_cache_hits_total 1",
            "head_impact_cache_misses_total 0",
            "# TYPE head_impact_cache_entries gauge",
            "head_impact_cache_entries 3",
            "head_impact_cache_weighted_bytes 4",
            "head_impact_cache_capacity_bytes 5",
            "head_impact_requests_in_flight 6",
            "head_impact_solver_permits_in_use 7",
            "head_impact_runtime_tasks_alive 8",
            "head_impact_solver_runs_total 1",
            "head_impact_solver_refusals_total 1",
            "head_impact_solver_failures_total 0",
            "head_impact_solver_duration_seconds_bucket{le=\"0.005\"} 1",
            "head_impact_solver_duration_seconds_count 1",
            "head_impact_overloaded_total 0",
            "head_impact_timeouts_total 0",
            "head_impact_redis_hits_total 0",
            "head_impact_redis_errors_total 0",
            "# TYPE head_impact_build_info gauge",
            &format!("head_impact_build_info{{version=\"{}\"}} 1", env!("CARGO_PKG_VERSION")),
        ] {
            assert!(text.lines().any(|l| l == line), "no line {line:?} in\n{text}");
        }
        // No OpenMetrics trailer, no doubled suffix or full stop.
        assert!(!text.contains("# EOF") && !text.contains("_total_total") && !text.contains(".."));
        // Series in the order of their keys, as before.
        let order: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("head_impact_http_requests_total{"))
            .collect();
        assert_eq!(
            order,
            [
                "head_impact_http_requests_total{route=\"/a\",method=\"GET\",status=\"200\"} 1",
                "head_impact_http_requests_total{route=\"/a\",method=\"POST\",status=\"422\"} 1",
                "head_impact_http_requests_total{route=\"/b\",method=\"POST\",status=\"200\"} 1",
            ]
        );
    }

    #[test]
    fn the_crate_writes_the_format_the_route_announces() {
        // GET /metrics answers with this content type (src/api/routes.rs).
        assert_eq!(
            prometheus_text::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8"
        );
    }

    #[test]
    fn label_values_are_escaped() {
        let m = Metrics::default();
        m.observe_request("/a\"b\\c", "GET", 200, Duration::from_millis(1));
        let text = m.render(CacheGauges::default(), LoadGauges::default());
        assert!(
            text.contains(r#"{route="/a\"b\\c",method="GET",status="200"} 1"#),
            "{text}"
        );
    }

    #[test]
    fn concurrent_observations_are_all_counted() {
        let m = Arc::new(Metrics::default());
        let threads: Vec<_> = (0..4)
            .map(|i| {
                let m = m.clone();
                std::thread::spawn(move || {
                    for n in 0..1000 {
                        let status = if n % 2 == 0 { 200 } else { 400 + i };
                        m.observe_request("/impact", "POST", status, Duration::from_micros(n));
                        m.solver_finished(Duration::from_micros(n), true);
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        let text = m.render(CacheGauges::default(), LoadGauges::default());
        let value = |series: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(series)?.strip_prefix(' '))
                .unwrap_or_else(|| panic!("no {series}"))
                .parse::<f64>()
                .unwrap()
        };
        let ok = r#"{route="/impact",method="POST",status="200"}"#;
        assert_eq!(
            value(&format!("head_impact_http_requests_total{ok}")),
            2000.0
        );
        assert_eq!(value("head_impact_solver_duration_seconds_count"), 4000.0);
        // Sum of 0..1000 µs, four times.
        let sum = value("head_impact_solver_duration_seconds_sum");
        assert!((sum - 4.0 * 0.4995).abs() < 1e-9, "{sum}");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn process_metrics_are_read_from_proc() {
        let text = Metrics::default().render(CacheGauges::default(), LoadGauges::default());
        for (name, kind) in [
            ("process_cpu_seconds_total", "counter"),
            ("process_resident_memory_bytes", "gauge"),
            ("process_open_fds", "gauge"),
            ("process_max_fds", "gauge"),
            ("process_start_time_seconds", "gauge"),
            ("process_threads", "gauge"),
        ] {
            assert!(
                text.contains(&format!("# TYPE {name} {kind}\n")),
                "{name}: {text}"
            );
            let value: f64 = text
                .lines()
                .find_map(|l| l.strip_prefix(name)?.strip_prefix(' '))
                .unwrap_or_else(|| panic!("no {name}"))
                .parse()
                .unwrap();
            // CPU time counts whole ticks of 10 ms: a young process may have none yet.
            assert!(
                value > 0.0 || (name == "process_cpu_seconds_total" && value == 0.0),
                "{name} {value}"
            );
        }
        let start = text
            .lines()
            .find_map(|l| l.strip_prefix("process_start_time_seconds "))
            .unwrap()
            .parse::<f64>()
            .unwrap();
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        assert!(
            start <= now + 1.0 && start > now - 86_400.0 * 365.0,
            "{start}"
        );
    }
}
