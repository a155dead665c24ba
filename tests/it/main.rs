//! The integration tests, one crate (`cargo test --test it [filter]`): one module per subject
//! and one set of helpers in [`common`].
//!
//! - [`api`]: the service over HTTP (one module per route or concern) and the binary's CLI.
//! - [`reference`]: the solver against the 30-digit reference answers.
//! - [`independent`]: the solver against methods that share none of its code.
//! - [`validation`]: request validation below HTTP.
//! - [`fuzz_fields`]: solver fuzzing below HTTP.
//! - [`severity`]: the injury criteria below HTTP.
//! - [`rigid`]: the rigid-body model against closed forms, an ODE and an independent inversion.
//! - [`fields`]: the field table against the domain, the cache key and the answers.
//! - [`fit`]: the parameter fit below HTTP.
//! - [`sensitivities`]: the exact derivatives of POST /impact against central differences.

mod common;

mod api;
mod fields;
mod fit;
mod fuzz_fields;
mod independent;
mod reference;
mod rigid;
mod sensitivities;
mod severity;
mod validation;
