//! Integration tests of the service: the real server on 127.0.0.1:0, real HTTP via reqwest.

mod helpers;

mod batch;
mod cache;
mod cli;
mod errors;
mod hostile;
mod impact;
mod locus;
mod metrics;
mod openapi;
mod operations;
mod overload;
mod plots;
mod roots;
mod severity;
mod shutdown;
mod sweep;
