//! # head-impact
//!
//! Contact force of a blunt impact on the human head, modelled as two colliding thin spherical
//! shells whose contact disk obeys a fractional-derivative standard linear solid
//! (Rossikhin & Shitikova, Cent. Eur. J. Phys. 11 (2013) 760-778). The layers import one way:
//!
//! - [`math`]: the error function, the normal distribution, t and chi-square quantiles and
//!   the seeded random generator (imports nothing of the crate);
//! - [`domain`]: the scenario in SI units, built valid (no serde, no HTTP);
//! - [`solver`]: the Laplace-domain solution, its poles and the branch-cut integral;
//! - [`severity`]: injury criteria of a sampled acceleration pulse;
//! - [`contract`]: every request and response type, declared once, and its checks;
//! - [`service`]: the whole computation of each operation (contract in, contract out);
//! - [`plot`]: SVG and CSV of the answers;
//! - [`engine`]: what every entry point shares (cache, solver permits, jobs, streams; no HTTP);
//! - [`api`]: the HTTP service (axum) on the engine; [`config`] the settings, [`telemetry`] the logger.
#![forbid(unsafe_code)]

pub mod api;
pub mod config;
pub mod contract;
pub mod domain;
pub mod engine;
pub mod math;
pub mod plot;
pub mod service;
pub mod severity;
pub mod solver;
pub mod telemetry;

pub use solver::SolveError;
