//! Subcommands of the binary that are more than a few lines, and what they share (the binary
//! only: the library knows nothing of them).

pub mod allocator;
pub mod batch;
pub mod fit;
pub mod progress;
pub mod study;

/// The multi-threaded runtime of `serve` and `batch`, its blocking pool bounded by
/// `blocking_threads` (under tokio's own bound, 512, the pool grows, and glibc gives each of its
/// threads a heap arena); if it cannot start, the reason is on stderr and the exit status is 1.
pub fn runtime(blocking_threads: usize) -> Result<tokio::runtime::Runtime, std::process::ExitCode> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(blocking_threads)
        .build()
        .map_err(|e| {
            eprintln!("head-impact: cannot start the runtime: {e}");
            std::process::ExitCode::FAILURE
        })
}
