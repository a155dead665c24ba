//! The binary itself, as a pipeline or an operator runs it: a command with its input and
//! output, or the server in a process of its own (for what only a separate process shows: its
//! exit status, its log pipes, its resident memory).

use std::io::Write;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `head-impact` binary of this build.
pub const BIN: &str = env!("CARGO_BIN_EXE_head-impact");

/// Runs the binary with `args`, `stdin` as its standard input and `env` added; waits for it.
pub fn run(args: &[&str], stdin: &[u8], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(BIN);
    command
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    let mut child = command.spawn().unwrap();
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    child.wait_with_output().unwrap()
}

/// A port that was free a moment ago.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Starts the server binary on a free port with `env` added, stdout discarded and stderr on a
/// pipe; returns it and its address once it answers health checks.
pub fn start_binary_with(env: &[(&str, &str)]) -> (Child, String) {
    let bind = format!("127.0.0.1:{}", free_port());
    let mut command = Command::new(BIN);
    command
        .env("HEAD_IMPACT_SERVER__BIND", &bind)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    let server = command.spawn().unwrap();
    let started = Instant::now();
    while !run(&["health-check", "--addr", &bind], b"", &[])
        .status
        .success()
    {
        assert!(started.elapsed() < Duration::from_secs(10), "never healthy");
        std::thread::sleep(Duration::from_millis(50));
    }
    (server, bind)
}

/// A runtime of two workers for the clients of a test that drives the binary from a plain
/// `#[test]` (the server is another process; the test's own thread watches it).
pub fn client_runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

/// The peak resident set of process `pid` so far (`VmHWM`, bytes).
pub fn peak_rss_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc/PID/status");
    kib * 1024
}

/// The threads of process `pid` now (its entries in `/proc/PID/task`).
pub fn thread_count(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .count()
}

/// The CPU time process `pid` has used so far, user and system, all its threads (fields 14
/// and 15 of `/proc/PID/stat`, in clock ticks of 10 ms).
pub fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..]
        .split_whitespace()
        .collect();
    let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
    ticks as f64 / 100.0
}
