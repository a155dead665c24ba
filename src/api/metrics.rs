//! Prometheus metrics, hand-rolled text exposition (format 0.0.4).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// Upper bounds (s) of the latency histogram buckets, for requests and solves alike.
const BUCKETS: [f64; 19] = [
    1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 0.5,
    1.0, 2.5, 5.0, 10.0,
];

#[derive(Debug, Clone, Default)]
struct Histogram {
    /// Non-cumulative counts per bucket; the last slot is +Inf.
    counts: [u64; BUCKETS.len() + 1],
    sum: f64,
    count: u64,
}

impl Histogram {
    fn observe(&mut self, seconds: f64) {
        let slot = BUCKETS
            .iter()
            .position(|&b| seconds <= b)
            .unwrap_or(BUCKETS.len());
        self.counts[slot] += 1;
        self.sum += seconds;
        self.count += 1;
    }

    fn render(&self, out: &mut String, name: &str, labels: &str) {
        let sep = if labels.is_empty() { "" } else { "," };
        let mut cumulative = 0;
        for (i, count) in self.counts.iter().enumerate() {
            cumulative += count;
            let le = BUCKETS.get(i).map_or("+Inf".to_owned(), |b| b.to_string());
            let _ = writeln!(
                out,
                "{name}_bucket{{{labels}{sep}le=\"{le}\"}} {cumulative}"
            );
        }
        let braces = if labels.is_empty() {
            String::new()
        } else {
            format!("{{{labels}}}")
        };
        let _ = writeln!(out, "{name}_sum{braces} {}", self.sum);
        let _ = writeln!(out, "{name}_count{braces} {}", self.count);
    }
}

/// Key of the per-request series: route template, method, status.
type RequestKey = (String, String, u16);

/// Every metric of one running service.
#[derive(Debug, Default)]
pub struct Metrics {
    requests: Mutex<BTreeMap<RequestKey, Histogram>>,
    cache_hits: AtomicU64,
    cache_misses: AtomicU64,
    solver_runs: AtomicU64,
    solver_refusals: AtomicU64,
    solver_failures: AtomicU64,
    solver_seconds: Mutex<Histogram>,
    overloaded: AtomicU64,
    timeouts: AtomicU64,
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
}

