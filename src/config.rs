//! Service settings: `config/default.toml` (compiled in), then an optional TOML file, then
//! `HEAD_IMPACT_<SECTION>__<KEY>` environment variables.
//!
//! Every layer is checked against the default layer: an unknown section or key, or a value of
//! another type than the default's, is a [`ConfigError`] whose message is one line naming the
//! key and where it came from.

use crate::contract::Limits;
use serde::Deserialize;
use std::net::SocketAddr;
use std::path::Path;
use std::time::Duration;
use toml::{Table, Value};

/// The compiled-in default configuration, every key commented.
pub const DEFAULT_TOML: &str = include_str!("../config/default.toml");

/// Prefix of the environment variables that override settings.
pub const ENV_PREFIX: &str = "HEAD_IMPACT_";

/// A configuration that cannot be used; its `Display` is one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("configuration error: {0}")]
pub struct ConfigError(String);

/// All settings of the service.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    pub server: ServerSettings,
    pub limits: LimitSettings,
    pub cache: CacheSettings,
    pub solver: SolverSettings,
    pub log: LogSettings,
    pub cors: CorsSettings,
}

/// `[server]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServerSettings {
    /// Listen address.
    pub bind: SocketAddr,
    /// Deadline of one POST /impact (ms).
    pub request_timeout_ms: u64,
    /// Largest request body (bytes).
    pub body_limit_bytes: usize,
    /// Most POST /impact requests at once; beyond it 503.
    pub max_in_flight: usize,
    /// Longest a client may take to send a request's headers, from their first byte (ms).
    pub header_read_timeout_ms: u64,
    /// Longest a connection may stay open without a request: before its first one, or between
    /// two on a kept-alive connection (ms).
    pub idle_timeout_ms: u64,
    /// Longest one batch streamed in as `application/x-ndjson` may run, from its first byte to
    /// its last answer (ms).
    pub stream_timeout_ms: u64,
    /// Most open client connections; a new one beyond it is closed at once.
    pub max_connections: usize,
    /// Longest a streamed batch may go without progress: no byte of its body read and no
    /// answer line taken (ms).
    pub stream_idle_timeout_ms: u64,
    /// Memory budget of all answers being built or queued at once (bytes).
    pub answer_memory_bytes: usize,
    /// Directory of the spool files of streamed answers; empty = the system's temporary
    /// directory.
    pub spool_dir: String,
    /// Most bytes of answer lines one stream spools to disk while its client is not reading;
    /// 0 = no spooling.
    pub spool_max_bytes: u64,
    /// Largest answer compressed when the client accepts gzip (bytes); 0 = no compression.
    pub compression_max_bytes: usize,
    /// Most streams (requests) open at once on one HTTP/2 connection.
    pub http2_max_streams: u32,
    /// Interval of the keep-alive pings of an HTTP/2 connection, and how long an answer to
    /// one may take before the connection is closed (ms).
    pub http2_keepalive_interval_ms: u64,
}

/// `[limits]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitSettings {
    /// Largest `output.samples` (and POST /severity record).
    pub max_samples: usize,
    /// Most entries of `output.times`.
    pub max_times: usize,
    /// Most requests in one POST /impact/batch.
    pub max_batch: usize,
    /// Most points of one POST /impact/sweep.
    pub max_sweep_points: usize,
    /// Most samples of one POST /impact/uncertainty.
    pub max_uncertainty_samples: usize,
    /// Most bytes of an answer built whole (batch JSON array, sweep).
    pub max_answer_bytes: usize,
}

/// `[cache]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CacheSettings {
    /// Memory budget (bytes); 0 = no caching.
    pub max_bytes: u64,
    /// Time to live (s); 0 = none.
    pub ttl_seconds: u64,
    /// Redis shared by replicas behind the memory cache; empty = none.
    pub redis_url: String,
    /// Longest one Redis operation may take (ms), connecting included.
    pub redis_timeout_ms: u64,
}

/// `[solver]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Concurrent solves; 0 = number of CPU cores.
    pub max_concurrent: usize,
}

/// `[log]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogSettings {
    /// EnvFilter directive.
    pub level: String,
    /// Line format.
    pub format: LogFormat,
}

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LogFormat {
    Text,
    Json,
}

/// `[cors]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorsSettings {
    /// Allowed origins; empty = CORS off.
    pub allowed_origins: Vec<String>,
}

