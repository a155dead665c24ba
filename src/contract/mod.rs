//! The contract: every request and response type, declared once.
//!
//! Each type derives serde and `ToSchema` on the same struct, each field with its unit (in the
//! parenthesis of its description), bounds and example. The schemas are the OpenAPI document's
//! and what every request is checked against ([`check`]), so parsing, validation, the document
//! and every field list (the sweepable fields, the plots' units) come from these declarations.
//! Turning a checked request into the domain's types adds the rules that span fields.

pub mod answer;
pub mod check;
pub mod fields;
pub mod fit;
pub mod impact;
mod json;
pub mod limits;
pub mod locus;
pub mod many;
pub mod problem;
pub mod registry;
pub mod request;
pub mod roots;
pub mod severity;
pub(crate) mod shown;
pub mod study;
pub mod sweep;
pub mod uncertainty;

pub use impact::{ImpactRequest, ScenarioRequest};
pub use limits::Limits;
pub use problem::{Problem, ProblemKind};
pub use registry::Contract;
pub use request::{parse_with, Request, RequestError};
