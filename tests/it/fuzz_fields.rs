//! Solver fuzzing below the HTTP layer: every numeric field of a request set to raw f64 bit
//! patterns (NaN, infinities, signed zeros, subnormals, the ends of the range, values just inside
//! and just outside each bound, random bits), one field at a time and several at once.
//!
//! For every input either the constructors reject it with field errors that name a field the
//! mutation touched (or one whose rule it feeds), or the whole answer of `head_impact::impact` is
//! finite, or the solver refuses with its reason. Never a panic, never a NaN or infinity.
//!
//! Deterministic (a fixed seed), so a failure can be replayed; `HEAD_IMPACT_FUZZ_ROUNDS` raises
//! the number of random rounds (default 3000) and `HEAD_IMPACT_FUZZ_SEED` (a u64) changes the
//! seed.

use crate::common::cases;
use crate::common::validator;
use head_impact::contract::Request;
use head_impact::contract::{ImpactRequest, RequestError};
use head_impact::domain::{HeadMass, ImpactCase, Model, OutputSpec, Scenario, SHELLS_FIELDS};
use head_impact::math::Rng;
use serde_json::Value;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The scenario's numbers of a shells /impact request: the paths of the field table's shells
/// rows, which the contract lists in this order among the fields a sweep may vary.
const FIELDS: [&str; N] = {
    let mut paths = [""; N];
    let mut i = 0;
    while i < N {
        paths[i] = head_impact::domain::FIELDS[SHELLS_FIELDS[i] as usize].path;
        i += 1;
    }
    paths
};
/// How many numbers a shells scenario has.
const N: usize = SHELLS_FIELDS.len();

#[test]
fn the_fields_are_the_contracts_in_its_order_with_the_masses() {
    let contract = head_impact::contract::Contract::new(head_impact::contract::Limits::default());
    let listed: Vec<String> = contract
        .numeric_fields()
        .into_iter()
        .map(|(p, _)| p)
        .collect();
    let shells: Vec<&str> = listed
        .iter()
        .map(String::as_str)
        .filter(|p| FIELDS.contains(p))
        .collect();
    assert_eq!(shells, FIELDS);
    for mass in ["head.mass", "impactor.mass"] {
        assert!(listed.iter().any(|p| p == mass), "{mass} in {listed:?}");
    }
}

/// Fields whose rules a change of `field` can break: its own, and the cross-field and derived
/// rules it feeds (thickness < radius, contact radius <= shell radius, e_inf >= e0, closing
/// speed, representable wave speeds and masses, representable tau_sigma).
fn may_be_named(field: &str) -> Vec<String> {
    let (body, name) = field.split_once('.').unwrap();
    let mut named = vec![field.to_owned()];
    let mut add = |f: &str| named.push(f.to_owned());
    match (body, name) {
        ("head" | "impactor", "velocity") => add("impactor.velocity"),
        ("head" | "impactor", _) => {
            add(&format!("{body}.radius"));
            add(&format!("{body}.thickness"));
            add(&format!("{body}.density"));
            add("contact.radius");
            add("contact.e_inf");
        }
        ("contact", "radius") => {
            add("head.density");
            add("impactor.density");
            add("contact.e_inf");
        }
        ("contact", _) => {
            add("contact.e_inf");
            add("contact.gamma");
            add("head.density");
            add("impactor.density");
        }
        _ => unreachable!("{field}"),
    }
    named
}

/// The scenario's numbers in the order of [`FIELDS`].
fn numbers_of(request: &Value) -> [f64; N] {
    FIELDS.map(|field| {
        let (body, name) = field.split_once('.').unwrap();
        request[body][name].as_f64().unwrap()
    })
}

/// Values that probe the floating-point range and each field's bounds near `base`.
fn probes(base: f64, others: &[f64; N]) -> Vec<f64> {
    // Bounds: thickness < radius, contact radius <= the smaller shell radius, e_inf >= e0.
    probes_near(
        base,
        &[others[0], others[6], others[0].min(others[6]), others[13]],
    )
}

