//! The service over HTTP: the real server on 127.0.0.1:0, real HTTP via reqwest, and the
//! binary's command line.

mod answer_limits;
mod batch;
mod batch_cli;
mod cache;
mod cancel;
mod cli;
mod errors;
mod fit;
mod hostile;
mod http2;
mod impact;
mod locus;
mod metrics;
mod openapi;
mod operations;
mod overload;
mod plots;
mod readme;
mod redis;
mod rigid;
mod roots;
mod severity;
mod shutdown;
mod slow_clients;
mod streamed;
mod study;
mod summary;
mod sweep;
mod uncertainty;
