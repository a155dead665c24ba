//! The one set of helpers of the integration tests: the server and its client ([`server`]),
//! the reference cases ([`cases`]), problem answers ([`problem`]), /metrics ([`metrics`]) and
//! relative errors (here). Random cases draw from the library's seeded generator,
//! `head_impact::math::Rng`.

mod binary;
mod cases;
mod metrics;
mod problem;
mod server;

pub use binary::{
    client_runtime, cpu_seconds, free_port, peak_rss_bytes, run, start_binary_with, thread_count,
    BIN,
};
pub use cases::{batch_inputs_json, case_body, cases, edited_case, near_lip_cases};
pub use metrics::metric_in;
pub use problem::{assert_problem, assert_problem_body, error_fields};
pub use server::{dechunk, read_response, spawn_app, spawn_app_with, test_settings, TestApp};

/// The checks of the default contract (the limits of `config/default.toml`).
pub fn validator() -> &'static head_impact::contract::check::Validator {
    static CONTRACT: std::sync::OnceLock<head_impact::contract::Contract> =
        std::sync::OnceLock::new();
    &CONTRACT
        .get_or_init(|| {
            head_impact::contract::Contract::new(head_impact::contract::Limits::default())
        })
        .validator
}

/// The committed OpenAPI document.
pub const OPENAPI_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");

/// Relative difference of two numbers, |a - b| / max(|a|, |b|): 0 if they are equal and
/// finite, NaN (failing every bound) if either is NaN or both are the same infinity.
pub fn relative(a: f64, b: f64) -> f64 {
    if a == b && a.is_finite() {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Relative error of `value` against a `reference`: |value - reference| / |reference|.
pub fn relative_to(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / reference.abs()
}
