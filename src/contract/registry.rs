//! The schemas of every request type, with the configured limits written in: what
//! [`Validator`] enforces and what the published document states.

use super::check::Validator;
use super::fields::numeric_fields;
use super::fit::FitRequest;
use super::impact::{ImpactRequest, ScenarioRequest};
use super::limits::Limits;
use super::locus::LocusRequest;
use super::many::BatchRequest;
use super::severity::SeverityRequest;
use super::sweep::SweepRequest;
use super::uncertainty::{Distribution, UncertaintyRequest};
use serde_json::{Map, Value};
use utoipa::openapi::{RefOr, Schema};
use utoipa::ToSchema;

/// The validator of a configuration's limits, and the numeric fields of an /impact request.
#[derive(Debug, Clone)]
pub struct Contract {
    /// The checks of every request type.
    pub validator: Validator,
    /// The limits they enforce.
    pub limits: Limits,
}

impl Contract {
    /// The contract under `limits`.
    pub fn new(limits: Limits) -> Self {
        let mut schemas = request_schemas();
        limits.apply(&mut schemas);
        Self {
            validator: Validator::new(schemas),
            limits,
        }
    }

    /// Every numeric field of an /impact request by JSON path with its unit, in the order of
    /// the schema (`head.radius` ... `contact.tau_eps`, `head_mass`, `output.samples`,
    /// `output.t_end`): the fields a sweep may vary.
    pub fn numeric_fields(&self) -> Vec<(String, String)> {
        numeric_fields(&self.validator)
    }
}

/// `components.schemas` of the request types and of everything they refer to.
pub fn request_schemas() -> Map<String, Value> {
    let mut collected: Vec<(String, RefOr<Schema>)> = Vec::new();
    fn add<T: ToSchema>(collected: &mut Vec<(String, RefOr<Schema>)>) {
        T::schemas(collected);
        collected.push((T::name().into_owned(), T::schema()));
    }
    add::<ImpactRequest>(&mut collected);
    add::<ScenarioRequest>(&mut collected);
    add::<BatchRequest>(&mut collected);
    add::<SweepRequest>(&mut collected);
    add::<SeverityRequest>(&mut collected);
    add::<LocusRequest>(&mut collected);
    add::<UncertaintyRequest>(&mut collected);
    add::<Distribution>(&mut collected);
    add::<FitRequest>(&mut collected);
    let mut schemas = Map::new();
    for (name, schema) in collected {
        let value = serde_json::to_value(schema).expect("a schema serializes");
        schemas.insert(name, value);
    }
    let fields: Vec<Value> = numeric_fields(&Validator::new(schemas.clone()))
        .into_iter()
        .map(|(path, _)| Value::from(path))
        .collect();
    // Generated clients name each member (openapi-python-client: HEAD_RADIUS for
    // head.radius); head.mass of the rigid model would take the name of the shells' head_mass.
    let names: Vec<Value> = fields
        .iter()
        .filter_map(Value::as_str)
        .map(|path| match path {
            "head.mass" => Value::from("RIGID_HEAD_MASS"),
            _ => Value::from(path.to_uppercase().replace('.', "_")),
        })
        .collect();
    for form in ["SweepValues", "SweepOverRange"] {
        if let Some(parameter) = schemas
            .get_mut(form)
            .and_then(|s| s.pointer_mut("/properties/parameter"))
            .and_then(Value::as_object_mut)
        {
            parameter.insert("enum".to_owned(), Value::Array(fields.clone()));
            parameter.insert("x-enum-varnames".to_owned(), Value::Array(names.clone()));
        }
    }
    // The keys of `vary` are the same field paths, each holding a distribution.
    if let Some(vary) = schemas
        .get_mut("UncertaintyRequest")
        .and_then(|s| s.pointer_mut("/properties/vary"))
        .and_then(Value::as_object_mut)
    {
        let distribution = serde_json::json!({"$ref": "#/components/schemas/Distribution"});
        // Not `output.*`: no figure of the answer depends on the output times.
        let properties: Map<String, Value> = fields
            .iter()
            .filter_map(Value::as_str)
            .filter(|path| !path.starts_with("output."))
            .map(|path| (path.to_owned(), distribution.clone()))
            .collect();
        vary.insert("properties".to_owned(), Value::Object(properties));
        vary.insert("additionalProperties".to_owned(), Value::Bool(false));
        vary.insert("minProperties".to_owned(), Value::from(1));
    }
    schemas
}
