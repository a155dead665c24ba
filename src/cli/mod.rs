//! Subcommands of the binary that are more than a few lines (the binary only: the library
//! knows nothing of them).

pub mod batch;
