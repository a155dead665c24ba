//! Subcommands of the binary that are more than a few lines, and what they share (the binary
//! only: the library knows nothing of them).

pub mod batch;
pub mod fit;

/// The multi-threaded runtime of `serve` and `batch`; if it cannot start, the reason is on
/// stderr and the exit status is 1.
pub fn runtime() -> Result<tokio::runtime::Runtime, std::process::ExitCode> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| {
            eprintln!("head-impact: cannot start the runtime: {e}");
            std::process::ExitCode::FAILURE
        })
}
