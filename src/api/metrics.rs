//! Prometheus metrics: a [`prometheus_client`] registry, exposed in the Prometheus text format
//! (version 0.0.4).
//!
//! The hot path is atomics only: counters are `prometheus_client` counters, and the latency
//! histograms are `AtomicHistogram`s (one `fetch_add` per bucket hit and a compare-and-swap
//! on the sum) rather than `prometheus_client`'s histogram, which takes a mutex per
//! observation. The per-request series live in one map under a read-write lock: a request
//! takes the read lock (the write lock only the first time its route, method and status are
//! seen), as it took the map's mutex before.

use prometheus_client::collector::Collector;
use prometheus_client::encoding::{
    prometheus_text, DescriptorEncoder, EncodeLabelSet, EncodeMetric, MetricEncoder,
};
use prometheus_client::metrics::counter::{ConstCounter, Counter};
use prometheus_client::metrics::gauge::{ConstGauge, Gauge};
use prometheus_client::metrics::info::Info;
use prometheus_client::metrics::MetricType;
use prometheus_client::registry::Registry;
use std::hash::{Hash, Hasher, RandomState};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use std::time::Duration;

/// Upper bounds (s) of the latency histogram buckets, for requests and solves alike.
const BUCKETS: [f64; 19] = [
    1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 0.5,
    1.0, 2.5, 5.0, 10.0,
];

/// A latency histogram of [`BUCKETS`] updated with atomics alone.
///
/// Its count is the sum of its buckets, so `_count` and the `+Inf` bucket always agree; the sum
/// of a scrape may miss an observation whose bucket it already counts.
#[derive(Debug, Default)]
struct AtomicHistogram {
    /// Non-cumulative counts per bucket; the last slot is +Inf.
    counts: [AtomicU64; BUCKETS.len() + 1],
    /// The sum of the observations, as `f64` bits.
    sum_bits: AtomicU64,
}

impl AtomicHistogram {
    fn observe(&self, seconds: f64) {
        let slot = BUCKETS
            .iter()
            .position(|&b| seconds <= b)
            .unwrap_or(BUCKETS.len());
        self.counts[slot].fetch_add(1, Ordering::Relaxed);
        let _ = self
            .sum_bits
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |bits| {
                Some((f64::from_bits(bits) + seconds).to_bits())
            });
    }

    /// (upper bound, non-cumulative count) per bucket, +Inf last.
    fn buckets(&self) -> [(f64, u64); BUCKETS.len() + 1] {
        std::array::from_fn(|i| {
            let bound = BUCKETS.get(i).copied().unwrap_or(f64::INFINITY);
            (bound, self.counts[i].load(Ordering::Relaxed))
        })
    }

    fn count(&self) -> u64 {
        self.counts.iter().map(|c| c.load(Ordering::Relaxed)).sum()
    }

    fn encode_into(&self, mut encoder: MetricEncoder) -> Result<(), std::fmt::Error> {
        let buckets = self.buckets();
        let count = buckets.iter().map(|(_, n)| n).sum();
        let sum = f64::from_bits(self.sum_bits.load(Ordering::Relaxed));
        encoder.encode_histogram::<NoExemplar>(sum, count, &buckets, None)
    }
}

/// The label set of a histogram without exemplars (a type for `encode_histogram`).
type NoExemplar = [(&'static str, &'static str); 0];

/// The solver's histogram, shared by [`Metrics`] and its registry.
#[derive(Debug, Clone, Default)]
struct SharedHistogram(Arc<AtomicHistogram>);

impl EncodeMetric for SharedHistogram {
    fn encode(&self, encoder: MetricEncoder) -> Result<(), std::fmt::Error> {
        self.0.encode_into(encoder)
    }

    fn metric_type(&self) -> MetricType {
        MetricType::Histogram
    }
}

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
    /// Records one answered request.
    pub fn observe_request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        self.requests
            .observe(route, method, status, elapsed.as_secs_f64());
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

/// The standard `process_*` metrics, read from `/proc/self` at each scrape (Linux only; a
/// figure that cannot be read is left out).
#[derive(Debug)]
struct ProcessCollector;

/// Clock ticks per second of `/proc/*/stat`: the kernel's USER_HZ, 100 on every Linux
/// architecture this builds for (Prometheus' Go procfs assumes the same).
const USER_HZ: f64 = 100.0;

/// What one scrape read about the process.
#[derive(Debug, Default, PartialEq)]
struct ProcessFigures {
    cpu_seconds: Option<f64>,
    resident_memory_bytes: Option<u64>,
    open_fds: Option<u64>,
    max_fds: Option<u64>,
    start_time_seconds: Option<f64>,
    threads: Option<u64>,
}