/// [`probes`] with the bounds between fields given: `bounds`, each +- one ulp.
fn probes_near(base: f64, bounds: &[f64]) -> Vec<f64> {
    let mut v = vec![
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff0_0000_0000_0001), // a signalling NaN
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        f64::from_bits(1), // smallest subnormal
        -f64::from_bits(1),
        f64::from_bits(0x000f_ffff_ffff_ffff), // largest subnormal
        f64::MIN_POSITIVE,
        1e-300,
        -1e-300,
        1e300,
        -1e300,
        f64::MAX,
        -f64::MAX,
        f64::EPSILON,
        -1.0,
        1.0,
        0.5,
        base,
        -base,
        base * 1e6,
        base * 1e-6,
        base * 1e150,
        base * 1e-150,
    ];
    // Bounds: Poisson's ratio (-1, 0.5), gamma (0, 1], the base value itself and those between
    // fields, each +- one ulp.
    for b in [-1.0, 0.5, 1.0, base]
        .into_iter()
        .chain(bounds.iter().copied())
    {
        v.extend([b, b.next_up(), b.next_down()]);
    }
    v
}

/// Null is allowed only where the contract says a value may be absent.
const MAY_BE_NULL: [&str; 3] = [
    "contact_duration",
    "severity.rigid_head_acceleration.clip_3ms",
    "severity.rigid_head_acceleration.filter",
];

/// Every number of an answer is finite: serde_json writes NaN and infinity as null, so a null
/// anywhere else is a non-finite number.
fn assert_finite(value: &Value, path: &str, context: &str) {
    match value {
        Value::Null => assert!(
            MAY_BE_NULL.contains(&path),
            "{context}: {path} is null (non-finite)"
        ),
        Value::Number(n) => assert!(n.as_f64().unwrap().is_finite(), "{context}: {path}"),
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                assert_finite(item, &format!("{path}[{i}]"), context);
            }
        }
        Value::Object(members) => {
            for (name, item) in members {
                let path = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                };
                assert_finite(item, &path, context);
            }
        }
        Value::Bool(_) | Value::String(_) => {}
    }
}

#[derive(Default)]
struct Tally {
    rejected: usize,
    solved: usize,
    refused: usize,
}

/// Solves `request`, checking that nothing panics and the answer is finite or a refusal.
fn check_solve(request: &ImpactCase, context: &str, tally: &mut Tally) {
    match catch_unwind(AssertUnwindSafe(|| head_impact::service::impact(request))) {
        Err(_) => panic!("{context}: the solver panicked"),
        Ok(Ok(answer)) => {
            let value = serde_json::to_value(&answer).unwrap();
            assert_finite(&value, "", context);
            assert!(
                answer.peak_force > 0.0,
                "{context}: peak {} at {} s, contact {:?}",
                answer.peak_force,
                answer.time_of_peak,
                answer.contact_duration
            );
            tally.solved += 1;
        }
        Ok(Err(refusal)) => {
            assert!(!refusal.to_string().is_empty(), "{context}");
            tally.refused += 1;
        }
    }
}

/// Builds and solves a scenario whose `mutated` fields were changed.
fn check(numbers: &[f64; N], mutated: &[usize], tally: &mut Tally) {
    let context = format!(
        "{:?}",
        mutated
            .iter()
            .map(|&i| (FIELDS[i], numbers[i], numbers[i].to_bits()))
            .collect::<Vec<_>>()
    );
    let built = catch_unwind(|| Scenario::from_values(Model::Shells, numbers))
        .unwrap_or_else(|_| panic!("{context}: a constructor panicked"));
    match built {
        Err(errors) => {
            assert!(!errors.is_empty(), "{context}");
            let allowed: Vec<String> = mutated
                .iter()
                .flat_map(|&i| may_be_named(FIELDS[i]))
                .collect();
            for e in &errors {
                assert!(FIELDS.contains(&e.field.as_str()), "{context}: {e}");
                assert!(allowed.contains(&e.field), "{context}: unrelated {e}");
                assert!(
                    !e.message.is_empty() && e.message.len() < 400,
                    "{context}: {e}"
                );
            }
            tally.rejected += 1;
        }
        Ok(scenario) => {
            let request = ImpactCase::new(scenario, OutputSpec::default());
            check_solve(&request, &context, tally);
        }
    }
}

fn bases() -> Vec<[f64; N]> {
    cases()
        .iter()
        .map(|case| numbers_of(&case["request"]))
        .collect()
}

