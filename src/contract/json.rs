//! Request bodies to JSON values, with every repeated object member reported.
//!
//! RFC 8259 §4 says the names of an object SHOULD be unique and leaves repeated names to the
//! parser; `serde_json::Value` keeps the last one silently. For an engineering request that is a
//! trap (`{"radius": 0.08, ..., "radius": 0.8}` would be solved with 0.8 and nobody told), so
//! every repeated name is an error naming its path, like any other violated rule.
//!
//! Nesting deeper than serde_json's recursion limit (128) is a syntax error. A number outside
//! the range of f64 (`1e400`) is valid JSON that no field admits: it is an error naming its
//! field, like any other value out of range.

use super::shown;
use crate::domain::FieldError;
use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::map::Entry;
use serde_json::{Map, Number, Value};
use std::fmt;

/// Why a body is not a usable JSON value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JsonError {
    /// The bytes are not JSON (HTTP 400).
    Syntax(String),
    /// A number outside the range of f64, named by its path (HTTP 422).
    OutOfRange(FieldError),
}

/// Parses `body` as JSON.
///
/// # Errors
/// [`JsonError`] if the bytes are not JSON or hold a number beyond f64. Otherwise the value and
/// one [`FieldError`] for each object name that occurs more than once (HTTP 422), named by its
/// path (`head.radius`, `[3].output.times`); such a name keeps its first value.
pub fn parse(body: &[u8]) -> Result<(Value, Vec<FieldError>), JsonError> {
    let mut repeated = Vec::new();
    let mut out_of_range = None;
    let mut deserializer = serde_json::Deserializer::from_slice(body);
    let value = ValueSeed {
        path: &Path::Root,
        repeated: &mut repeated,
        out_of_range: &mut out_of_range,
    }
    .deserialize(&mut deserializer);
    let value = match value {
        Ok(value) => value,
        Err(e) => {
            return Err(match out_of_range {
                Some(field) => JsonError::OutOfRange(FieldError::new(
                    field,
                    "is outside the range of a 64-bit float (magnitude up to about 1.8e308)",
                )),
                None => JsonError::Syntax(e.to_string()),
            })
        }
    };
    deserializer
        .end()
        .map_err(|e| JsonError::Syntax(e.to_string()))?;
    Ok((value, repeated))
}

/// serde_json's message for a number beyond f64.
fn is_out_of_range(error: &impl fmt::Display) -> bool {
    error.to_string().starts_with("number out of range")
}

/// Where a value sits in the document; built on the stack only as deep as the parse goes.
enum Path<'a> {
    Root,
    Member(&'a Path<'a>, &'a str),
    Element(&'a Path<'a>, usize),
}

impl fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Path::Root => Ok(()),
            Path::Member(Path::Root, name) => write!(f, "{}", shown::text(name)),
            Path::Member(parent, name) => write!(f, "{parent}.{}", shown::text(name)),
            Path::Element(parent, index) => write!(f, "{parent}[{index}]"),
        }
    }
}

struct ValueSeed<'p, 'e> {
    path: &'p Path<'p>,
    repeated: &'e mut Vec<FieldError>,
    /// The path of the first number beyond f64 (innermost first: set once).
    out_of_range: &'e mut Option<String>,
}

