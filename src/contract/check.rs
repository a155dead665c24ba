//! Every request is checked against the JSON Schema the OpenAPI document publishes for it.
//!
//! The request types of this module tree derive `ToSchema`; their schemas (with the bounds the
//! configuration sets, see [`super::limits`]) are both what `GET /openapi.json` serves and what
//! [`Validator`] enforces, so a request the document admits is refused only for the rules JSON
//! Schema cannot state (velocity order, e0 <= e_inf, radii, increasing times), and the document
//! never admits what the server refuses field by field.
//!
//! Unlike a deserializer, the walk does not stop at the first fault: every violated keyword is
//! one [`FieldError`] naming the JSON path of its field, with the field's unit (read from the
//! `(unit)` of its description, see [`unit_of`]). The keywords understood are those utoipa
//! emits: `$ref`, `allOf`, `oneOf`, `type` (one or a list), `enum`, `minimum`, `maximum`,
//! `exclusiveMinimum`, `exclusiveMaximum`, `properties`, `required`, `additionalProperties:
//! false`, `items`, `minItems`, `maxItems`.

use super::shown::{self, kind};
use crate::domain::{FieldError, Num};
use serde_json::{Map, Value};
use std::collections::HashMap;

/// At most this many errors about the entries of one array are listed.
const MAX_ENTRY_ERRORS: usize = 20;

/// Where a walk puts the violations it finds: every one with its message
/// ([`Vec<FieldError>`]), or only their number ([`Count`]). A walk that only asks whether a
/// value holds (an alternative of a `oneOf` tried, a body against its other form) makes no
/// message: formatting the messages of the alternatives a valid request does not take cost
/// most of its validation.
trait Findings {
    /// Records a violation; `error` makes it, called only if the messages are kept.
    fn add(&mut self, error: impl FnOnce() -> FieldError);
    /// How many were recorded.
    fn count(&self) -> usize;
    /// The list of messages, if they are kept.
    fn messages(&mut self) -> Option<&mut Vec<FieldError>>;
}

impl Findings for Vec<FieldError> {
    fn add(&mut self, error: impl FnOnce() -> FieldError) {
        self.push(error());
    }
    fn count(&self) -> usize {
        self.len()
    }
    fn messages(&mut self) -> Option<&mut Vec<FieldError>> {
        Some(self)
    }
}

/// The number of violations only.
#[derive(Default)]
struct Count(usize);

impl Findings for Count {
    fn add(&mut self, _: impl FnOnce() -> FieldError) {
        self.0 += 1;
    }
    fn count(&self) -> usize {
        self.0
    }
    fn messages(&mut self) -> Option<&mut Vec<FieldError>> {
        None
    }
}

/// The schemas of the request types, by component name, and the same schemas compiled for the
/// walk.
///
/// The walk reads a dozen keywords of every schema it passes: they are compiled into `Node`s,
/// read once here, rather than looked up by name in the JSON form on every request. A
/// message is made only for what the answer reports ([`Findings`]). With both, parsing and
/// validating the first reference case's POST /impact body costs 7.2 µs (`cargo bench
/// --bench solve -- parse`).
#[derive(Debug, Clone, Default)]
pub struct Validator {
    schemas: Map<String, Value>,
    /// The compiled schemas: the components first, in the order of `schemas`, then the inline
    /// schemas they hold.
    nodes: Vec<Node>,
    /// The index of each component in `nodes`.
    components: HashMap<String, usize>,
}