#[test]
fn every_field_at_every_probe_is_rejected_by_name_or_solved_finite() {
    let mut tally = Tally::default();
    for base in bases() {
        for field in 0..FIELDS.len() {
            for probe in probes(base[field], &base) {
                let mut numbers = base;
                numbers[field] = probe;
                check(&numbers, &[field], &mut tally);
            }
        }
    }
    eprintln!(
        "single-field probes: {} rejected, {} solved, {} refused",
        tally.rejected, tally.solved, tally.refused
    );
    assert!(tally.rejected > 0 && tally.solved > 0);
}

#[test]
fn random_bits_in_several_fields_are_rejected_by_name_or_solved_finite() {
    let rounds: usize = std::env::var("HEAD_IMPACT_FUZZ_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let bases = bases();
    // Seed 0 (the default) is the CI run.
    let seed: u64 = std::env::var("HEAD_IMPACT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut rng = Rng::new(seed ^ 0x2545_f491_4f6c_dd1d);
    let mut tally = Tally::default();
    for _ in 0..rounds {
        let mut numbers = bases[rng.below(bases.len())];
        let mut mutated = Vec::new();
        for _ in 0..=rng.below(3) {
            let field = rng.below(FIELDS.len());
            numbers[field] = match rng.below(3) {
                // Raw bits: mostly huge, tiny or NaN.
                0 => f64::from_bits(rng.next_u64()),
                // Within 30 decades of the base, either sign: often valid, often extreme.
                1 => {
                    let sign = if rng.below(4) == 0 { -1.0 } else { 1.0 };
                    sign * numbers[field] * 10f64.powf(60.0 * rng.open01() - 30.0)
                }
                // Within a factor 2 of the base: mostly valid, exercising the solver.
                _ => numbers[field] * (0.5 + 1.5 * rng.open01()),
            };
            mutated.push(field);
        }
        check(&numbers, &mutated, &mut tally);
    }
    eprintln!(
        "random rounds: {} rejected, {} solved, {} refused",
        tally.rejected, tally.solved, tally.refused
    );
    assert!(tally.rejected > 0 && tally.solved > 0);
}

#[test]
fn head_mass_and_output_options_at_the_probes() {
    let reference = bases()[0];
    let scenario = Scenario::from_values(Model::Shells, &reference).unwrap();
    let mut tally = Tally::default();
    for probe in probes(4.5, &reference) {
        match HeadMass::new(probe) {
            Ok(mass) => {
                let request = ImpactCase::new(scenario, OutputSpec::default()).with_head_mass(mass);
                check_solve(&request, &format!("head_mass {probe:e}"), &mut tally);
            }
            Err(e) => {
                assert_eq!(e.field, "head_mass");
                assert!(!(probe.is_finite() && probe > 0.0), "{probe} rejected");
            }
        }
    }
    // The output options arrive only as JSON, where NaN and infinity cannot be written; the
    // finite probes go through the JSON parser, which must name the field.
    let base_json = cases()[0]["request"].clone();
    let finite: Vec<f64> = probes(1e-4, &reference)
        .into_iter()
        .filter(|x| x.is_finite())
        .chain([2.0, 3.0, 65_536.0, 65_537.0, 2.5, 1.0])
        .collect();
    for probe in finite {
        for (field, output) in [
            (
                "output.t_end",
                serde_json::json!({ "samples": 64, "t_end": probe }),
            ),
            ("output.samples", serde_json::json!({ "samples": probe })),
            (
                "output.times[1]",
                serde_json::json!({ "times": [0.0, probe, 1e-4] }),
            ),
        ] {
            let mut body = base_json.clone();
            body["output"] = output;
            let context = format!("{field} = {probe:e}");
            let bytes = body.to_string().into_bytes();
            match ImpactRequest::from_json_slice(&bytes, validator()) {
                Ok(request) => check_solve(&request, &context, &mut tally),
                Err(RequestError::Invalid(errors)) => {
                    assert!(
                        errors.iter().all(|e| e.field == field),
                        "{context}: {errors:?}"
                    );
                    tally.rejected += 1;
                }
                Err(other) => panic!("{context}: {other}"),
            }
        }
    }
    eprintln!(
        "head mass and output probes: {} rejected, {} solved, {} refused",
        tally.rejected, tally.solved, tally.refused
    );
    assert!(tally.rejected > 0 && tally.solved > 0);
}

/// The rigid model's fields, in the order of its key.
fn rigid_fields() -> &'static [head_impact::domain::Field] {
    Model::Rigid.fields()
}

/// Fields whose rules a change of a rigid `field` can break: its own, the closing speed, the
/// representable E / M and tau_sigma.
fn rigid_may_be_named(field: &str) -> Vec<String> {
    let mut named = vec![field.to_owned()];
    named.extend(
        [
            "impactor.velocity",
            "head.mass",
            "contact.e_inf",
            "contact.gamma",
        ]
        .map(str::to_owned),
    );
    named
}

/// Builds and solves a rigid scenario whose `mutated` fields (indices of [`rigid_fields`]) were
/// changed.
fn check_rigid(numbers: &[f64], mutated: &[usize], tally: &mut Tally) {
    let paths: Vec<&str> = rigid_fields().iter().map(|f| f.path()).collect();
    let context = format!(
        "rigid {:?}",
        mutated
            .iter()
            .map(|&i| (paths[i], numbers[i], numbers[i].to_bits()))
            .collect::<Vec<_>>()
    );
    let built = catch_unwind(|| Scenario::from_values(Model::Rigid, numbers))
        .unwrap_or_else(|_| panic!("{context}: a constructor panicked"));
    match built {
        Err(errors) => {
            assert!(!errors.is_empty(), "{context}");
            let allowed: Vec<String> = mutated
                .iter()
                .flat_map(|&i| rigid_may_be_named(paths[i]))
                .collect();
            for e in &errors {
                assert!(allowed.contains(&e.field), "{context}: unrelated {e}");
                assert!(
                    !e.message.is_empty() && e.message.len() < 400,
                    "{context}: {e}"
                );
            }
            tally.rejected += 1;
        }
        Ok(scenario) => {
            let request = ImpactCase::new(scenario, OutputSpec::default());
            check_solve(&request, &context, tally);
        }
    }
}

/// The first ten cases of tests/data/rigid_cases.json as numbers of the rigid fields.
fn rigid_bases() -> Vec<Vec<f64>> {
    let data: Value = serde_json::from_str(include_str!("../data/rigid_cases.json")).unwrap();
    data["cases"]
        .as_array()
        .unwrap()
        .iter()
        .take(10)
        .map(|case| {
            rigid_fields()
                .iter()
                .map(|f| {
                    let (body, name) = f.path().split_once('.').unwrap();
                    case["request"][body][name].as_f64().unwrap()
                })
                .collect()
        })
        .collect()
}

/// The rigid model at every probe of every field, and at random bits in several: never a panic
/// or a hang, and either errors naming a field the change feeds, a finite answer, or a refusal.
#[test]
fn rigid_fields_at_every_probe_and_random_bits_are_rejected_by_name_or_solved_finite() {
    let mut tally = Tally::default();
    let bases = rigid_bases();
    // contact.e0 is the bound of contact.e_inf.
    let e0 = rigid_fields()
        .iter()
        .position(|&f| f == head_impact::domain::Field::ContactE0)
        .unwrap();
    for base in &bases {
        for field in 0..base.len() {
            for probe in probes_near(base[field], &[base[e0]]) {
                let mut numbers = base.clone();
                numbers[field] = probe;
                check_rigid(&numbers, &[field], &mut tally);
            }
        }
    }
    let mut rng = Rng::new(0x31_2545_f491);
    for _ in 0..1000 {
        let mut numbers = bases[rng.below(bases.len())].clone();
        let mut mutated = Vec::new();
        for _ in 0..=rng.below(3) {
            let field = rng.below(numbers.len());
            numbers[field] = match rng.below(3) {
                0 => f64::from_bits(rng.next_u64()),
                1 => {
                    let sign = if rng.below(4) == 0 { -1.0 } else { 1.0 };
                    sign * numbers[field] * 10f64.powf(60.0 * rng.open01() - 30.0)
                }
                _ => numbers[field] * (0.5 + 1.5 * rng.open01()),
            };
            mutated.push(field);
        }
        check_rigid(&numbers, &mutated, &mut tally);
    }
    eprintln!(
        "rigid probes and rounds: {} rejected, {} solved, {} refused",
        tally.rejected, tally.solved, tally.refused
    );
    assert!(tally.rejected > 0 && tally.solved > 0);
}
