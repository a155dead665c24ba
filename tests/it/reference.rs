//! The solver against the 30-digit reference answers of `tests/data/impact_cases.json`
//! (a copy of `shared/reference/impact_cases.json`) and of `tests/data/near_lip_cases.json`
//! (poles beside the lip of the cut, from `examples/near_lip_cases.rs` and
//! `scripts/near-lip-reference.py`).

use crate::common::validator;
use crate::common::{cases, near_lip_cases, relative_to};
use head_impact::contract::answer::ModelDerivedResponse;
use head_impact::contract::ImpactRequest;
use serde_json::Value;

#[test]
fn reference_cases_match_to_1e_10() {
    check_cases(&cases(), 1e-10);
}

/// Issue 13: unequal pairs at gamma 0.95..0.999 with a pole within 1e-6 rad of the lip, four per
/// decade of that distance from 1e-12 rad, where the cut rule uses its near-lip windows. Before
/// the windows had rules of their own, these were off by up to 5e-10 of the peak.
#[test]
fn near_lip_cases_match_to_1e_13() {
    let cases = &near_lip_cases();
    assert_eq!(cases.len(), 24);
    for case in cases {
        let lip = case["lip_distance"].as_f64().unwrap();
        assert!(lip < 1e-6, "{}: {lip}", case["name"]);
        let gamma = case["request"]["contact"]["gamma"].as_f64().unwrap();
        assert!((0.95..0.999).contains(&gamma));
    }
    check_cases(cases, 1e-13);
}

/// The force on a uniform grid (`force_on_grid`: each exponential advanced by one
/// multiplication a sample, the slowest cut nodes summed as a Taylor series in t) against the
/// force computed at each of those times on its own (`model_force`: every exponential
/// evaluated afresh), for the reference and the near-lip cases at 16, 256 and 4096 samples over
/// the contact: within 2.5e-14 of the peak (the worst is 1.6e-14). The recurrences round once a
/// sample; without their restarts every 128 samples the error grew with the samples, to 2.2e-13
/// of the peak at 4096.
#[test]
fn grid_forces_match_the_force_evaluated_at_each_time() {
    let mut checked = 0;
    let mut worst = 0.0f64;
    for case in cases().iter().chain(&near_lip_cases()) {
        let name = case["name"].as_str().unwrap();
        let request = ImpactRequest::validate(&case["request"], validator()).expect("valid");
        let solution = head_impact::solver::Solution::new(request.scenario()).unwrap();
        let summary = solution.summary().unwrap();
        let end = summary.contact_duration.expect("contact ends");
        for samples in [16, 256, 4096] {
            let step = end / (samples - 1) as f64;
            let grid = solution.force_on_grid(step, samples, summary.contact_duration);
            let bound = 2.5e-14;
            for (k, &got) in grid.iter().enumerate().take(samples - 1).skip(1) {
                let want = solution.model_force(k as f64 * step);
                let err = (got - want).abs() / summary.peak_force;
                worst = worst.max(err / bound);
                assert!(
                    err < bound,
                    "{name}, {samples} samples, sample {k}: {got} against {want} ({err:e} of the peak)"
                );
                checked += 1;
            }
        }
    }
    println!("{checked} grid forces, the worst at {worst:.2} of its bound");
    assert!(checked > 27 * 4000);
}

/// Each case's peak, time of peak, contact duration and impulse within `bound` relative, its
/// forces within `bound` of the peak, and (where given) its derived quantities within 1e-12.
fn check_cases(cases: &[Value], bound: f64) {
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let request = ImpactRequest::validate(&case["request"], validator()).expect("valid");
        let answer =
            head_impact::service::impact(&request).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expect = &case["expect"];
        let figures = [
            ("peak_force", answer.peak_force),
            ("time_of_peak", answer.time_of_peak),
            (
                "contact_duration",
                answer.contact_duration.expect("contact ends"),
            ),
            ("impulse", answer.impulse),
        ];
        for (key, got) in figures {
            let want = expect[key].as_f64().unwrap();
            let err = relative_to(got, want);
            println!("{name} {key}: got {got:e} want {want:e} rel {err:.2e}");
            assert!(
                err < bound,
                "{name} {key}: got {got} want {want} (relative error {err:e})"
            );
        }
        let derived = serde_json::to_value(answer.derived).unwrap();
        for body in ["head", "impactor"]
            .iter()
            .filter(|_| expect.get("derived").is_some())
        {
            for (key, want) in expect["derived"][body].as_object().unwrap() {
                let got = derived[body][key].as_f64().unwrap();
                let want = want.as_f64().unwrap();
                assert!(
                    relative_to(got, want) < 1e-12,
                    "{name} derived.{body}.{key}: got {got} want {want}"
                );
            }
        }
        if let Some(tau_sigma) = expect["derived"]["tau_sigma"].as_f64() {
            assert!(
                relative_to(
                    match answer.derived {
                        ModelDerivedResponse::Shells(d) => d.tau_sigma,
                        ModelDerivedResponse::Rigid(d) => d.tau_sigma,
                    },
                    tau_sigma
                ) < 1e-12,
                "{name} tau_sigma"
            );
        }
        let solution = head_impact::solver::Solution::new(request.scenario()).unwrap();
        for point in expect["force_at"].as_array().unwrap() {
            let t = point["t"].as_f64().unwrap();
            let want = point["force"].as_f64().unwrap();
            let got = solution.model_force(t);
            let err = (got - want).abs() / answer.peak_force;
            println!("{name} F({t:e}) = {got} want {want} err/peak {err:.2e}");
            assert!(err < bound, "{name} force at {t}: got {got} want {want}");
        }
    }
}