/// One schema with the keywords the walk understands, its sub-schemas by index.
#[derive(Debug, Clone, Default)]
struct Node {
    /// The component this whole schema refers to (`$ref`; the other keywords are ignored).
    reference: Option<usize>,
    /// The component's name: the title of a referring `oneOf` alternative without `title`.
    component: Option<String>,
    title: Option<String>,
    /// The description, which states the unit of a number.
    description: Option<String>,
    all_of: Option<Vec<usize>>,
    one_of: Option<Vec<usize>>,
    /// `type`, a name or a list of names, as written.
    types: Option<Value>,
    allowed: Option<Vec<Value>>,
    minimum: Option<f64>,
    exclusive_minimum: Option<f64>,
    maximum: Option<f64>,
    exclusive_maximum: Option<f64>,
    /// The properties in the schema's order, each with its schema.
    properties: Option<Vec<(String, usize)>>,
    required: Option<Vec<String>>,
    /// `additionalProperties: false`.
    closed: bool,
    min_items: Option<u64>,
    max_items: Option<u64>,
    items: Option<usize>,
}

impl Node {
    fn property(&self, name: &str) -> Option<usize> {
        self.properties
            .as_ref()?
            .iter()
            .find(|(known, _)| known == name)
            .map(|&(_, node)| node)
    }

    fn property_names(&self) -> Vec<&str> {
        self.properties
            .iter()
            .flatten()
            .map(|(name, _)| name.as_str())
            .collect()
    }

    fn required(&self) -> &[String] {
        self.required.as_deref().unwrap_or_default()
    }

    /// Whether it is a number or an integer (possibly nullable).
    fn is_numeric(&self) -> bool {
        match &self.types {
            Some(Value::String(t)) => t == "number" || t == "integer",
            Some(Value::Array(ts)) => ts.iter().any(|t| t == "number" || t == "integer"),
            _ => false,
        }
    }
}

/// The component a schema refers to by `$ref`, by name.
fn reference_of(schema: &Value) -> Option<&str> {
    let reference = schema.get("$ref")?.as_str()?;
    Some(reference.rsplit('/').next().unwrap_or(reference))
}

/// Compiles the schemas' JSON form into [`Node`]s.
struct Compiler<'a> {
    nodes: Vec<Node>,
    components: &'a HashMap<String, usize>,
}

impl Compiler<'_> {
    /// # Panics
    /// If a `$ref` names no component: a bug of the contract, found when it is built.
    fn component(&self, name: &str) -> usize {
        *self
            .components
            .get(name)
            .unwrap_or_else(|| panic!("the contract has no schema {name}"))
    }

    /// The index of `schema`: its component's if it is a `$ref`, a new node's otherwise.
    fn schema(&mut self, schema: &Value) -> usize {
        if let Some(name) = reference_of(schema) {
            return self.component(name);
        }
        let node = self.node(schema);
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    fn node(&mut self, schema: &Value) -> Node {
        let text = |key: &str| schema.get(key).and_then(Value::as_str).map(str::to_owned);
        let title = text("title");
        if let Some(name) = reference_of(schema) {
            return Node {
                reference: Some(self.component(name)),
                title,
                ..Node::default()
            };
        }
        let number = |key: &str| schema.get(key).and_then(Value::as_f64);
        let count = |key: &str| schema.get(key).and_then(Value::as_u64);
        let list = |key: &str| schema.get(key).and_then(Value::as_array);
        Node {
            reference: None,
            component: None,
            title,
            description: text("description"),
            all_of: list("allOf").map(|parts| parts.iter().map(|p| self.schema(p)).collect()),
            one_of: list("oneOf").map(|parts| parts.iter().map(|p| self.schema(p)).collect()),
            types: schema.get("type").cloned(),
            allowed: list("enum").cloned(),
            minimum: number("minimum"),
            exclusive_minimum: number("exclusiveMinimum"),
            maximum: number("maximum"),
            exclusive_maximum: number("exclusiveMaximum"),
            properties: schema
                .get("properties")
                .and_then(Value::as_object)
                .map(|p| p.iter().map(|(n, s)| (n.clone(), self.schema(s))).collect()),
            required: list("required").map(|names| {
                names
                    .iter()
                    .filter_map(Value::as_str)
                    .map(str::to_owned)
                    .collect()
            }),
            closed: schema.get("additionalProperties") == Some(&Value::Bool(false)),
            min_items: count("minItems"),
            max_items: count("maxItems"),
            items: schema.get("items").map(|items| self.schema(items)),
        }
    }
}

