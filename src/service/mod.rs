//! The whole computation behind each operation, without HTTP: contract in, contract out.
//!
//! `api` calls these on its solver pool; `head-impact solve` calls [`impact::impact`]
//! directly.

pub mod batch;
pub mod cancel;
pub mod contact_pulse;
pub mod fit;
pub mod impact;
pub mod locus;
pub mod ndjson;
pub mod roots;
pub mod sampling;
pub mod sensitivities;
pub mod severity;
pub mod study;
pub mod sweep;
pub mod uncertainty;
pub mod warnings;

pub use impact::impact;
