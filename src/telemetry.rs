//! The logger: text or JSON lines on stderr, written by a background thread through a bounded
//! buffer. When the sink stalls (a pipe nobody reads, a collector that stops), lines are dropped
//! and counted (`head_impact_log_lines_dropped_total`) instead of blocking the workers that log
//! them: a stalled log must never stall the service.

use crate::config::{LogFormat, LogSettings};
use std::io::IsTerminal;
use std::sync::OnceLock;
use tracing_appender::non_blocking::{ErrorCounter, NonBlockingBuilder, WorkerGuard};

/// Lines the buffer holds before new ones are dropped.
const BUFFERED_LINES: usize = 16 * 1024;

static DROPPED: OnceLock<ErrorCounter> = OnceLock::new();

/// Keeps the log writer running; dropping it flushes what is buffered (bounded in time).
pub struct LogGuard {
    _writer: WorkerGuard,
}

/// Installs the global tracing subscriber for `log`. Colour codes only when stderr is a
/// terminal.
///
/// # Errors
/// `log.level` is not a valid filter, or a subscriber is already installed.
pub fn init_tracing(log: &LogSettings) -> anyhow::Result<LogGuard> {
    let filter = tracing_subscriber::EnvFilter::builder().parse(&log.level)?;
    let (writer, guard) = NonBlockingBuilder::default()
        .lossy(true)
        .buffered_lines_limit(BUFFERED_LINES)
        .thread_name("head-impact-log")
        .finish(std::io::stderr());
    let _ = DROPPED.set(writer.error_counter());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(writer);
    match log.format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().flatten_event(true).try_init(),
    }
    .map_err(|e| anyhow::anyhow!("cannot install the logger: {e}"))?;
    Ok(LogGuard { _writer: guard })
}

/// Log lines dropped so far because the sink did not keep up (0 before the logger exists).
pub fn dropped_log_lines() -> u64 {
    DROPPED.get().map_or(0, |c| c.dropped_lines() as u64)
}
