//! The numeric fields of an /impact request, read from its schema: the fields a sweep or an
//! uncertainty request may vary, with their units and bounds.

use super::check::{unit_of, Validator};
use serde_json::Value;

/// The numeric leaves of the ImpactRequest schema, by path, with their units.
pub(crate) fn numeric_fields(validator: &Validator) -> Vec<(String, String)> {
    numeric_field_schemas(validator)
        .into_iter()
        .map(|field| (field.path, field.unit))
        .collect()
}

/// The property names of component `name`, in the order of its schema.
pub(crate) fn property_names(validator: &Validator, name: &str) -> Vec<String> {
    validator
        .component(name)
        .get("properties")
        .and_then(Value::as_object)
        .map(|p| p.keys().cloned().collect())
        .unwrap_or_default()
}

/// A numeric field of an /impact request as its schema states it.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericField {
    /// JSON path (`contact.gamma`).
    pub path: String,
    /// Unit, from the description's parenthesis (`1` if none).
    pub unit: String,
    /// The lower bound (`minimum` or `exclusiveMinimum`), if any.
    pub lower: Option<f64>,
    /// The upper bound (`maximum` or `exclusiveMaximum`), if any.
    pub upper: Option<f64>,
    /// Whether the field is an integer (a count).
    pub integer: bool,
}

/// The numeric leaves of the ImpactRequest schema with their units and bounds, in the order
/// of the schema.
pub fn numeric_field_schemas(validator: &Validator) -> Vec<NumericField> {
    let mut out = Vec::new();
    leaves(
        validator,
        validator.component("ImpactRequest"),
        "",
        &mut out,
    );
    out
}

fn leaves(validator: &Validator, schema: &Value, path: &str, out: &mut Vec<NumericField>) {
    let resolve = |schema: &Value| -> Value {
        let mut schema = schema.clone();
        while let Some(name) = schema
            .get("$ref")
            .and_then(Value::as_str)
            .and_then(|r| r.rsplit('/').next())
        {
            schema = validator.component(name).clone();
        }
        schema
    };
    let schema = resolve(schema);
    let alternatives = schema
        .get("oneOf")
        .or_else(|| schema.get("allOf"))
        .and_then(Value::as_array);
    if let Some(alternatives) = alternatives {
        for alternative in alternatives {
            leaves(validator, alternative, path, out);
        }
        return;
    }
    if let Some(properties) = schema.get("properties").and_then(Value::as_object) {
        for (name, property) in properties {
            let child = if path.is_empty() {
                name.clone()
            } else {
                format!("{path}.{name}")
            };
            let resolved = resolve(property);
            let numeric = match resolved.get("type") {
                Some(Value::String(t)) => t == "number" || t == "integer",
                Some(Value::Array(ts)) => ts.iter().any(|t| t == "number" || t == "integer"),
                _ => false,
            };
            if numeric {
                let unit = resolved
                    .get("description")
                    .and_then(Value::as_str)
                    .and_then(unit_of)
                    .unwrap_or("1");
                let bound = |keys: [&str; 2]| {
                    keys.iter()
                        .find_map(|k| resolved.get(*k).and_then(Value::as_f64))
                };
                let integer = match resolved.get("type") {
                    Some(Value::String(t)) => t == "integer",
                    Some(Value::Array(ts)) => ts.iter().any(|t| t == "integer"),
                    _ => false,
                };
                if !out.iter().any(|f| f.path == child) {
                    out.push(NumericField {
                        path: child,
                        unit: unit.to_owned(),
                        lower: bound(["minimum", "exclusiveMinimum"]),
                        upper: bound(["maximum", "exclusiveMaximum"]),
                        integer,
                    });
                }
            } else {
                leaves(validator, &resolved, &child, out);
            }
        }
    }
}
