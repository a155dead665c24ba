//! The reference cases of `tests/data/impact_cases.json`, a copy of
//! `shared/reference/impact_cases.json`, and of `tests/data/near_lip_cases.json`: requests with
//! 30-digit reference answers.

use serde_json::Value;
use std::sync::OnceLock;

/// The reference file.
const REFERENCE_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/impact_cases.json");

/// The whole reference file, read and parsed once per test run.
fn reference() -> &'static Value {
    static REFERENCE: OnceLock<Value> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let text = std::fs::read_to_string(REFERENCE_FILE)
            .unwrap_or_else(|e| panic!("reference file {REFERENCE_FILE}: {e}"));
        serde_json::from_str(&text).expect("reference JSON")
    })
}

/// The reference cases: `name`, `request` and `expect` each.
pub fn cases() -> Vec<Value> {
    reference()["cases"].as_array().expect("cases").clone()
}

/// The near-lip cases (`examples/near_lip_cases.rs`, `scripts/near-lip-reference.py`): `name`,
/// `lip_distance`, `request` and `expect` each.
pub fn near_lip_cases() -> Vec<Value> {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/near_lip_cases.json"
    );
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{file}: {e}"));
    let data: Value = serde_json::from_str(&text).expect("near-lip JSON");
    data["cases"].as_array().expect("cases").clone()
}

/// The request of reference case `i`, compact JSON.
pub fn case_body(i: usize) -> String {
    cases()[i]["request"].to_string()
}

/// Reference case 0 with `edit` applied to its request, compact JSON.
pub fn edited_case(edit: impl FnOnce(&mut Value)) -> String {
    let mut request = cases()[0]["request"].clone();
    edit(&mut request);
    request.to_string()
}

/// The `"inputs"` member a batch line echoes for `body`, a shells request that gives every
/// body and contact field: those numbers by path, and `head_mass` (4.5 kg when absent), keys
/// in order.
pub fn batch_inputs_json(body: &str) -> String {
    let request: Value = serde_json::from_str(body).expect("JSON");
    let mut inputs = std::collections::BTreeMap::new();
    for part in ["head", "impactor", "contact"] {
        for (name, value) in request[part].as_object().expect("a part") {
            inputs.insert(format!("{part}.{name}"), value.as_f64().expect("a number"));
        }
    }
    let head_mass = request.get("head_mass").and_then(Value::as_f64);
    inputs.insert("head_mass".to_owned(), head_mass.unwrap_or(4.5));
    serde_json::to_string(&inputs).expect("numbers")
}
