//! Request validation: every rule names its field, every violation is reported at once.

use crate::common::validator;
use head_impact::contract::Request;
use head_impact::contract::{ImpactRequest, RequestError};
use serde_json::{json, Value};

fn valid() -> Value {
    json!({
        "head": {"radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 0.0},
        "impactor": {"radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 3.0},
        "contact": {"radius": 0.012, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.6, "tau_eps": 1e-6}
    })
}

fn fields(body: &Value) -> Vec<String> {
    match ImpactRequest::validate(body, validator()) {
        Ok(_) => Vec::new(),
        Err(errors) => errors.into_iter().map(|e| e.field).collect(),
    }
}

fn with(path: &[&str], value: Value) -> Value {
    let mut body = valid();
    let mut slot = &mut body;
    for key in &path[..path.len() - 1] {
        slot = &mut slot[*key];
    }
    slot[path[path.len() - 1]] = value;
    body
}

#[test]
fn the_valid_request_parses() {
    assert!(fields(&valid()).is_empty());
}

#[test]
fn each_rule_names_its_field() {
    let cases: Vec<(&[&str], Value, &str)> = vec![
        (&["head", "radius"], json!(0.0), "head.radius"),
        (&["head", "thickness"], json!(-1.0), "head.thickness"),
        (&["head", "thickness"], json!(0.09), "head.thickness"),
        (&["impactor", "density"], json!(0), "impactor.density"),
        (
            &["impactor", "youngs_modulus"],
            json!("stiff"),
            "impactor.youngs_modulus",
        ),
        (&["head", "poisson_ratio"], json!(0.5), "head.poisson_ratio"),
        (
            &["head", "poisson_ratio"],
            json!(-1.0),
            "head.poisson_ratio",
        ),
        (&["contact", "radius"], json!(0.09), "contact.radius"),
        (&["contact", "e0"], json!(0.0), "contact.e0"),
        (&["contact", "e_inf"], json!(1e9), "contact.e_inf"),
        (&["contact", "gamma"], json!(0.0), "contact.gamma"),
        (&["contact", "gamma"], json!(1.0000001), "contact.gamma"),
        (&["contact", "tau_eps"], json!(0.0), "contact.tau_eps"),
        (&["impactor", "velocity"], json!(0.0), "impactor.velocity"),
        (&["head", "thicknes"], json!(0.007), "head.thicknes"),
        (&["output"], json!({"samples": 1}), "output.samples"),
        (&["output"], json!({"samples": 2.5}), "output.samples"),
        (&["output"], json!({"samples": 65537}), "output.samples"),
        (&["output"], json!({"t_end": 0.0}), "output.t_end"),
        (
            &["output"],
            json!({"times": [1e-6, -1e-7]}),
            "output.times[1]",
        ),
        (&["output"], json!({"times": []}), "output.times"),
        (
            &["output"],
            json!({"times": [1e-6], "samples": 3}),
            "output.times",
        ),
        (&["output"], json!({"step": 3}), "output.step"),
        (&["extra"], json!(1), "extra"),
    ];
    for (path, value, field) in cases {
        let got = fields(&with(path, value.clone()));
        assert!(
            got.iter().any(|f| f == field),
            "{path:?} = {value}: expected an error on {field}, got {got:?}"
        );
    }
}

#[test]
fn a_missing_field_is_named() {
    let mut body = valid();
    body["contact"].as_object_mut().unwrap().remove("gamma");
    assert_eq!(fields(&body), vec!["contact.gamma".to_owned()]);
}

#[test]
fn every_violation_is_listed_not_only_the_first() {
    let mut body = with(&["head", "density"], json!(-5));
    body["contact"]["gamma"] = json!(2.0);
    body["impactor"]["thicknes"] = json!(1);
    let got = fields(&body);
    for field in ["head.density", "contact.gamma", "impactor.thicknes"] {
        assert!(
            got.iter().any(|f| f == field),
            "{field} missing from {got:?}"
        );
    }
}

#[test]
fn malformed_json_is_a_syntax_error() {
    let err = ImpactRequest::from_json_slice(b"{\"head\": ", validator()).unwrap_err();
    assert!(matches!(err, RequestError::Syntax(_)));
    let err = ImpactRequest::from_json_slice(b"[1, 2]", validator()).unwrap_err();
    assert!(matches!(err, RequestError::Invalid(_)));
}

#[test]
fn overflowing_derived_quantities_are_rejected_not_solved() {
    // tau_sigma = tau_eps (e_inf/e0)^(1/gamma) overflows for tiny gamma.
    let mut body = with(&["contact", "gamma"], json!(1e-3));
    body["contact"]["e_inf"] = json!(5.025e10);
    assert!(fields(&body).iter().any(|f| f == "contact.gamma"));
    // A contact mass that underflows to zero.
    let got = fields(&with(&["head", "density"], json!(1e-320)));
    assert!(got.iter().any(|f| f == "head.density"), "{got:?}");
}

#[test]
fn equal_parameter_sets_are_equal_keys() {
    let a = ImpactRequest::from_json_slice(
        br#"{"head":{"radius":0.08,"thickness":0.007,"density":1900,"youngs_modulus":6.5e9,"poisson_ratio":0.22,"velocity":0},
            "impactor":{"radius":0.08,"thickness":0.007,"density":1900,"youngs_modulus":6.5e9,"poisson_ratio":0.22,"velocity":3},
            "contact":{"radius":0.012,"e0":5.025e9,"e_inf":5.69e9,"gamma":0.6,"tau_eps":1e-6}}"#,
        validator(),
    )
    .unwrap();
    let b = ImpactRequest::from_json_slice(
        br#"{"contact":{"tau_eps":1e-6,"gamma":6e-1,"e_inf":5690000000.0,"e0":5025000000,"radius":1.2e-2},
            "impactor":{"velocity":3.0,"poisson_ratio":0.22,"youngs_modulus":6500000000,"density":1.9e3,"thickness":0.007,"radius":0.08},
            "head":{"velocity":-0.0,"poisson_ratio":0.22,"youngs_modulus":6.5e9,"density":1900.0,"thickness":7e-3,"radius":0.08},
            "output":{"samples":256}}"#,
        validator(),
    )
    .unwrap();
    assert_eq!(a, b);
    let c =
        ImpactRequest::validate(&with(&["output"], json!({"samples": 257})), validator()).unwrap();
    assert_ne!(a, c);
}

