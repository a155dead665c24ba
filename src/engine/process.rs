//! The standard `process_*` metrics of the running process, read from `/proc/self` at each
//! scrape (Linux only).

use prometheus_client::collector::Collector;
use prometheus_client::encoding::{DescriptorEncoder, EncodeMetric};
use prometheus_client::metrics::counter::ConstCounter;
use prometheus_client::metrics::gauge::ConstGauge;

/// The standard `process_*` metrics, read from `/proc/self` at each scrape (Linux only; a
/// figure that cannot be read is left out).
#[derive(Debug)]
pub(crate) struct ProcessCollector;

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

pub(crate) fn parse_max_fds(text: &str) -> Option<u64> {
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

/// The soft limit of open file descriptors of this process (`/proc/self/limits`), if it is a
/// number.
pub fn max_open_files() -> Option<u64> {
    std::fs::read_to_string("/proc/self/limits")
        .ok()
        .as_deref()
        .and_then(parse_max_fds)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