impl Default for Settings {
    /// The settings of `config/default.toml` alone.
    fn default() -> Self {
        Settings::load(None, std::iter::empty()).expect("config/default.toml is valid")
    }
}

impl Settings {
    /// Loads the default layer, then `file` if given, then the `HEAD_IMPACT_*` variables of
    /// `env` (other variables are ignored).
    ///
    /// # Errors
    /// A one-line [`ConfigError`] for an unreadable or malformed file, an unknown key, a value
    /// of the wrong type, or a value out of range.
    pub fn load(
        file: Option<&Path>,
        env: impl IntoIterator<Item = (String, String)>,
    ) -> Result<Self, ConfigError> {
        let defaults: Table = DEFAULT_TOML
            .parse()
            .map_err(|e| ConfigError(format!("built-in default.toml: {e}")))?;
        let mut merged = defaults.clone();
        if let Some(path) = file {
            let origin = path.display().to_string();
            let text = std::fs::read_to_string(path)
                .map_err(|e| ConfigError(format!("cannot read config file {origin}: {e}")))?;
            let layer: Table = text.parse().map_err(|e: toml::de::Error| {
                let at = e
                    .span()
                    .map(|s| {
                        let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                        format!(" at line {line}")
                    })
                    .unwrap_or_default();
                ConfigError(format!(
                    "config file {origin}{at}: {}",
                    e.message().trim().replace('\n', " ")
                ))
            })?;
            merge_file(&defaults, &mut merged, layer, &origin)?;
        }
        let mut env: Vec<(String, String)> = env
            .into_iter()
            .filter(|(k, _)| k.starts_with(ENV_PREFIX))
            .collect();
        env.sort();
        for (name, raw) in env {
            merge_env(&defaults, &mut merged, &name, &raw)?;
        }
        precheck(&merged)?;
        let settings: Settings = Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError(e.message().trim().replace('\n', " ")))?;
        settings.validate()?;
        Ok(settings)
    }

    /// Loads as [`Settings::load`] with the process environment.
    ///
    /// # Errors
    /// See [`Settings::load`].
    pub fn from_env(file: Option<&Path>) -> Result<Self, ConfigError> {
        Self::load(file, std::env::vars())
    }

    fn validate(&self) -> Result<(), ConfigError> {
        for (key, check) in RULES {
            check(self).map_err(|why| ConfigError(format!("{key}: {why}")))?;
        }
        Ok(())
    }

    /// The request-size limits handed to the parser.
    pub fn request_limits(&self) -> Limits {
        Limits {
            max_samples: self.limits.max_samples,
            max_times: self.limits.max_times,
            max_batch: self.limits.max_batch,
            max_sweep_points: self.limits.max_sweep_points,
            max_uncertainty_samples: self.limits.max_uncertainty_samples,
            max_answer_bytes: self.limits.max_answer_bytes,
        }
    }

    /// `server.request_timeout_ms` as a duration.
    pub fn request_timeout(&self) -> Duration {
        Duration::from_millis(self.server.request_timeout_ms)
    }

    /// `cache.ttl_seconds` as a duration, `None` for no expiry.
    pub fn cache_ttl(&self) -> Option<Duration> {
        (self.cache.ttl_seconds > 0).then(|| Duration::from_secs(self.cache.ttl_seconds))
    }

    /// `cache.redis_url`, `None` when empty (no Redis tier).
    pub fn redis_url(&self) -> Option<&str> {
        Some(self.cache.redis_url.as_str()).filter(|url| !url.is_empty())
    }

    /// `cache.redis_timeout_ms` as a duration.
    pub fn redis_timeout(&self) -> Duration {
        Duration::from_millis(self.cache.redis_timeout_ms)
    }

    /// `solver.max_concurrent`, with 0 resolved to the number of CPU cores.
    pub fn solver_concurrency(&self) -> usize {
        match self.solver.max_concurrent {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }

    /// The server's blocking-pool threads: one per solver permit, and two for the work that
    /// takes none (parsing large bodies, drawing and summarising uncertainty samples, rendering
    /// plots, CSV and sweep answers, decoding Redis values). With tokio's default bound (512)
    /// the process held 14 to 15 threads under the soak's mix, since a finished solve frees its
    /// permit before its thread is idle again, and glibc gives threads heap arenas of their
    /// own: the soak's peak RSS was 111 to 123 MiB, and 97 to 98 MiB with this bound at two
    /// permits, for the same throughput (docs/hardening.md).
    pub fn blocking_threads(&self) -> usize {
        self.solver_concurrency() + 2
    }
}