#[test]
fn cross_field_rules_come_with_the_field_errors() {
    // Issue 12: gamma out of range and the bodies not approaching, in one answer.
    let mut body = with(&["contact", "gamma"], json!(1.5));
    body["impactor"]["velocity"] = json!(-1.0);
    assert_eq!(fields(&body), ["impactor.velocity", "contact.gamma"]);
    // A rule is checked only when the fields it involves are valid themselves.
    let mut body = with(&["contact", "e_inf"], json!(1e9));
    body["head"]["density"] = json!(-1.0);
    assert_eq!(fields(&body), ["head.density", "contact.e_inf"]);
    let mut body = with(&["head", "thickness"], json!(0.09));
    body["contact"]["colour"] = json!("red");
    assert_eq!(fields(&body), ["head.thickness", "contact.colour"]);
}

#[test]
fn a_number_beyond_f64_is_a_field_error() {
    let body = valid().to_string().replacen("6500000000.0", "1e400", 1);
    let Err(RequestError::Invalid(errors)) =
        ImpactRequest::from_json_slice(body.as_bytes(), validator())
    else {
        panic!("1e400 must be a 422");
    };
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0].field, "head.youngs_modulus");
}

/// Validation takes a body that holds to its own form as valid without trying the other form
/// (`body_form_errors`): that is right only while no body can hold to both, that is while both
/// forms are closed and each requires a member the other does not know.
#[test]
fn no_body_holds_to_both_forms() {
    let forms = ["ShellParameters", "RigidBodyParameters"];
    for (own, other) in [(forms[0], forms[1]), (forms[1], forms[0])] {
        let own = validator().component(own);
        let other = validator().component(other);
        assert_eq!(own["additionalProperties"], json!(false), "{own}");
        let known = other["properties"].as_object().expect("properties");
        let required = own["required"].as_array().expect("required");
        assert!(
            required
                .iter()
                .any(|name| !known.contains_key(name.as_str().unwrap())),
            "every member {own} requires is known to {other}"
        );
    }
}
