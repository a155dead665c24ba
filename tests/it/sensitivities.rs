//! `"sensitivities": true` of POST /impact (below HTTP): every derivative against central
//! differences of the solver, on the reference cases and on random scenarios.

use crate::common::cases;
use head_impact::contract::{Contract, Limits};
use head_impact::math::Rng;
use serde_json::{json, Value};

fn contract() -> &'static Contract {
    static CONTRACT: std::sync::OnceLock<Contract> = std::sync::OnceLock::new();
    CONTRACT.get_or_init(|| Contract::new(Limits::default()))
}

fn solve(request: &Value) -> Option<Value> {
    let answer =
        head_impact::service::impact::solve_body(request.to_string().as_bytes(), contract())
            .ok()?;
    serde_json::from_slice(&answer).ok()
}

/// The figures of an answer, by the names of the sensitivities block.
fn figure(answer: &Value, name: &str) -> Option<f64> {
    match name {
        "hic15" => answer["severity"]["rigid_head_acceleration"]["hic15"]["value"].as_f64(),
        _ => answer[name].as_f64(),
    }
}

const FIGURES: [&str; 5] = [
    "peak_force",
    "time_of_peak",
    "contact_duration",
    "impulse",
    "hic15",
];

/// The request's value at a field path (`head.radius`, `head_mass`).
fn at<'a>(request: &'a mut Value, path: &str) -> &'a mut Value {
    path.split('.').fold(request, |v, key| &mut v[key])
}

/// Checks every entry of `request`'s sensitivities against central differences; returns the
/// number of entries compared.
fn check(request: &Value, context: &str) -> usize {
    let mut asked = request.clone();
    asked["sensitivities"] = json!(true);
    let rigid = asked["model"] == "rigid";
    if asked.get("head_mass").is_none() && !rigid {
        asked["head_mass"] = json!(4.5);
    }
    let Some(answer) = solve(&asked) else {
        return 0;
    };
    let block = &answer["sensitivities"];
    let mut compared = 0;
    let fields: Vec<String> = block["peak_force"]
        .as_object()
        .expect("a map of fields")
        .keys()
        .cloned()
        .collect();
    // The model's fields, and the shells' head_mass of the severity block.
    assert_eq!(
        fields.len(),
        if rigid { 9 } else { 18 },
        "{context}: {fields:?}"
    );
    for field in &fields {
        let mut base = asked.clone();
        base.as_object_mut().unwrap().remove("sensitivities");
        let x = at(&mut base, field).as_f64().unwrap();
        // The step: 1e-5 of the value, or of the closing speed for a velocity at 0.
        let closing = asked["impactor"]["velocity"].as_f64().unwrap()
            - asked["head"]["velocity"].as_f64().unwrap();
        let step = 1e-5 * if x == 0.0 { closing } else { x.abs() };
        let shifted = |delta: f64| {
            let mut r = base.clone();
            *at(&mut r, field) = json!(x + delta);
            solve(&r)
        };
        let (Some(up), Some(down)) = (shifted(step), shifted(-step)) else {
            continue;
        };
        for name in FIGURES {
            let entry = &block[name][field];
            let (Some(y), Some(hi), Some(lo)) = (
                figure(&answer, name),
                figure(&up, name),
                figure(&down, name),
            ) else {
                assert!(entry.is_null(), "{context}: {name}/{field} should be null");
                continue;
            };
            if entry.is_null() {
                // No derivative only at a bound of the field (gamma = 1, the spring).
                assert!(
                    field == "contact.gamma" || field == "contact.e0" || field == "contact.e_inf",
                    "{context}: {name}/{field} is null"
                );
                continue;
            }
            let exact = entry["derivative"].as_f64().unwrap();
            let central = (hi - lo) / (2.0 * step);
            // Relative to the derivative, with the elasticity scale y / x as its floor (a
            // derivative near zero is judged against how the figure scales with the field).
            let scale = central
                .abs()
                .max((y / if x == 0.0 { closing } else { x }).abs());
            assert!(
                (exact - central).abs() <= 1e-5 * scale,
                "{context}: d {name} / d {field}: exact {exact}, central {central}, scale {scale}"
            );
            if let Some(elasticity) = entry["elasticity"].as_f64() {
                assert!(
                    (elasticity - exact * x / y).abs()
                        <= 1e-12 * elasticity.abs().max(1e-300) + 1e-15
                );
            }
            compared += 1;
        }
    }
    compared
}

