//! The one parse-and-validate step of every request: the body parsed into a JSON value (its
//! repeated names kept as faults), then validated by the request type, every fault of both
//! listed together, repeated names first. A request type says only how a parsed value becomes
//! its validated computation ([`Request::from_value`]).

use super::check::Validator;
use super::json::{self, JsonError};
use crate::domain::FieldError;
use serde_json::Value;

/// Why a request body could not be turned into a validated computation.
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// The body is not JSON (HTTP 400).
    Syntax(String),
    /// The body is JSON but breaks rules of the contract (HTTP 422); all of them are listed.
    Invalid(Vec<FieldError>),
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RequestError::Syntax(message) => write!(f, "malformed JSON: {message}"),
            RequestError::Invalid(errors) => {
                write!(f, "invalid request:")?;
                for e in errors {
                    write!(f, " {e};")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for RequestError {}

/// Parses `body` into a JSON value, repeated names and numbers beyond f64 as field errors.
///
/// # Errors
/// [`RequestError::Syntax`] for bytes that are not JSON; [`RequestError::Invalid`] for a number
/// beyond f64. Repeated names come back beside the value, to be listed with the other faults.
pub fn parse_json(body: &[u8]) -> Result<(Value, Vec<FieldError>), RequestError> {
    json::parse(body).map_err(|e| match e {
        JsonError::Syntax(message) => RequestError::Syntax(message),
        JsonError::OutOfRange(error) => RequestError::Invalid(vec![error]),
    })
}

/// A request type of the contract and the validated computation it becomes.
pub trait Request {
    /// The validated computation.
    type Case;

    /// Validates a parsed JSON value.
    ///
    /// # Errors
    /// Every violated rule of the request, each naming its field.
    fn from_value(value: Value, validator: &Validator) -> Result<Self::Case, Vec<FieldError>>;

    /// Parses and validates a request body ([`parse_with`]).
    ///
    /// # Errors
    /// [`RequestError::Syntax`] if the bytes are not JSON, [`RequestError::Invalid`] with every
    /// violated rule otherwise (repeated names first).
    fn from_json_slice(body: &[u8], validator: &Validator) -> Result<Self::Case, RequestError> {
        parse_with(body, |value| Self::from_value(value, validator))
    }
}

/// Parses `body` and validates its value with `validate`, listing the repeated names of the
/// body before the faults `validate` finds.
///
/// # Errors
/// [`RequestError::Syntax`] if the bytes are not JSON, [`RequestError::Invalid`] with every
/// fault otherwise.
pub fn parse_with<T>(
    body: &[u8],
    validate: impl FnOnce(Value) -> Result<T, Vec<FieldError>>,
) -> Result<T, RequestError> {
    let (value, mut errors) = parse_json(body)?;
    match validate(value) {
        Ok(case) if errors.is_empty() => Ok(case),
        Ok(_) => Err(RequestError::Invalid(errors)),
        Err(more) => {
            errors.extend(more);
            Err(RequestError::Invalid(errors))
        }
    }
}

/// Sets `path` (`parent.key` or `key`) of `request` to `value`, creating the parent object
/// when the request lacks it; a parent that is not an object is left alone, for validation to
/// report.
pub(crate) fn set_path(request: &mut serde_json::Map<String, Value>, path: &str, value: Value) {
    match path.split_once('.') {
        None => {
            request.insert(path.to_owned(), value);
        }
        Some((parent, key)) => {
            let slot = request
                .entry(parent.to_owned())
                .or_insert_with(|| Value::Object(serde_json::Map::new()));
            if slot.is_null() {
                *slot = Value::Object(serde_json::Map::new());
            }
            if let Some(object) = slot.as_object_mut() {
                object.insert(key.to_owned(), value);
            }
        }
    }
}
