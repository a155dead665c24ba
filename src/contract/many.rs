//! The answers of many computations in one request: the items of `POST /impact/batch` and
//! the points of `POST /impact/sweep`, each a result or the problem `POST /impact` would
//! answer for it.

use super::answer::{answer_bytes_bound, History, ImpactResponse};
use super::impact::ImpactRequest;
use super::problem::Problem;
use crate::domain::{ImpactCase, Model};
use serde::Serialize;
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// A POST /impact/batch request: a JSON array of /impact requests (0 to limits.max_batch),
/// each exactly a POST /impact body.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BatchRequest(pub Vec<ImpactRequest>);

/// One item of the POST /impact/batch answer (an array element, or one line of the
/// application/x-ndjson stream): its index and either its result or its problem.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum BatchItem {
    /// The item was solved.
    Solved(Box<BatchItemSolved>),
    /// The item has no answer.
    Failed(BatchItemFailed),
}

/// The numeric fields of a solved item by path, each in its field's unit: its model's fields
/// of the field table, and `head_mass` (kg) for the shells model.
#[derive(Debug, Clone, Default, PartialEq, Serialize, ToSchema)]
#[serde(transparent)]
pub struct ItemInputs(pub BTreeMap<String, f64>);

/// The [`ItemInputs`] of `case`, as it was solved (defaults filled in).
pub fn item_inputs(case: &ImpactCase) -> ItemInputs {
    let scenario = case.scenario();
    let mut inputs: BTreeMap<String, f64> = scenario
        .model()
        .fields()
        .iter()
        .filter_map(|&field| Some((field.path().to_owned(), scenario.get(field)?)))
        .collect();
    if scenario.model() == Model::Shells {
        inputs.insert("head_mass".to_owned(), case.head_mass().kilograms());
    }
    ItemInputs(inputs)
}

/// The most bytes serde_json writes for one f64: sign, 17 digits, point, `e-308`.
const F64_JSON_BYTES: usize = 24;

/// The most bytes of an index: the digits of `usize::MAX`.
const INDEX_BYTES: usize = 20;

/// An upper bound of the length of [`item_inputs`]`(case)` as JSON, found without formatting
/// its numbers.
pub fn item_inputs_json_bound(case: &ImpactCase) -> usize {
    let entry = |path: &str| path.len() + r#""":,"#.len() + F64_JSON_BYTES;
    let scenario = case.scenario();
    let fields: usize = scenario
        .model()
        .fields()
        .iter()
        .map(|f| entry(f.path()))
        .sum();
    let head_mass = if scenario.model() == Model::Shells {
        entry("head_mass")
    } else {
        0
    };
    "{}".len() + fields + head_mass
}

/// An upper bound of the bytes of one solved ndjson batch line of `case` (its end included),
/// known before it is solved: what a stream's window weighs each of its positions by.
pub fn solved_line_bytes_bound(case: &ImpactCase) -> usize {
    answer_bytes_bound(case)
        .saturating_add(item_inputs_json_bound(case))
        .saturating_add(r#"{"index":,"inputs":,"result":}"#.len() + INDEX_BYTES + "\n".len())
}

/// A solved item of a batch.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(title = "BatchItemSolved")]
pub struct BatchItemSolved {
    /// Position of the item in the request, from 0, a count (1). Range: 0 to the number of
    /// items - 1; every index appears exactly once.
    #[schema(minimum = 0, example = 0)]
    pub index: usize,
    /// The item's numeric fields as solved (defaults filled in), by path, each in its field's
    /// unit (`contact.gamma` 1, `impactor.velocity` m/s, ...): its model's fields and, for the
    /// shells model, `head_mass` (kg). A line can be read without its request.
    #[schema(example = json!({"contact.e0": 400000.0, "contact.e_inf": 800000.0,
        "contact.gamma": 0.5, "contact.radius": 0.03, "contact.tau_eps": 0.001,
        "head.mass": 4.5, "head.velocity": 0.0, "impactor.mass": 5.0, "impactor.velocity": 5.0}))]
    pub inputs: ItemInputs,
    /// What POST /impact answers (200) for this item.
    pub result: ImpactResponse,
}

/// An item of a batch without an answer.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(title = "BatchItemFailed")]
pub struct BatchItemFailed {
    /// Position of the item in the request, from 0, a count (1). Range: 0 to the number of
    /// items - 1; every index appears exactly once.
    #[schema(minimum = 0, example = 1)]
    pub index: usize,
    /// What POST /impact would answer for this item: 422 `invalid-request` (errors name the
    /// fields of the item, e.g. `contact.gamma`), 422 `solver-refused`, or 500 `internal`.
    pub problem: Problem,
}

/// The summary of one sweep point.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SweepResult {
    /// Largest contact force on [0, contact_duration], in newtons (N). Range: >= 0.
    #[schema(example = 10632.696509931695)]
    pub peak_force: f64,
    /// Time at which the peak force is reached, in seconds (s). Range: >= 0.
    #[schema(example = 1.0976193061460783e-6)]
    pub time_of_peak: f64,
    /// First time after t = 0 at which the force returns to zero, in seconds (s); `null` if it
    /// does not within the horizon. Range: > 0 or null.
    #[schema(example = 2.3414120820722504e-6)]
    pub contact_duration: Option<f64>,
    /// Integral of the contact force over the contact, in newton seconds (N s). Range: >= 0
    /// for a contact that pushes.
    #[schema(example = 0.015834818303195834)]
    pub impulse: f64,
    /// HIC15 of the head's acceleration, `severity.rigid_head_acceleration.hic15.value` of the
    /// point's /impact answer, dimensionless by convention (1). Range: >= 0.
    #[schema(example = 0.87355)]
    pub hic15: f64,
    /// Peak acceleration of the head, `severity.rigid_head_acceleration.peak_acceleration.value`,
    /// in multiples of g0 = 9.80665 m/s^2 (g). Range: >= 0.
    #[schema(example = 240.94)]
    pub peak_acceleration: f64,
    /// The force history at the base's output times (time in s, force in N); only when the
    /// sweep asks for `"history": true`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub history: Option<History>,
}