impl Validator {
    /// A validator of the components `schemas` (`components.schemas` of the document).
    ///
    /// # Panics
    /// If a `$ref` names no component of `schemas`: a bug of the contract.
    pub fn new(schemas: Map<String, Value>) -> Self {
        let components: HashMap<String, usize> = schemas
            .keys()
            .enumerate()
            .map(|(index, name)| (name.clone(), index))
            .collect();
        let mut compiler = Compiler {
            nodes: vec![Node::default(); schemas.len()],
            components: &components,
        };
        for (index, (name, schema)) in schemas.iter().enumerate() {
            let mut node = compiler.node(schema);
            node.component = Some(name.clone());
            compiler.nodes[index] = node;
        }
        let nodes = compiler.nodes;
        Self {
            schemas,
            nodes,
            components,
        }
    }

    /// The schemas it checks against.
    pub fn schemas(&self) -> &Map<String, Value> {
        &self.schemas
    }

    /// The schema of component `name`.
    ///
    /// # Panics
    /// If there is no such component: a bug of the contract, not of the request.
    pub fn component(&self, name: &str) -> &Value {
        self.schemas
            .get(name)
            .unwrap_or_else(|| panic!("the contract has no schema {name}"))
    }

    /// Every violation of component `name` by `value`, paths prefixed by `prefix`.
    ///
    /// # Panics
    /// If there is no such component.
    pub fn check(&self, name: &str, value: &Value, prefix: &str) -> Vec<FieldError> {
        let mut errors = Vec::new();
        self.walk(
            self.index_of(name),
            value,
            &Path::Root(prefix),
            None,
            &mut errors,
        );
        errors
    }

    /// Whether `value` holds to component `name`: [`Validator::check`] finds nothing (no
    /// message is made).
    ///
    /// # Panics
    /// If there is no such component.
    pub fn holds(&self, name: &str, value: &Value) -> bool {
        let mut count = Count::default();
        self.walk(
            self.index_of(name),
            value,
            &Path::Root(""),
            None,
            &mut count,
        );
        count.0 == 0
    }

    /// The node of component `name`.
    ///
    /// # Panics
    /// If there is no such component.
    fn index_of(&self, name: &str) -> usize {
        *self
            .components
            .get(name)
            .unwrap_or_else(|| panic!("the contract has no schema {name}"))
    }

    /// The node a schema stands for, its references followed.
    fn resolve(&self, index: usize) -> &Node {
        let mut node = &self.nodes[index];
        while let Some(target) = node.reference {
            node = &self.nodes[target];
        }
        node
    }

    fn walk(
        &self,
        index: usize,
        value: &Value,
        path: &Path<'_>,
        unit: Option<&str>,
        errors: &mut impl Findings,
    ) {
        let schema = self.resolve(index);
        // The description that states the unit; read only if a message needs it.
        let unit = schema.description.as_deref().or(unit);
        for &part in schema.all_of.iter().flatten() {
            self.walk(part, value, path, unit, errors);
        }
        if let Some(alternatives) = &schema.one_of {
            self.one_of(alternatives, value, path, unit, errors);
        }
        if let Some(types) = &schema.types {
            if !type_matches(types, value) {
                errors.add(|| {
                    FieldError::new(
                        path.shown(),
                        format!(
                            "must be {}{}, got {}",
                            type_words(types),
                            unit_words(unit.and_then(unit_of)),
                            kind(value)
                        ),
                    )
                });
                return;
            }
        }
        if let Some(allowed) = &schema.allowed {
            if !allowed.iter().any(|a| same(a, value)) {
                errors.add(|| {
                    let listed: Vec<String> = allowed.iter().map(shown::value).collect();
                    FieldError::new(
                        path.shown(),
                        format!(
                            "must be one of {}, got {}",
                            listed.join(", "),
                            shown::value(value)
                        ),
                    )
                });
                return;
            }
        }
        match value {
            Value::Number(n) => {
                let x = n.as_f64().unwrap_or(f64::NAN);
                Self::bounds(schema, x, path, unit, errors);
            }
            Value::Object(members) => self.object(schema, members, path, errors),
            Value::Array(items) => self.array(schema, items, path, errors),
            _ => {}
        }
    }