impl Metrics {
    /// Records one answered request.
    pub fn observe_request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        let mut map = self.requests.lock().unwrap_or_else(|e| e.into_inner());
        let key = (route.to_owned(), method.to_owned(), status);
        map.entry(key).or_default().observe(elapsed.as_secs_f64());
    }

    /// A cache hit of POST /impact.
    pub fn cache_hit(&self) {
        self.cache_hits.fetch_add(1, Ordering::Relaxed);
    }

    /// A cache miss of POST /impact.
    pub fn cache_miss(&self) {
        self.cache_misses.fetch_add(1, Ordering::Relaxed);
    }

    /// A solve starts.
    pub fn solver_started(&self) {
        self.solver_runs.fetch_add(1, Ordering::Relaxed);
    }

    /// A solve returned after `elapsed`; `answered` is false when the solver declined.
    pub fn solver_finished(&self, elapsed: Duration, answered: bool) {
        if !answered {
            self.solver_refusals.fetch_add(1, Ordering::Relaxed);
        }
        self.solver_seconds
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .observe(elapsed.as_secs_f64());
    }

    /// A solve panicked or its task was lost.
    pub fn solver_failed(&self) {
        self.solver_failures.fetch_add(1, Ordering::Relaxed);
    }

    /// A request shed with 503.
    pub fn overloaded(&self) {
        self.overloaded.fetch_add(1, Ordering::Relaxed);
    }

    /// A request that hit the timeout.
    pub fn timed_out(&self) {
        self.timeouts.fetch_add(1, Ordering::Relaxed);
    }

    /// Solves started so far.
    pub fn solver_runs(&self) -> u64 {
        self.solver_runs.load(Ordering::Relaxed)
    }

    /// The text exposition.
    pub fn render(&self, cache: CacheGauges, now: LoadGauges) -> String {
        let mut out = String::with_capacity(8192);
        let requests = self
            .requests
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let labels = |(route, method, status): &RequestKey| {
            format!(
                "route=\"{}\",method=\"{}\",status=\"{status}\"",
                escape(route),
                escape(method)
            )
        };
        out.push_str("# HELP head_impact_http_requests_total HTTP requests answered, by route template, method and status.\n");
        out.push_str("# TYPE head_impact_http_requests_total counter\n");
        for (key, h) in &requests {
            let _ = writeln!(
                out,
                "head_impact_http_requests_total{{{}}} {}",
                labels(key),
                h.count
            );
        }
        out.push_str("# HELP head_impact_http_request_duration_seconds Time from request to response head, by route template, method and status.\n");
        out.push_str("# TYPE head_impact_http_request_duration_seconds histogram\n");
        for (key, h) in &requests {
            h.render(
                &mut out,
                "head_impact_http_request_duration_seconds",
                &labels(key),
            );
        }
        let counter = |out: &mut String, name: &str, help: &str, value: u64| {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} counter\n{name} {value}"
            );
        };
        let gauge = |out: &mut String, name: &str, help: &str, value: u64| {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {value}"
            );
        };
        let load = |a: &AtomicU64| a.load(Ordering::Relaxed);
        counter(
            &mut out,
            "head_impact_cache_hits_total",
            "Answers served from the response cache: POST /impact, and each item of /impact/batch and point of /impact/sweep.",
            load(&self.cache_hits),
        );
        counter(
            &mut out,
            "head_impact_cache_misses_total",
            "Requests not found in the response cache: POST /impact, and each item of /impact/batch and point of /impact/sweep.",
            load(&self.cache_misses),
        );
        gauge(
            &mut out,
            "head_impact_cache_entries",
            "Entries in the response cache.",
            cache.entries,
        );
        gauge(
            &mut out,
            "head_impact_cache_weighted_bytes",
            "Bytes the response cache holds (bodies and keys).",
            cache.weighted_bytes,
        );
        gauge(
            &mut out,
            "head_impact_cache_capacity_bytes",
            "Memory budget of the response cache.",
            cache.capacity_bytes,
        );
        gauge(
            &mut out,
            "head_impact_requests_in_flight",
            "POST requests being handled now (limit server.max_in_flight).",
            now.requests_in_flight,
        );
        gauge(
            &mut out,
            "head_impact_solver_permits_in_use",
            "Solver permits held now (limit solver.max_concurrent).",
            now.solver_permits_in_use,
        );
        gauge(
            &mut out,
            "head_impact_runtime_tasks_alive",
            "Tasks alive on the async runtime now (connections and requests included).",
            now.runtime_tasks_alive,
        );
        counter(
            &mut out,
            "head_impact_solver_runs_total",
            "Solves started.",
            load(&self.solver_runs),
        );
        counter(
            &mut out,
            "head_impact_solver_refusals_total",
            "Solves that declined to answer (422).",
            load(&self.solver_refusals),
        );
        counter(
            &mut out,
            "head_impact_solver_failures_total",
            "Solves that panicked (500).",
            load(&self.solver_failures),
        );
        out.push_str(
            "# HELP head_impact_solver_duration_seconds Time spent in the solver per solve.\n",
        );
        out.push_str("# TYPE head_impact_solver_duration_seconds histogram\n");
        self.solver_seconds
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .render(&mut out, "head_impact_solver_duration_seconds", "");
        counter(
            &mut out,
            "head_impact_overloaded_total",
            "POST /impact requests shed with 503.",
            load(&self.overloaded),
        );
        counter(
            &mut out,
            "head_impact_timeouts_total",
            "POST /impact requests answered 408 after the request timeout.",
            load(&self.timeouts),
        );
        out
    }
}

fn escape(value: &str) -> String {
    value
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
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
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"0.00001\"} 0"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"0.000025\"} 1"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"10\"} 1"));
        assert!(text.contains("head_impact_http_request_duration_seconds_bucket{route=\"/health\",method=\"GET\",status=\"200\",le=\"+Inf\"} 2"));
    }
}