/// One rule of [`Settings::validate`]: the key it is about, and its check, which gives the
/// reason of the error when the value breaks the rule.
type Rule = (&'static str, fn(&Settings) -> Result<(), String>);

/// The rules of [`Settings::validate`], one row each, checked in this order; the first broken
/// one is the error.
const RULES: &[Rule] = &[
    ("server.request_timeout_ms", |s| {
        positive(s.server.request_timeout_ms)
    }),
    ("server.body_limit_bytes", |s| {
        positive(s.server.body_limit_bytes)
    }),
    ("server.header_read_timeout_ms", |s| {
        positive(s.server.header_read_timeout_ms)
    }),
    ("server.idle_timeout_ms", |s| {
        positive(s.server.idle_timeout_ms)
    }),
    ("server.stream_timeout_ms", |s| {
        positive(s.server.stream_timeout_ms)
    }),
    ("server.max_connections", |s| {
        positive(s.server.max_connections)
    }),
    ("server.max_in_flight", |s| positive(s.server.max_in_flight)),
    ("server.stream_idle_timeout_ms", |s| {
        positive(s.server.stream_idle_timeout_ms)
    }),
    ("limits.max_answer_bytes", |s| {
        let largest = crate::contract::answer::largest_answer_bytes(
            s.limits.max_samples.max(s.limits.max_times),
        );
        at_least(s.limits.max_answer_bytes, largest)
            .map_err(|why| format!("{why} (the largest single /impact answer)"))
    }),
    ("server.answer_memory_bytes", |s| {
        at_least(
            s.server.answer_memory_bytes,
            s.limits.max_answer_bytes.saturating_mul(2),
        )
        .map_err(|why| format!("{why} (twice limits.max_answer_bytes)"))
    }),
    ("server.http2_max_streams", |s| {
        positive(s.server.http2_max_streams)
    }),
    ("server.http2_keepalive_interval_ms", |s| {
        positive(s.server.http2_keepalive_interval_ms)
    }),
    ("limits.max_samples", |s| at_least(s.limits.max_samples, 2)),
    ("limits.max_times", |s| at_least(s.limits.max_times, 1)),
    ("limits.max_batch", |s| at_least(s.limits.max_batch, 1)),
    ("limits.max_sweep_points", |s| {
        at_least(s.limits.max_sweep_points, 1)
    }),
    ("cache.redis_timeout_ms", |s| {
        positive(s.cache.redis_timeout_ms)
    }),
    ("cache.redis_url", |s| redis_url(&s.cache.redis_url)),
    ("limits.max_uncertainty_samples", |s| {
        at_least(s.limits.max_uncertainty_samples, 2)
    }),
    ("log.level", |s| log_filter(&s.log.level)),
    ("cors.allowed_origins", |s| {
        s.cors.allowed_origins.iter().try_for_each(|o| origin(o))
    }),
];

/// A count or duration that must not be zero.
fn positive<T: Default + PartialEq>(value: T) -> Result<(), String> {
    if value == T::default() {
        return Err("must be greater than 0".to_owned());
    }
    Ok(())
}

/// A count with a least valid value.
fn at_least(value: usize, least: usize) -> Result<(), String> {
    if value < least {
        return Err(format!("must be at least {least}"));
    }
    Ok(())
}

/// `cache.redis_url`: empty (no Redis tier) or a URL the Redis client accepts.
fn redis_url(url: &str) -> Result<(), String> {
    if url.is_empty() {
        return Ok(());
    }
    redis::Client::open(url)
        .map(|_| ())
        .map_err(|e| format!("not a Redis URL like redis://host:6379/0 ({e})"))
}

/// `log.level`: a tracing filter directive.
fn log_filter(level: &str) -> Result<(), String> {
    tracing_subscriber::EnvFilter::builder()
        .parse(level)
        .map(|_| ())
        .map_err(|e| format!("not a valid log filter ({e})"))
}

/// One of `cors.allowed_origins`: "*", or an origin in the form of a browser's Origin header
/// (scheme, host and port, no path or trailing slash), which the CORS layer compares exactly.
fn origin(origin: &str) -> Result<(), String> {
    let ok = origin == "*"
        || ((origin.starts_with("http://") || origin.starts_with("https://"))
            && !origin.ends_with('/')
            && axum::http::HeaderValue::from_str(origin).is_ok());
    if !ok {
        return Err(format!(
            "{origin:?} is not \"*\" or an origin like \"https://app.example\""
        ));
    }
    Ok(())
}

/// Checks the string values whose syntax serde would report without naming the key.
fn precheck(merged: &Table) -> Result<(), ConfigError> {
    let get = |section: &str, key: &str| {
        merged
            .get(section)
            .and_then(|s| s.get(key))
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_owned()
    };
    let bind = get("server", "bind");
    if bind.parse::<SocketAddr>().is_err() {
        return Err(ConfigError(format!(
            "server.bind: {bind:?} is not a socket address like 127.0.0.1:8080 or [::1]:8080"
        )));
    }
    let format = get("log", "format");
    if !matches!(format.as_str(), "text" | "json") {
        return Err(ConfigError(format!(
            "log.format: must be \"text\" or \"json\", got {format:?}"
        )));
    }
    Ok(())
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn known_keys(table: &Table) -> String {
    table.keys().cloned().collect::<Vec<_>>().join(", ")
}

/// Checks `value` for `section.key` against the default's type.
fn check_value(default: &Value, value: &Value, key: &str, origin: &str) -> Result<(), ConfigError> {
    let wrong = || {
        ConfigError(format!(
            "{key} (in {origin}) must be {}, got {}",
            type_name(default),
            type_name(value)
        ))
    };
    match (default, value) {
        (Value::Integer(_), Value::Integer(n)) => {
            if *n < 0 {
                Err(ConfigError(format!(
                    "{key} (in {origin}) must not be negative, got {n}"
                )))
            } else {
                Ok(())
            }
        }
        (Value::Array(_), Value::Array(items)) => {
            if items.iter().all(Value::is_str) {
                Ok(())
            } else {
                Err(ConfigError(format!(
                    "{key} (in {origin}) must be an array of strings"
                )))
            }
        }
        (d, v) if std::mem::discriminant(d) == std::mem::discriminant(v) => Ok(()),
        _ => Err(wrong()),
    }
}

fn merge_file(
    defaults: &Table,
    merged: &mut Table,
    layer: Table,
    origin: &str,
) -> Result<(), ConfigError> {
    for (section, value) in layer {
        let Some(Value::Table(default_section)) = defaults.get(&section) else {
            return Err(ConfigError(format!(
                "unknown section [{section}] in {origin}; known sections: {}",
                known_keys(defaults)
            )));
        };
        let Value::Table(entries) = value else {
            return Err(ConfigError(format!(
                "{section} in {origin} must be a table ([{section}]), got {}",
                type_name(&value)
            )));
        };
        for (key, value) in entries {
            let Some(default) = default_section.get(&key) else {
                return Err(ConfigError(format!(
                    "unknown key {section}.{key} in {origin}; known keys of [{section}]: {}",
                    known_keys(default_section)
                )));
            };
            check_value(default, &value, &format!("{section}.{key}"), origin)?;
            if let Some(Value::Table(target)) = merged.get_mut(&section) {
                target.insert(key, value);
            }
        }
    }
    Ok(())
}

fn merge_env(
    defaults: &Table,
    merged: &mut Table,
    name: &str,
    raw: &str,
) -> Result<(), ConfigError> {
    let rest = &name[ENV_PREFIX.len()..];
    let unknown = || {
        ConfigError(format!(
            "unknown environment variable {name}; expected {ENV_PREFIX}<SECTION>__<KEY>, \
             e.g. {ENV_PREFIX}SERVER__BIND (sections: {})",
            known_keys(defaults).to_uppercase()
        ))
    };
    let (section, key) = rest.split_once("__").ok_or_else(unknown)?;
    let (section, key) = (section.to_lowercase(), key.to_lowercase());
    let Some(Value::Table(default_section)) = defaults.get(&section) else {
        return Err(unknown());
    };
    let Some(default) = default_section.get(&key) else {
        return Err(ConfigError(format!(
            "unknown environment variable {name}: [{section}] has no key {key:?} (known keys: {})",
            known_keys(default_section)
        )));
    };
    let dotted = format!("{section}.{key}");
    let value = match default {
        Value::String(_) => Value::String(raw.to_owned()),
        Value::Integer(_) => match raw.trim().parse::<i64>() {
            Ok(n) if n >= 0 => Value::Integer(n),
            _ => {
                return Err(ConfigError(format!(
                    "{dotted} (from {name}) must be a non-negative integer, got {raw:?}"
                )))
            }
        },
        Value::Boolean(_) => match raw.trim() {
            "true" => Value::Boolean(true),
            "false" => Value::Boolean(false),
            _ => {
                return Err(ConfigError(format!(
                    "{dotted} (from {name}) must be true or false, got {raw:?}"
                )))
            }
        },
        Value::Array(_) => Value::Array(
            raw.split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(|s| Value::String(s.to_owned()))
                .collect(),
        ),
        other => {
            return Err(ConfigError(format!(
                "{dotted} (from {name}) cannot be set from the environment ({})",
                type_name(other)
            )))
        }
    };
    if let Some(Value::Table(target)) = merged.get_mut(&section) {
        target.insert(key, value);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect()
    }

    #[test]
    fn defaults_match_the_parser_limits_and_the_issue() {
        let s = Settings::default();
        assert_eq!(s.request_limits(), Limits::default());
        assert_eq!(s.server.bind, "127.0.0.1:8080".parse().unwrap());
        assert_eq!(s.log.format, LogFormat::Text);
        assert!(s.cors.allowed_origins.is_empty());
        assert_eq!(s.cache_ttl(), None);
        assert_eq!(s.limits.max_batch, 1000);
        assert_eq!(s.limits.max_sweep_points, 1000);
    }

    #[test]
    fn every_default_key_has_a_comment_line_above_it() {
        let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') || line.starts_with('[') {
                continue;
            }
            assert!(
                i > 0 && lines[i - 1].trim_start().starts_with('#'),
                "no comment above {line:?}"
            );
        }
    }

    #[test]
    fn environment_overrides_with_types() {
        let s = Settings::load(
            None,
            env(&[
                ("HEAD_IMPACT_SERVER__BIND", "0.0.0.0:9000"),
                ("HEAD_IMPACT_CACHE__TTL_SECONDS", "60"),
                ("HEAD_IMPACT_LOG__FORMAT", "json"),
                ("HEAD_IMPACT_LIMITS__MAX_BATCH", "20"),
                ("HEAD_IMPACT_LIMITS__MAX_SWEEP_POINTS", "30"),
                (
                    "HEAD_IMPACT_CORS__ALLOWED_ORIGINS",
                    "https://a.example, https://b.example",
                ),
                ("UNRELATED", "x"),
            ]),
        )
        .unwrap();
        assert_eq!(s.server.bind, "0.0.0.0:9000".parse().unwrap());
        assert_eq!(s.cache_ttl(), Some(Duration::from_secs(60)));
        assert_eq!(s.log.format, LogFormat::Json);
        assert_eq!((s.limits.max_batch, s.limits.max_sweep_points), (20, 30));
        assert_eq!(
            s.cors.allowed_origins,
            ["https://a.example", "https://b.example"]
        );
    }

    #[test]
    fn bad_values_are_one_line_errors_naming_the_key() {
        let cases = [
            ("HEAD_IMPACT_SERVER__BND", "x", "HEAD_IMPACT_SERVER__BND"),
            ("HEAD_IMPACT_NOPE", "x", "HEAD_IMPACT_NOPE"),
            ("HEAD_IMPACT_CACHE__MAX_BYTES", "lots", "cache.max_bytes"),
            ("HEAD_IMPACT_CACHE__MAX_BYTES", "-1", "cache.max_bytes"),
            ("HEAD_IMPACT_SERVER__BIND", "localhost", "localhost"),
            ("HEAD_IMPACT_LOG__FORMAT", "xml", "xml"),
            (
                "HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS",
                "0",
                "server.request_timeout_ms",
            ),
            (
                "HEAD_IMPACT_CORS__ALLOWED_ORIGINS",
                "app.example",
                "cors.allowed_origins",
            ),
            ("HEAD_IMPACT_LIMITS__MAX_BATCH", "0", "limits.max_batch"),
            (
                "HEAD_IMPACT_SERVER__HTTP2_MAX_STREAMS",
                "0",
                "server.http2_max_streams",
            ),
            (
                "HEAD_IMPACT_SERVER__HTTP2_KEEPALIVE_INTERVAL_MS",
                "0",
                "server.http2_keepalive_interval_ms",
            ),
            (
                "HEAD_IMPACT_LIMITS__MAX_SWEEP_POINTS",
                "0",
                "limits.max_sweep_points",
            ),
        ];
        for (k, v, needle) in cases {
            let e = Settings::load(None, env(&[(k, v)]))
                .unwrap_err()
                .to_string();
            assert!(!e.contains('\n'), "{e}");
            assert!(e.contains(needle), "{k}={v}: {e}");
        }
    }

    #[test]
    fn the_redis_url_is_off_by_default_set_by_its_variable_and_checked() {
        let s = Settings::default();
        assert_eq!(s.redis_url(), None);
        assert_eq!(s.redis_timeout(), Duration::from_millis(50));
        let s = Settings::load(
            None,
            env(&[
                ("HEAD_IMPACT_CACHE__REDIS_URL", "redis://redis:6379/0"),
                ("HEAD_IMPACT_CACHE__REDIS_TIMEOUT_MS", "20"),
            ]),
        )
        .unwrap();
        assert_eq!(s.redis_url(), Some("redis://redis:6379/0"));
        assert_eq!(s.redis_timeout(), Duration::from_millis(20));
        for bad in [
            "localhost:6379",
            "http://redis:6379",
            "redis://",
            "rediss://redis:6379",
        ] {
            let e = Settings::load(None, env(&[("HEAD_IMPACT_CACHE__REDIS_URL", bad)]))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("configuration error: cache.redis_url: not a Redis URL"),
                "{bad}: {e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
        let e = Settings::load(None, env(&[("HEAD_IMPACT_CACHE__REDIS_TIMEOUT_MS", "0")]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cache.redis_timeout_ms"), "{e}");
    }

    /// The messages a layering library would have to match (figment names neither the variable
    /// nor the known keys, and reads comma lists as one string).
    #[test]
    fn an_unknown_variable_is_named_with_the_keys_it_could_have_meant() {
        let e = Settings::load(None, env(&[("HEAD_IMPACT_LIMITS__MAX_SAMPLS", "1")]))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "configuration error: unknown environment variable HEAD_IMPACT_LIMITS__MAX_SAMPLS: \
             [limits] has no key \"max_sampls\" (known keys: max_answer_bytes, max_batch, max_samples, \
             max_sweep_points, max_times, max_uncertainty_samples)"
        );
        let e = Settings::load(None, env(&[("HEAD_IMPACT_SRV__BIND", "x")]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown environment variable HEAD_IMPACT_SRV__BIND;")
                && e.contains("(sections: CACHE, CORS, LIMITS, LOG, SERVER, SOLVER)"),
            "{e}"
        );
        let s = Settings::load(
            None,
            env(&[("HEAD_IMPACT_CORS__ALLOWED_ORIGINS", "https://a.example")]),
        )
        .unwrap();
        assert_eq!(s.cors.allowed_origins, ["https://a.example"]);
    }

    #[test]
    fn file_layer_checks_sections_keys_and_types() {
        let dir = std::env::temp_dir().join(format!("head-impact-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let good = write(
            "good.toml",
            "[cache]\nmax_bytes = 1024\n[limits]\nmax_samples = 10\n",
        );
        let s = Settings::load(Some(&good), env(&[("HEAD_IMPACT_CACHE__MAX_BYTES", "7")])).unwrap();
        assert_eq!(s.cache.max_bytes, 7, "the environment beats the file");
        assert_eq!(s.limits.max_samples, 10);
        for (name, text, needle) in [
            ("a.toml", "[server]\nbnd = \"x\"\n", "server.bnd"),
            ("b.toml", "[srv]\n", "[srv]"),
            (
                "c.toml",
                "[server]\nmax_in_flight = \"many\"\n",
                "server.max_in_flight",
            ),
            ("d.toml", "[server\n", "line 1"),
        ] {
            let e = Settings::load(Some(&write(name, text)), env(&[]))
                .unwrap_err()
                .to_string();
            assert!(!e.contains('\n') && e.contains(needle), "{name}: {e}");
        }
        let e = Settings::load(Some(&dir.join("missing.toml")), env(&[])).unwrap_err();
        assert!(e.to_string().contains("cannot read config file"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