    fn bounds(
        schema: &Node,
        x: f64,
        path: &Path<'_>,
        unit: Option<&str>,
        errors: &mut impl Findings,
    ) {
        let broken = [
            ("at least", schema.minimum.filter(|&m| x < m)),
            ("greater than", schema.exclusive_minimum.filter(|&m| x <= m)),
            ("at most", schema.maximum.filter(|&m| x > m)),
            ("less than", schema.exclusive_maximum.filter(|&m| x >= m)),
        ];
        let Some((words, limit)) = broken
            .into_iter()
            .find_map(|(words, limit)| limit.map(|limit| (words, limit)))
        else {
            return;
        };
        errors.add(|| {
            let rules: Vec<String> = [
                schema.minimum.map(|m| format!(">= {}", Num(m))),
                schema.exclusive_minimum.map(|m| format!("> {}", Num(m))),
                schema.maximum.map(|m| format!("<= {}", Num(m))),
                schema.exclusive_maximum.map(|m| format!("< {}", Num(m))),
            ]
            .into_iter()
            .flatten()
            .collect();
            FieldError::new(
                path.shown(),
                format!(
                    "must be {words} {}{} (range: {}), got {}",
                    Num(limit),
                    unit_words(unit.and_then(unit_of)),
                    rules.join(" and "),
                    Num(x)
                ),
            )
        });
    }

    fn object(
        &self,
        schema: &Node,
        members: &Map<String, Value>,
        path: &Path<'_>,
        errors: &mut impl Findings,
    ) {
        if let Some(required) = &schema.required {
            for name in required {
                if !members.contains_key(name) {
                    errors.add(|| {
                        // Only a number has a unit; an object's parenthesis is something else.
                        let unit = schema
                            .property(name)
                            .map(|p| self.resolve(p))
                            .filter(|p| p.is_numeric())
                            .and_then(|p| p.description.as_deref());
                        FieldError::new(
                            Path::Member(path, name).to_string(),
                            format!("is required{}", unit_words(unit.and_then(unit_of))),
                        )
                    });
                }
            }
        }
        for (name, member) in members {
            match schema.property(name) {
                Some(property) => {
                    self.walk(property, member, &Path::Member(path, name), None, errors)
                }
                None if schema.closed => {
                    errors.add(|| {
                        FieldError::new(
                            Path::Member(path, &shown::text(name)).to_string(),
                            format!(
                                "unknown field; expected one of: {}",
                                schema.property_names().join(", ")
                            ),
                        )
                    });
                }
                None => {}
            }
        }
    }

    fn array(&self, schema: &Node, items: &[Value], path: &Path<'_>, errors: &mut impl Findings) {
        if let Some(least) = schema.min_items.filter(|&m| (items.len() as u64) < m) {
            errors.add(|| {
                FieldError::new(
                    path.shown(),
                    format!("must hold at least {least} entries, got {}", items.len()),
                )
            });
            return;
        }
        if let Some(most) = schema.max_items.filter(|&m| items.len() as u64 > m) {
            errors.add(|| {
                FieldError::new(
                    path.shown(),
                    format!("holds {} entries; at most {most} are allowed", items.len()),
                )
            });
            return;
        }
        let Some(item_schema) = schema.items else {
            return;
        };
        let before = errors.count();
        for (i, item) in items.iter().enumerate() {
            if errors.count() - before >= MAX_ENTRY_ERRORS {
                break;
            }
            self.walk(item_schema, item, &Path::Element(path, i), None, errors);
        }
    }

