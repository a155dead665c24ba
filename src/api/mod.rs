//! The HTTP service (axum): one file per operation's handlers, beside the shared pieces.
//!
//! The routes and their handlers are listed once, in [`routes::operations()`] (`/docs`, the
//! Swagger UI, is added beside them by [`router::app`]).
//!
//! A handler reads like a command: parse (the [`extract::JsonBody`] extractor and the
//! contract), act (one call into the [`crate::engine`]), answer (the negotiated
//! representation). The router and the OpenAPI document are both made from that list;
//! [`router::app`] builds the router
//! from an [`AppState`];
//! [`Application`] binds it to a socket and serves it until a shutdown signal. Nothing here
//! computes: the cache, the solver permits, the jobs of a batch and the streamed batch are the
//! engine's, shared with the command line.

pub mod batch;
pub mod cache_status;
mod connection;
mod documented;
pub mod extract;
pub mod fit;
pub mod impact;
pub mod locus;
pub mod negotiate;
pub mod openapi;
pub mod operations;
pub mod page;
pub mod problem;
pub mod represent;
pub mod roots;
pub mod router;
pub mod routes;
pub mod server;
pub mod severity;
pub mod state;
pub mod study;
pub mod sweep;
pub mod uncertainty;

pub use router::app;
pub use server::{shutdown_signal, Application};
pub use state::AppState;
