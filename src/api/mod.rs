//! The HTTP service (axum): one file per operation's handlers, beside the shared pieces.
//!
//! | route | handler |
//! |---|---|
//! | `POST /impact`, `/impact/svg`, `/impact/csv` | [`impact`] |
//! | `POST /impact/batch`, `/impact/batch/ndjson` | [`batch`] |
//! | `POST /impact/sweep`, `/impact/sweep/svg` | [`sweep`] |
//! | `POST /impact/uncertainty`, `/impact/uncertainty/svg` | [`uncertainty`] |
//! | `POST /severity` | [`severity`] |
//! | `POST /roots` | [`roots`] |
//! | `POST /fit` | [`fit`] |
//! | `POST /root-locus`, `/root-locus/svg` | [`locus`] |
//! | `GET /`, `/health`, `/metrics`, `/openapi.json`, `/docs` | [`page`], [`operations`] |
//!
//! A handler reads like a command: parse (the [`extract::JsonBody`] extractor and the
//! contract), act (one service call on the solver [`pool`]), answer (the negotiated
//! representation). [`router::app`] builds the router from an [`AppState`];
//! [`Application`] binds it to a socket and serves it until a shutdown signal.

pub mod batch;
pub mod cache;
mod connection;
mod documented;
pub mod extract;
pub mod fit;
pub mod impact;
pub mod jobs;
pub mod locus;
pub mod metrics;
pub mod negotiate;
pub mod openapi;
pub mod operations;
pub mod page;
pub mod pool;
pub mod problem;
pub mod redis_tier;
pub mod represent;
pub mod roots;
pub mod router;
pub mod server;
pub mod severity;
pub mod state;
pub mod streamed;
pub mod sweep;
pub mod telemetry;
pub mod uncertainty;

pub use cache::ResponseCache;
pub use metrics::Metrics;
pub use router::app;
pub use server::{shutdown_signal, Application};
pub use state::AppState;
pub use telemetry::init_tracing;