    /// Exactly one alternative must hold. `null` beside one alternative is how an optional
    /// property is written; for either-or objects the errors reported are those of the
    /// alternative the value looks most like, and a member of another alternative is named as
    /// such. The alternatives are first only counted; their messages are made when none or
    /// several hold and the messages are kept.
    fn one_of(
        &self,
        alternatives: &[usize],
        value: &Value,
        path: &Path<'_>,
        unit: Option<&str>,
        findings: &mut impl Findings,
    ) {
        let holding = alternatives
            .iter()
            .filter(|&&alternative| {
                let mut count = Count::default();
                self.walk(alternative, value, path, unit, &mut count);
                count.0 == 0
            })
            .count();
        if holding == 1 {
            return;
        }
        let Some(errors) = findings.messages() else {
            findings.add(|| FieldError::new(path.shown(), "matches no alternative or several"));
            return;
        };
        let names: Vec<&str> = alternatives.iter().map(|&a| self.title_of(a)).collect();
        if holding > 1 {
            errors.push(FieldError::new(
                path.shown(),
                format!("matches more than one of: {}", names.join(", ")),
            ));
            return;
        }
        let outcomes: Vec<Vec<FieldError>> = alternatives
            .iter()
            .map(|&alternative| {
                let mut found = Vec::new();
                self.walk(alternative, value, path, unit, &mut found);
                found
            })
            .collect();
        let null = Value::from("null");
        let non_null: Vec<usize> = (0..alternatives.len())
            .filter(|&i| self.resolve(alternatives[i]).types.as_ref() != Some(&null))
            .collect();
        let Value::Object(members) = value else {
            // Not an object: the non-null alternative's own type error says it best.
            if let Some(&only) = non_null.first() {
                errors.extend(outcomes[only].iter().cloned());
            }
            return;
        };
        let properties_of = |i: usize| self.resolve(alternatives[i]).property_names();
        let required_of = |i: usize| self.resolve(alternatives[i]).required();
        // The alternative whose required members are all there, and which knows most members.
        // Ties go to the first alternative (the usual form): `max_by_key` keeps the last.
        let best = non_null
            .iter()
            .rev()
            .copied()
            .max_by_key(|&i| {
                let known = properties_of(i);
                let complete = required_of(i).iter().all(|r| members.contains_key(r));
                let matched = members
                    .keys()
                    .filter(|k| known.contains(&k.as_str()))
                    .count();
                (complete, matched, std::cmp::Reverse(outcomes[i].len()))
            })
            .expect("oneOf has an alternative");
        let forms: Vec<String> = non_null
            .iter()
            .map(|&i| format!("{} ({})", names[i], required_of(i).join(", ")))
            .collect();
        let path_text = path.to_string();
        for error in &outcomes[best] {
            let member = error
                .field
                .strip_prefix(path_text.as_str())
                .map(|rest| rest.trim_start_matches('.'))
                .filter(|rest| !rest.contains(['.', '[']));
            let elsewhere = member.is_some_and(|m| {
                error.message.starts_with("unknown field")
                    && non_null
                        .iter()
                        .any(|&i| i != best && properties_of(i).contains(&m))
            });
            if elsewhere {
                errors.push(FieldError::new(
                    error.field.clone(),
                    format!(
                        "belongs to another form of {}: give exactly one of {}",
                        if path_text.is_empty() {
                            "the request"
                        } else {
                            path_text.as_str()
                        },
                        forms.join(" or ")
                    ),
                ));
            } else {
                errors.push(error.clone());
            }
        }
    }

    /// The title of an alternative: its own, or that of the component it refers to, or the
    /// component's name; `null` for an inline schema without one.
    fn title_of(&self, index: usize) -> &str {
        let node = &self.nodes[index];
        node.title
            .as_deref()
            .or(node.component.as_deref())
            .unwrap_or("null")
    }
}

