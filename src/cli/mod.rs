//! Subcommands of the binary that are more than a few lines, and what they share (the binary
//! only: the library knows nothing of them).

pub mod batch;
pub mod fit;

/// The multi-threaded runtime of `serve` and `batch`, its blocking pool bounded by
/// `blocking_threads` when given (tokio's own bound, 512, otherwise); if it cannot start, the
/// reason is on stderr and the exit status is 1.
pub fn runtime(
    blocking_threads: Option<usize>,
) -> Result<tokio::runtime::Runtime, std::process::ExitCode> {
    let mut builder = tokio::runtime::Builder::new_multi_thread();
    builder.enable_all();
    if let Some(threads) = blocking_threads {
        builder.max_blocking_threads(threads);
    }
    builder.build().map_err(|e| {
        eprintln!("head-impact: cannot start the runtime: {e}");
        std::process::ExitCode::FAILURE
    })
}
