//! `POST /impact/batch`: a JSON array of `/impact` requests, each validated on its own.

use crate::contract::{Contract, ImpactRequest, Problem, RequestError};
use crate::domain::{FieldError, ImpactCase};
use serde_json::Value;

/// The items of a batch body: each a validated computation or the problem `POST /impact` would
/// answer for it.
///
/// # Errors
/// 400 when the body is not JSON; 422 naming the `request body` when it is not an array or
/// holds more than `limits.max_batch` requests.
pub fn batch_items(
    body: &[u8],
    contract: &Contract,
) -> Result<Vec<Result<ImpactCase, Problem>>, Problem> {
    let (value, repeated) = crate::contract::request::parse_json(body)?;
    if !repeated.is_empty() {
        return Err(RequestError::Invalid(repeated).into());
    }
    let invalid =
        |message: String| Problem::invalid(vec![FieldError::new("request body", message)]);
    let Value::Array(items) = value else {
        return Err(invalid(format!(
            "must be a JSON array of /impact requests, got {}",
            crate::contract::shown::kind(&value)
        )));
    };
    let max_items = contract.limits.max_batch;
    if items.len() > max_items {
        return Err(invalid(format!(
            "holds {} requests; at most {max_items} are allowed (limits.max_batch)",
            items.len()
        )));
    }
    Ok(items
        .iter()
        .map(|item| ImpactRequest::validate(item, &contract.validator).map_err(Problem::invalid))
        .collect())
}