impl ProcessFigures {
    fn read() -> Self {
        let read = |path: &str| std::fs::read_to_string(path).ok();
        let stat = read("/proc/self/stat");
        let stat = stat.as_deref().map(parse_stat).unwrap_or_default();
        let boot_time = read("/proc/stat").as_deref().and_then(parse_boot_time);
        ProcessFigures {
            cpu_seconds: stat.cpu_ticks.map(|t| t as f64 / USER_HZ),
            resident_memory_bytes: read("/proc/self/status")
                .as_deref()
                .and_then(parse_resident_bytes),
            open_fds: std::fs::read_dir("/proc/self/fd")
                .ok()
                .map(|d| d.count() as u64),
            max_fds: read("/proc/self/limits").as_deref().and_then(parse_max_fds),
            start_time_seconds: stat
                .start_ticks
                .zip(boot_time)
                .map(|(t, boot)| boot as f64 + t as f64 / USER_HZ),
            threads: stat.threads,
        }
    }
}

/// The fields of `/proc/self/stat` used here.
#[derive(Debug, Default, PartialEq)]
struct Stat {
    /// utime + stime.
    cpu_ticks: Option<u64>,
    threads: Option<u64>,
    /// Start after boot.
    start_ticks: Option<u64>,
}

fn parse_stat(text: &str) -> Stat {
    // The command name (field 2) is in parentheses and may hold spaces or ')'.
    let Some((_, rest)) = text.rsplit_once(')') else {
        return Stat::default();
    };
    // rest[0] is field 3 (state): field n is rest[n - 3].
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let field = |n: usize| fields.get(n - 3).and_then(|f| f.parse::<u64>().ok());
    Stat {
        cpu_ticks: field(14).zip(field(15)).map(|(u, s)| u + s),
        threads: field(20),
        start_ticks: field(22),
    }
}

fn parse_boot_time(text: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| l.strip_prefix("btime "))
        .and_then(|v| v.trim().parse().ok())
}

fn parse_resident_bytes(text: &str) -> Option<u64> {
    let kib = text.lines().find_map(|l| l.strip_prefix("VmRSS:"))?;
    let kib: u64 = kib.trim().strip_suffix("kB")?.trim().parse().ok()?;
    Some(kib * 1024)
}

fn parse_max_fds(text: &str) -> Option<u64> {
    let rest = text
        .lines()
        .find_map(|l| l.strip_prefix("Max open files"))?;
    // Soft limit, hard limit, unit; "unlimited" is no number to report.
    rest.split_whitespace().next()?.parse().ok()
}

impl Collector for ProcessCollector {
    fn encode(&self, mut encoder: DescriptorEncoder) -> Result<(), std::fmt::Error> {
        let p = ProcessFigures::read();
        if let Some(v) = p.cpu_seconds {
            let metric = ConstCounter::new(v);
            metric.encode(encoder.encode_descriptor(
                "process_cpu_seconds",
                "Total user and system CPU time spent in seconds.",
                None,
                metric.metric_type(),
            )?)?;
        }
        let gauges = [
            (
                "process_resident_memory_bytes",
                "Resident memory size in bytes.",
                p.resident_memory_bytes,
            ),
            (
                "process_open_fds",
                "Number of open file descriptors.",
                p.open_fds,
            ),
            (
                "process_max_fds",
                "Maximum number of open file descriptors.",
                p.max_fds,
            ),
        ];
        for (name, help, value) in gauges {
            if let Some(v) = value {
                let metric = ConstGauge::new(v);
                metric.encode(encoder.encode_descriptor(
                    name,
                    help,
                    None,
                    metric.metric_type(),
                )?)?;
            }
        }
        if let Some(v) = p.start_time_seconds {
            let metric = ConstGauge::new(v);
            metric.encode(encoder.encode_descriptor(
                "process_start_time_seconds",
                "Start time of the process since unix epoch in seconds.",
                None,
                metric.metric_type(),
            )?)?;
        }
        if let Some(v) = p.threads {
            let metric = ConstGauge::new(v);
            metric.encode(encoder.encode_descriptor(
                "process_threads",
                "Number of OS threads in the process.",
                None,
                metric.metric_type(),
            )?)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn proc_files_parse() {
        let stat = "4242 (my (odd) name) S 1 2 3 4 5 6 7 8 9 10 150 50 0 0 20 0 7 0 12345 999 321";
        assert_eq!(
            parse_stat(stat),
            Stat {
                cpu_ticks: Some(200),
                threads: Some(7),
                start_ticks: Some(12345),
            }
        );
        assert_eq!(parse_stat("garbage"), Stat::default());
        assert_eq!(
            parse_boot_time("cpu 1 2\nbtime 1700000000\n"),
            Some(1_700_000_000)
        );
        assert_eq!(
            parse_resident_bytes("Name:\tx\nVmRSS:\t   2048 kB\n"),
            Some(2048 * 1024)
        );
        let limits = "Limit                     Soft Limit           Hard Limit           Units\n\
                      Max open files            1024                 524288               files\n";
        assert_eq!(parse_max_fds(limits), Some(1024));
        assert_eq!(
            parse_max_fds(
                "Max open files            unlimited            unlimited            files\n"
            ),
            None
        );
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
