//! The engine: what every entry point shares, and no HTTP. The HTTP service ([`crate::api`]),
//! `head-impact batch` and any other caller build one [`Engine`] from the settings and run the
//! operations below on it.
//!
//! | file | what it holds |
//! |---|---|
//! | [`core`] | the [`Engine`]: contract, cache, metrics, solver permits |
//! | [`budget`] | the memory budget of answers being built or queued |
//! | [`spool`] | answer lines kept on disk while a client is not reading |
//! | [`cache`], [`redis_tier`] | the response cache of `/impact` answers, in memory and in Redis |
//! | [`permits`] | work under the solver permits, on the blocking pool or inline; panics caught |
//! | [`jobs`] | many `/impact` computations of one request, in chunks on every free permit |
//! | [`impact`], [`batch`], [`streamed`], [`study`], [`sweep`], [`uncertainty`] | the operations that go through the cache |
//! | [`local_study`] | a study's rows on threads of the process's own, no cache (command line, Python) |
//! | [`render`] | SVG and CSV of the typed answers |
//! | [`offload`] | large bodies parsed off the async workers |
//! | [`metrics`], [`histogram`], [`process`] | the counters, latency histograms and `process_*` figures |
//!
//! A timeout is an `Option`: the HTTP service bounds a stream in time, the command line lets
//! it run to the end of its input.

pub mod batch;
pub mod budget;
pub mod cache;
pub mod core;
pub mod histogram;
pub mod impact;
pub mod jobs;
pub mod local_study;
pub mod metrics;
pub mod offload;
pub mod permits;
pub mod process;
pub mod redis_tier;
pub mod render;
pub mod spool;
pub mod streamed;
pub mod study;
pub mod sweep;
pub mod uncertainty;

pub use cache::{Answer, ResponseCache, Solved, Tier};
pub use core::Engine;
pub use metrics::Metrics;
pub use render::Encoding;
