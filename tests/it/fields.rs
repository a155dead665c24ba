//! The field table (`head_impact::domain::FIELDS`) against the domain, the cache key and the
//! answers: every numeric field of a scenario is a row of the table, every row and every output
//! option enters the cache key, and every field the physics uses changes the answer.

use crate::common::{case_body, validator};
use head_impact::contract::ImpactRequest;
use head_impact::contract::Request;
use head_impact::domain::{Field, ImpactCase, Model, Scenario};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

fn case(body: &str) -> ImpactCase {
    ImpactRequest::from_json_slice(body.as_bytes(), validator()).expect("a valid request")
}

/// A rigid-body request: a padded 5 kg impactor at 5 m/s on a 4.5 kg head.
const RIGID_BODY: &str = r#"{"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
    "impactor": {"mass": 5.0, "velocity": 5.0},
    "contact": {"radius": 0.03, "e0": 400000.0, "e_inf": 800000.0, "gamma": 0.5, "tau_eps": 0.001}}"#;

/// A request of each model.
fn bases() -> [(Model, ImpactCase); 2] {
    [
        (Model::Shells, case(&case_body(0))),
        (Model::Rigid, case(RIGID_BODY)),
    ]
}

fn key(case: &ImpactCase) -> Vec<u64> {
    case.key_words().collect()
}

fn hash(case: &ImpactCase) -> u64 {
    let mut hasher = DefaultHasher::new();
    case.hash(&mut hasher);
    hasher.finish()
}

/// The `name: number` pairs of a value's `Debug` form: every numeric field it holds.
fn numeric_fields_of_debug(text: &str) -> Vec<String> {
    text.split(['{', ',', '}'])
        .filter_map(|part| {
            let (name, value) = part.split_once(':')?;
            value
                .trim()
                .parse::<f64>()
                .ok()
                .map(|_| name.trim().to_owned())
        })
        .collect()
}

/// A field added to the domain's types without a row of the table fails here: the cache key
/// and every field list derive from the table, so such a field would be left out of them all.
#[test]
fn every_numeric_field_of_a_scenario_is_a_row_of_the_table() {
    for (model, base) in bases() {
        let scenario = *base.scenario();
        assert_eq!(scenario.model(), model);
        let mut shown = numeric_fields_of_debug(&format!("{scenario:?}"));
        let mut names: Vec<&str> = model.fields().iter().map(|f| f.spec().name).collect();
        shown.sort();
        names.sort();
        assert_eq!(shown, names, "the Debug form of {scenario:?}");
        assert_eq!(scenario.values().len(), model.fields().len());
        let rebuilt = Scenario::from_values(model, &scenario.values()).expect("the same scenario");
        assert_eq!(rebuilt, scenario);
    }
}

/// A value of `field` near `value` that keeps the reference scenario admissible.
fn changed(field: Field, value: f64) -> f64 {
    match field {
        Field::ImpactorVelocity => value + 0.5,
        Field::HeadVelocity => value - 0.5,
        _ => value * 0.95,
    }
}

#[test]
fn each_field_enters_the_cache_key_and_changes_the_answer() {
    let mut keys = Vec::new();
    for (model, base) in bases() {
        keys.extend(fields_change_key_and_answer(model, &base));
    }
    let distinct: std::collections::HashSet<_> = keys.iter().collect();
    assert_eq!(distinct.len(), keys.len(), "two fields give one key");
}

/// The keys of `base` and of `base` with each of its model's fields changed, checking each.
fn fields_change_key_and_answer(model: Model, base: &ImpactCase) -> Vec<Vec<u64>> {
    let base_answer = head_impact::service::impact(base).expect("solved");
    let base_body = base_answer.to_json().unwrap();
    let mut keys = vec![key(base)];
    for &field in model.fields() {
        let row = field.spec();
        let value = base.scenario().get(field).expect("a field of the model");
        let scenario = base
            .scenario()
            .with(field, changed(field, value))
            .unwrap_or_else(|e| panic!("{}: {e:?}", row.path));
        assert_ne!(
            scenario.get(field),
            Some(value),
            "{}: the value was not set",
            row.path
        );
        let other = ImpactCase::new(scenario, base.output().clone())
            .with_head_mass(base.head_mass())
            .with_sensitivities(base.sensitivities());
        assert_ne!(&other, base, "{} is not in the cache key", row.path);
        assert_ne!(hash(&other), hash(base), "{} is not hashed", row.path);
        keys.push(key(&other));
        let answer = head_impact::service::impact(&other).expect("solved");
        assert_ne!(
            answer.to_json().unwrap(),
            base_body,
            "{}: the answer does not depend on it",
            row.path
        );
        // Setting the value back gives the same key again.
        let back = scenario.with(field, value).unwrap();
        let same = ImpactCase::new(back, base.output().clone())
            .with_head_mass(base.head_mass())
            .with_sensitivities(base.sensitivities());
        assert_eq!(&same, base, "{}", row.path);
        assert_eq!(hash(&same), hash(base), "{}", row.path);
    }
    // A field of the other model is no field of this one.
    let foreign = match model {
        Model::Shells => Field::HeadMass,
        Model::Rigid => Field::HeadRadius,
    };
    assert!(base.scenario().get(foreign).is_none());
    assert!(base.scenario().with(foreign, 1.0).is_err());
    keys
}

#[test]
fn each_output_option_enters_the_cache_key() {
    let base: serde_json::Value = serde_json::from_str(&case_body(0)).unwrap();
    let with = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut request = base.clone();
        edit(&mut request);
        case(&request.to_string())
    };
    let variants = [
        ("as given", with(&|_| {})),
        (
            "output.samples",
            with(&|r| r["output"] = serde_json::json!({"samples": 100})),
        ),
        (
            "output.t_end",
            with(&|r| r["output"] = serde_json::json!({"samples": 100, "t_end": 1e-5})),
        ),
        (
            "output.times",
            with(&|r| r["output"] = serde_json::json!({"times": [1e-6, 2e-6]})),
        ),
        (
            "head_mass",
            with(&|r| r["head_mass"] = serde_json::json!(5.0)),
        ),
        (
            "sensitivities",
            with(&|r| r["sensitivities"] = serde_json::json!(true)),
        ),
    ];
    for (i, (a, case_a)) in variants.iter().enumerate() {
        for (b, case_b) in &variants[i + 1..] {
            assert_ne!(case_a, case_b, "{a} and {b} share a cache key");
            assert_ne!(key(case_a), key(case_b), "{a} and {b}");
        }
    }
    // The head mass changes the severity figures, not the force.
    let answer = |case: &ImpactCase| head_impact::service::impact(case).unwrap();
    let (light, heavy) = (answer(&variants[0].1), answer(&variants[4].1));
    assert_eq!(light.peak_force, heavy.peak_force);
    assert_ne!(light.to_json().unwrap(), heavy.to_json().unwrap());
}