impl SweepResult {
    /// The summary of an /impact answer, with its history if `history`.
    pub fn of(answer: &ImpactResponse, history: bool) -> Self {
        Self {
            peak_force: answer.peak_force,
            time_of_peak: answer.time_of_peak,
            contact_duration: answer.contact_duration,
            impulse: answer.impulse,
            hic15: answer.severity.rigid_head_acceleration.hic15.value,
            peak_acceleration: answer
                .severity
                .rigid_head_acceleration
                .peak_acceleration
                .value,
            history: answer.history.clone().filter(|_| history),
        }
    }
}

/// One point of a sweep: the value and either its result or its problem.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum SweepPointAnswer {
    /// The point was solved.
    Solved(SweepPointSolved),
    /// The point is invalid or the solver declined it.
    Failed(SweepPointFailed),
}

/// A solved point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(title = "SweepPointSolved")]
pub struct SweepPointSolved {
    /// The value of the swept field at this point (the field's unit).
    #[schema(example = 0.6)]
    pub value: f64,
    /// The summary figures of this point.
    pub result: SweepResult,
}

/// A point of a sweep without an answer.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(title = "SweepPointFailed")]
pub struct SweepPointFailed {
    /// The value of the swept field at this point (the field's unit).
    #[schema(example = 1.5)]
    pub value: f64,
    /// What `POST /impact` would answer for this point; `errors` name the fields as in an
    /// /impact request (`contact.gamma`).
    pub problem: Problem,
}

/// The answer of `POST /impact/sweep`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({
    "parameter": "contact.gamma",
    "points": [
        {"value": 0.6, "result": {"peak_force": 10632.696509931695, "time_of_peak": 1.0976193061460783e-6,
            "contact_duration": 2.3414120820722504e-6, "impulse": 0.015834818303195834}},
        {"value": 1.5, "problem": {"type": "urn:head-impact:problem:invalid-request",
            "title": "The request breaks rules of the contract", "status": 422,
            "detail": "1 field is invalid; see errors",
            "errors": [{"field": "contact.gamma", "message": "must be at most 1 (range: > 0 and <= 1), got 1.5"}]}}
    ]
}))]
pub struct SweepResponse {
    /// The swept field, as given.
    #[schema(example = "contact.gamma")]
    pub parameter: String,
    /// One entry per value, in the order of `values` (from `range.min` to `range.max`).
    pub points: Vec<SweepPointAnswer>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Field;

    #[test]
    fn the_longest_inputs_fit_their_bound() {
        let base: crate::domain::Scenario = crate::domain::Scenario::from_values(
            Model::Shells,
            &Model::Shells
                .fields()
                .iter()
                .map(|f| match f {
                    Field::HeadRadius | Field::ImpactorRadius => 0.081_234_567_890_123_45,
                    Field::HeadThickness | Field::ImpactorThickness => 0.007_123_456_789_012_345,
                    Field::HeadDensity | Field::ImpactorDensity => 1_901.234_567_890_123_4,
                    Field::HeadYoungsModulus | Field::ImpactorYoungsModulus => {
                        6.512_345_678_901_234e9
                    }
                    Field::HeadPoissonRatio | Field::ImpactorPoissonRatio => {
                        0.221_234_567_890_123_4
                    }
                    Field::HeadVelocity => -0.123_456_789_012_345_67,
                    Field::ImpactorVelocity => 5.123_456_789_012_345,
                    Field::ContactRadius => 0.012_345_678_901_234_567,
                    Field::ContactE0 => 5.025_123_456_789_012e9,
                    Field::ContactEInf => 5.691_234_567_890_123e9,
                    Field::ContactGamma => 0.612_345_678_901_234_5,
                    _ => 1.234_567_890_123_456_7e-6,
                })
                .collect::<Vec<_>>(),
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        let case = ImpactCase::new(base, crate::domain::OutputSpec::default());
        let inputs = item_inputs(&case);
        assert_eq!(inputs.0.len(), Model::Shells.fields().len() + 1);
        let bytes = serde_json::to_vec(&inputs).unwrap().len();
        assert!(bytes <= item_inputs_json_bound(&case), "{bytes} bytes");
    }

    #[test]
    fn no_f64_is_longer_in_json_than_its_bound() {
        let mut rng = crate::math::Rng::new(20261224);
        let longest = (0..200_000)
            .map(|_| f64::from_bits(rng.next_u64()))
            .chain([
                f64::MIN_POSITIVE,
                -f64::MIN_POSITIVE,
                f64::MAX,
                -2.225_073_858_507_201e-308,
            ])
            .map(|x| serde_json::to_vec(&x).unwrap().len())
            .max();
        assert_eq!(longest, Some(F64_JSON_BYTES));
    }
}