impl<'de> DeserializeSeed<'de> for ValueSeed<'_, '_> {
    type Value = Value;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Value, D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for ValueSeed<'_, '_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Value, E> {
        Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom("number out of range"))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
        loop {
            let path = Path::Element(self.path, items.len());
            let seed = ValueSeed {
                path: &path,
                repeated: &mut *self.repeated,
                out_of_range: &mut *self.out_of_range,
            };
            match seq.next_element_seed(seed) {
                Ok(Some(item)) => items.push(item),
                Ok(None) => return Ok(Value::Array(items)),
                Err(e) => {
                    if is_out_of_range(&e) && self.out_of_range.is_none() {
                        *self.out_of_range = Some(path.to_string());
                    }
                    return Err(e);
                }
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut members = Map::new();
        while let Some(name) = map.next_key::<String>()? {
            let path = Path::Member(self.path, &name);
            let value = match map.next_value_seed(ValueSeed {
                path: &path,
                repeated: &mut *self.repeated,
                out_of_range: &mut *self.out_of_range,
            }) {
                Ok(value) => value,
                Err(e) => {
                    if is_out_of_range(&e) && self.out_of_range.is_none() {
                        *self.out_of_range = Some(path.to_string());
                    }
                    return Err(e);
                }
            };
            // One look-up of the name, not one to test and another to insert.
            match members.entry(name) {
                Entry::Vacant(vacant) => {
                    vacant.insert(value);
                }
                Entry::Occupied(occupied) => {
                    let field = Path::Member(self.path, occupied.key()).to_string();
                    // Report a name once however often it repeats.
                    if !self.repeated.iter().any(|e| e.field == field) {
                        self.repeated.push(FieldError::new(
                            field,
                            "occurs more than once in its object; JSON names must be unique \
                             (RFC 8259 section 4), so it is not clear which value is meant",
                        ));
                    }
                }
            }
        }
        Ok(Value::Object(members))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repeated_fields(body: &str) -> Vec<String> {
        parse(body.as_bytes())
            .unwrap()
            .1
            .into_iter()
            .map(|e| e.field)
            .collect()
    }

    #[test]
    fn values_equal_serde_json_values() {
        let body = r#"{"a": [1, -2, 3.5e-300, true, null, "x\u00e9"], "b": {"c": {}}, "d": []}"#;
        let (value, repeated) = parse(body.as_bytes()).unwrap();
        assert!(repeated.is_empty());
        assert_eq!(value, serde_json::from_str::<Value>(body).unwrap());
    }

    #[test]
    fn repeated_names_are_reported_with_their_paths() {
        assert_eq!(
            repeated_fields(r#"{"head": {"radius": 1, "radius": 2, "radius": 3}, "x": 1, "x": 2}"#),
            ["head.radius", "x"]
        );
        assert_eq!(
            repeated_fields(r#"[{"a": 1}, {"output": {"times": [0], "times": [1]}}]"#),
            ["[1].output.times"]
        );
        assert!(repeated_fields(r#"{"a": {"b": 1}, "c": {"b": 1}}"#).is_empty());
    }

    #[test]
    fn the_first_value_of_a_repeated_name_is_kept_and_flagged() {
        let (value, repeated) = parse(br#"{"v": 1, "v": 2}"#).unwrap();
        assert_eq!(value["v"], 1);
        assert_eq!(repeated.len(), 1);
    }

    #[test]
    fn long_names_are_cut_in_paths() {
        let name = "k".repeat(10_000);
        let body = format!(r#"{{"{name}": 1, "{name}": 2}}"#);
        let fields = repeated_fields(&body);
        assert_eq!(fields.len(), 1);
        assert_eq!(fields[0].len(), shown::SHOWN_CHARS + 3);
    }

    #[test]
    fn numbers_beyond_f64_are_named_by_their_path() {
        for (body, field) in [
            (
                r#"{"head": {"youngs_modulus": 1e400}}"#,
                "head.youngs_modulus",
            ),
            (r#"{"output": {"times": [0, -1e999]}}"#, "output.times[1]"),
        ] {
            match parse(body.as_bytes()) {
                Err(JsonError::OutOfRange(e)) => assert_eq!(e.field, field),
                other => panic!("{body}: {other:?}"),
            }
        }
    }

    #[test]
    fn syntax_errors_and_excessive_nesting_are_errors() {
        assert!(parse(b"{\"a\": 1,}").is_err());
        assert!(parse(b"{} {}").is_err());
        let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        let JsonError::Syntax(message) = parse(deep.as_bytes()).unwrap_err() else {
            panic!("deep nesting is a syntax error");
        };
        assert!(message.contains("recursion limit"), "{message}");
        let fine = format!("{}{}", "[".repeat(100), "]".repeat(100));
        assert!(parse(fine.as_bytes()).is_ok());
    }
}
