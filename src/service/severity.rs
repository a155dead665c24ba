//! `POST /severity`: head injury criteria of any acceleration pulse.

use crate::contract::answer::{CriteriaResponse, FilterResponse, SeverityResponse};
use crate::contract::severity::{SeverityCase, SeverityInput};
use crate::contract::{Contract, Problem, Request};
use crate::domain::FieldError;
use crate::severity;

/// Parses, validates and answers one request body: the exact bytes of a 200 answer of
/// `POST /severity`, or the problem it would answer.
///
/// # Errors
/// The [`Problem`] of a malformed (400) or invalid (422) body.
pub fn severity_body(body: &[u8], contract: &Contract) -> Result<Vec<u8>, Problem> {
    let request =
        crate::contract::severity::SeverityRequest::from_json_slice(body, &contract.validator)?;
    let response = severity(&request)?;
    serde_json::to_vec(&response).map_err(|e| {
        tracing::error!(error = %e, "cannot serialize the answer");
        Problem::internal()
    })
}

/// The answer of `POST /severity` for a validated request.
///
/// # Errors
/// An `invalid-request` problem naming the record's values (`acceleration` or `force`) when
/// a criterion overflows the floating-point range: the samples are finite, but no physical
/// pulse has an acceleration near 1e123 g.
pub fn severity(request: &SeverityCase) -> Result<SeverityResponse, Problem> {
    let criteria = severity::Criteria::of(request.pulse());
    if !criteria.is_finite() {
        let field = match request.input() {
            SeverityInput::Acceleration(_) => "acceleration",
            SeverityInput::Force { .. } => "force",
        };
        return Err(Problem::invalid(vec![FieldError::new(
            field,
            "the criteria of this record overflow the floating-point range (HIC or GSI above \
             1.8e308): its accelerations are far beyond any physical pulse",
        )]));
    }
    Ok(SeverityResponse {
        samples: request.pulse().time().len(),
        filter: request.filter().map(|class| FilterResponse {
            cfc: class.number(),
            method: severity::filter::METHOD.to_owned(),
        }),
        criteria: CriteriaResponse::from(&criteria),
    })
}