#[test]
fn the_reference_cases_agree_with_central_differences() {
    let mut compared = 0;
    for (i, case) in cases().iter().enumerate() {
        let mut request = case["request"].clone();
        request.as_object_mut().unwrap().remove("output");
        compared += check(&request, &format!("case {i}"));
    }
    assert!(compared > 100, "only {compared} derivatives compared");
}

#[test]
fn random_scenarios_agree_with_central_differences() {
    let mut rng = Rng::new(0x5e45_1717);
    let uniform = |rng: &mut Rng, a: f64, b: f64| a + (b - a) * rng.open01();
    let mut scenarios = 0;
    let mut compared = 0;
    while scenarios < 100 {
        let shell = |rng: &mut Rng, velocity: f64| {
            json!({"radius": uniform(rng, 0.06, 0.12), "thickness": uniform(rng, 0.003, 0.01),
                "density": uniform(rng, 1000.0, 3000.0),
                "youngs_modulus": 10f64.powf(uniform(rng, 9.0, 10.5)),
                "poisson_ratio": uniform(rng, 0.2, 0.35), "velocity": velocity})
        };
        let head_velocity = uniform(&mut rng, -1.0, 1.0);
        let head = shell(&mut rng, head_velocity);
        let impactor_velocity = uniform(&mut rng, 2.0, 8.0);
        let mut impactor = shell(&mut rng, impactor_velocity);
        // Every fourth scenario: two equal shells (the reduced transform, where one body's
        // field moves the two damping rates apart).
        if scenarios % 4 == 0 {
            impactor = head.clone();
            impactor["velocity"] = json!(impactor_velocity);
        }
        let e_inf = 10f64.powf(uniform(&mut rng, 9.0, 10.0));
        let request = json!({"head": head, "impactor": impactor, "contact": {
            "radius": uniform(&mut rng, 0.005, 0.02), "e0": e_inf * uniform(&mut rng, 0.2, 0.95),
            "e_inf": e_inf, "gamma": uniform(&mut rng, 0.2, 0.95),
            "tau_eps": 10f64.powf(uniform(&mut rng, -7.5, -5.0))},
            "head_mass": uniform(&mut rng, 3.0, 6.0)});
        let n = check(&request, &format!("scenario {scenarios}: {request}"));
        if n > 0 {
            scenarios += 1;
            compared += n;
        }
    }
    eprintln!("{compared} derivatives compared over {scenarios} random scenarios");
    assert!(compared > 5000, "only {compared} derivatives compared");
}

/// The rigid model over masses 0.1 to 20 kg and stiffnesses 1e4 to 1e9 N/m: d figure / d mass
/// included, and d HIC15 / d head.mass with the head mass dividing the force.
#[test]
fn rigid_scenarios_agree_with_central_differences() {
    let mut rng = Rng::new(0x5e45_1731);
    let log_uniform = |rng: &mut Rng, a: f64, b: f64| (a.ln() + (b / a).ln() * rng.open01()).exp();
    let mut scenarios = 0;
    let mut compared = 0;
    while scenarios < 40 {
        let (m1, m2) = (
            log_uniform(&mut rng, 0.1, 20.0),
            log_uniform(&mut rng, 0.1, 20.0),
        );
        let e_inf = log_uniform(&mut rng, 1e4, 1e9);
        let mr = m1 * m2 / (m1 + m2);
        let head_velocity = rng.open01() * 2.0 - 1.0;
        let request = json!({"model": "rigid",
            "head": {"mass": m1, "velocity": head_velocity},
            "impactor": {"mass": m2, "velocity": head_velocity + 1.0 + 9.0 * rng.open01()},
            "contact": {"radius": 0.03, "e0": e_inf * (0.2 + 0.75 * rng.open01()), "e_inf": e_inf,
                "gamma": 0.2 + 0.75 * rng.open01(),
                "tau_eps": log_uniform(&mut rng, 0.03, 30.0) / (e_inf / mr).sqrt()}});
        let n = check(&request, &format!("scenario {scenarios}: {request}"));
        if n > 0 {
            scenarios += 1;
            compared += n;
        }
    }
    assert!(compared > 1500, "only {compared} derivatives compared");
}

#[test]
fn sensitivities_are_absent_unless_asked_for() {
    let mut request = cases()[0]["request"].clone();
    let plain = solve(&request).unwrap();
    assert!(plain.get("sensitivities").is_none());
    request["sensitivities"] = json!(false);
    assert!(solve(&request).unwrap().get("sensitivities").is_none());
}