/// The unit a description states: the text of its first parenthesis, up to a `;` or `,`
/// (`"Mid-surface radius R, in metres (m). Range: R > 0."` gives `m`; `dimensionless (1)`
/// gives `1`). Every numeric field of the contract says its unit so (a test checks it).
pub fn unit_of(description: &str) -> Option<&str> {
    let start = description.find('(')? + 1;
    let end = description[start..].find(')')? + start;
    let unit = description[start..end]
        .split([';', ','])
        .next()
        .unwrap_or("")
        .trim();
    (!unit.is_empty()).then_some(unit)
}

fn unit_words(unit: Option<&str>) -> String {
    match unit {
        Some(unit) if unit != "1" => format!(" ({unit})"),
        _ => String::new(),
    }
}

/// Where a value sits in the request; formatted only when a message needs it.
#[derive(Clone, Copy)]
enum Path<'a> {
    /// The checked value itself, named by its prefix (empty for the body).
    Root(&'a str),
    Member(&'a Path<'a>, &'a str),
    Element(&'a Path<'a>, usize),
}

impl Path<'_> {
    fn is_root(&self) -> bool {
        matches!(self, Path::Root(""))
    }

    /// The path as an error names it (`request body` for the body itself).
    fn shown(&self) -> String {
        if self.is_root() {
            "request body".to_owned()
        } else {
            self.to_string()
        }
    }
}

impl std::fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Path::Root(prefix) => f.write_str(prefix),
            Path::Member(parent, name) if parent.is_root() => f.write_str(name),
            Path::Member(parent, name) => write!(f, "{parent}.{name}"),
            Path::Element(parent, index) => write!(f, "{parent}[{index}]"),
        }
    }
}

fn type_matches(types: &Value, value: &Value) -> bool {
    let one = |t: &str| match t {
        "null" => value.is_null(),
        "boolean" => value.is_boolean(),
        "object" => value.is_object(),
        "array" => value.is_array(),
        "string" => value.is_string(),
        "number" => value.is_number(),
        "integer" => value.as_f64().is_some_and(|x| x.fract() == 0.0),
        _ => true,
    };
    match types {
        Value::String(t) => one(t),
        Value::Array(list) => list.iter().filter_map(Value::as_str).any(one),
        _ => true,
    }
}

fn type_words(types: &Value) -> String {
    let word = |t: &str| match t {
        "null" => "null",
        "boolean" => "true or false",
        "object" => "a JSON object",
        "array" => "an array",
        "string" => "a string",
        "number" => "a number",
        "integer" => "an integer",
        _ => "a value",
    };
    match types {
        Value::String(t) => word(t).to_owned(),
        Value::Array(list) => list
            .iter()
            .filter_map(Value::as_str)
            .filter(|t| *t != "null")
            .map(word)
            .collect::<Vec<_>>()
            .join(" or "),
        _ => "a value".to_owned(),
    }
}

/// JSON equality with numbers compared by value (`1` equals `1.0`).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn validator() -> Validator {
        let schemas = json!({
            "Shell": {
                "type": "object",
                "required": ["radius", "velocity"],
                "additionalProperties": false,
                "properties": {
                    "radius": {"type": "number", "exclusiveMinimum": 0.0,
                               "description": "Radius, in metres (m)."},
                    "velocity": {"type": "number", "description": "Speed (m/s)."},
                    "cfc": {"oneOf": [{"type": "null"}, {"$ref": "#/components/schemas/Cfc"}]}
                }
            },
            "Cfc": {"type": "integer", "enum": [60, 180]},
            "Grid": {"type": "object", "title": "Grid", "additionalProperties": false,
                     "properties": {"samples": {"type": "integer", "minimum": 2}}},
            "Times": {"type": "object", "title": "Times", "additionalProperties": false,
                      "required": ["times"],
                      "properties": {"times": {"type": "array", "minItems": 1,
                                               "items": {"type": "number", "minimum": 0}}}},
            "Output": {"oneOf": [{"$ref": "#/components/schemas/Times"},
                                 {"$ref": "#/components/schemas/Grid"}]}
        });
        let Value::Object(schemas) = schemas else {
            unreachable!()
        };
        Validator::new(schemas)
    }

    fn fields(errors: &[FieldError]) -> Vec<&str> {
        errors.iter().map(|e| e.field.as_str()).collect()
    }

    #[test]
    fn every_violation_is_listed_with_its_path_and_unit() {
        let errors = validator().check(
            "Shell",
            &json!({"radius": -1, "cfc": 61, "spin": 3}),
            "head",
        );
        assert_eq!(
            fields(&errors),
            ["head.velocity", "head.radius", "head.cfc", "head.spin"]
        );
        assert!(errors[0].message.contains("(m/s)"), "{}", errors[0]);
        assert!(
            errors[1].message.contains("greater than 0 (m)"),
            "{}",
            errors[1]
        );
        assert!(
            errors[3].message.contains("radius, velocity, cfc"),
            "{}",
            errors[3]
        );
        assert!(validator()
            .check(
                "Shell",
                &json!({"radius": 1, "velocity": 0, "cfc": null}),
                ""
            )
            .is_empty());
    }

    #[test]
    fn either_or_objects_name_the_other_form() {
        let v = validator();
        assert!(v.check("Output", &json!({}), "output").is_empty());
        assert!(v
            .check("Output", &json!({"times": [0.0]}), "output")
            .is_empty());
        let both = v.check("Output", &json!({"times": [0.0], "samples": 4}), "output");
        assert_eq!(fields(&both), ["output.samples"]);
        assert!(
            both[0].message.contains("Times (times) or Grid ()"),
            "{}",
            both[0]
        );
        let bad = v.check("Output", &json!({"times": [-1.0, 0.0, "x"]}), "output");
        assert_eq!(fields(&bad), ["output.times[0]", "output.times[2]"]);
    }

    #[test]
    fn holds_says_what_check_finds_without_its_messages() {
        let v = validator();
        let cases = [
            ("Shell", json!({"radius": 1, "velocity": 0})),
            ("Shell", json!({"radius": 1, "velocity": 0, "cfc": null})),
            ("Shell", json!({"radius": 1, "velocity": 0, "cfc": 180})),
            ("Shell", json!({"radius": 1, "velocity": 0, "cfc": 61})),
            ("Shell", json!({"radius": 0, "velocity": 0})),
            ("Shell", json!({"radius": 1})),
            ("Shell", json!({"radius": 1, "velocity": 0, "spin": 3})),
            ("Shell", json!([1, 0])),
            ("Output", json!({})),
            ("Output", json!({"times": [0.0, 1.0]})),
            ("Output", json!({"times": []})),
            ("Output", json!({"times": [0.0], "samples": 4})),
            ("Output", json!({"times": [-1.0, 0.0, "x"]})),
            ("Output", json!({"samples": 1})),
            ("Output", json!("grid")),
        ];
        let mut holding = 0;
        for (name, value) in &cases {
            let found = v.check(name, value, "");
            assert_eq!(
                v.holds(name, value),
                found.is_empty(),
                "{name} {value}: {found:?}"
            );
            holding += usize::from(found.is_empty());
        }
        assert_eq!(holding, 5, "the cases hold and break as written");
    }

    #[test]
    #[should_panic(expected = "the contract has no schema Missing")]
    fn a_reference_to_no_component_is_found_when_the_validator_is_built() {
        let Value::Object(schemas) = json!({
            "Shell": {"type": "object", "properties": {
                "cfc": {"$ref": "#/components/schemas/Missing"}}}
        }) else {
            unreachable!()
        };
        Validator::new(schemas);
    }

    #[test]
    fn units_are_read_from_the_first_parenthesis() {
        assert_eq!(
            unit_of("Mid-surface radius R, in metres (m). Range: R > 0."),
            Some("m")
        );
        assert_eq!(unit_of("Stiffness (N/m; the paper's GPa)"), Some("N/m"));
        assert_eq!(unit_of("No unit here."), None);
    }
}
