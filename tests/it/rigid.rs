//! The rigid-body model (`"model": "rigid"`, MODEL.md "The whole impact") against its closed
//! forms, an ODE integration that shares no code with the solver, and 30-digit reference
//! answers of an independent inversion (`tests/data/rigid_cases.json`, by
//! `scripts/rigid-reference.py`: mpmath's Talbot contour checked against de Hoog's method).

use crate::common::validator;
use head_impact::contract::{ImpactRequest, Request};
use head_impact::domain::ImpactCase;
use head_impact::math::Rng;
use serde_json::{json, Value};

fn case(request: &Value) -> ImpactCase {
    ImpactRequest::from_json_slice(request.to_string().as_bytes(), validator())
        .unwrap_or_else(|e| panic!("{request}: {e:?}"))
}

fn solve(request: &Value) -> Value {
    let answer = head_impact::service::impact(&case(request)).expect("solved");
    serde_json::from_slice(&answer.to_json().unwrap()).unwrap()
}

fn rigid(m1: f64, m2: f64, v1: f64, v2: f64, contact: Value) -> Value {
    json!({
        "model": "rigid",
        "head": {"mass": m1, "velocity": v1},
        "impactor": {"mass": m2, "velocity": v2},
        "contact": contact,
    })
}

fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.open01() * (hi.ln() - lo.ln())).exp()
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// E0 = E_inf is a spring: F = dV sqrt(k m_r) sin(w t), w = sqrt(k / m_r), for pi / w; impulse
/// 2 m_r dV; restitution 1; M1 dv1 = -M2 dv2 = impulse.
#[test]
fn a_spring_is_a_half_sine_with_restitution_one() {
    let mut rng = Rng::new(31);
    for k in 0..60 {
        let (m1, m2) = (
            log_uniform(&mut rng, 0.1, 20.0),
            log_uniform(&mut rng, 0.1, 20.0),
        );
        let stiffness = log_uniform(&mut rng, 1e4, 1e10);
        let v1 = rng.open01() * 3.0 - 2.0;
        let v2 = v1 + 0.5 + 14.5 * rng.open01();
        // Any order and relaxation time: a spring has none of either.
        let gamma = if k % 3 == 0 {
            1.0
        } else {
            0.05 + 0.95 * rng.open01()
        };
        let mut request = rigid(
            m1,
            m2,
            v1,
            v2,
            json!({"radius": 0.03, "e0": stiffness, "e_inf": stiffness, "gamma": gamma,
                   "tau_eps": log_uniform(&mut rng, 1e-9, 1.0)}),
        );
        request["output"] = json!({"samples": 33});
        let answer = solve(&request);
        let mr = m1 * m2 / (m1 + m2);
        let dv = v2 - v1;
        let w = (stiffness / mr).sqrt();
        let amplitude = dv * (stiffness * mr).sqrt();
        let context = format!("case {k}: {request}");
        let close = |got: f64, want: f64, scale: f64, what: &str| {
            assert!(
                (got - want).abs() <= 1e-12 * scale,
                "{what}: {got} against {want}, {context}"
            );
        };
        let duration = answer["contact_duration"].as_f64().unwrap();
        close(
            duration,
            std::f64::consts::PI / w,
            duration,
            "contact_duration",
        );
        close(
            answer["peak_force"].as_f64().unwrap(),
            amplitude,
            amplitude,
            "peak_force",
        );
        let impulse = answer["impulse"].as_f64().unwrap();
        close(impulse, 2.0 * mr * dv, impulse, "impulse");
        let time = numbers(&answer["history"]["time"]);
        let force = numbers(&answer["history"]["force"]);
        for (t, f) in time.iter().zip(&force) {
            close(*f, amplitude * (w * t).sin(), amplitude, &format!("F({t})"));
        }
        let separation = &answer["separation"];
        close(
            separation["restitution"].as_f64().unwrap(),
            1.0,
            1.0,
            "restitution",
        );
        let after1 = separation["head_velocity"].as_f64().unwrap();
        let after2 = separation["impactor_velocity"].as_f64().unwrap();
        let scale = m1 * v1.abs().max(after1.abs()) + m2 * v2.abs().max(after2.abs());
        close(m1 * (after1 - v1), impulse, scale, "M1 dv1");
        close(m2 * (after2 - v2), -impulse, scale, "M2 dv2");
        // The severity block is the head's: a = F / M1, and its velocity change I / M1.
        let severity = &answer["severity"];
        assert_eq!(severity["head_mass"].as_f64().unwrap(), m1, "{context}");
        close(
            severity["head_velocity_change"].as_f64().unwrap(),
            impulse / m1,
            impulse / m1,
            "head_velocity_change",
        );
    }
}

/// gamma = 1: (31) is an ordinary differential equation, and with M1 u1'' = F, M2 u2'' = -F
/// and the compression d = u2 - u1 the whole impact is
///
/// ```text
/// F' = (E0 d + E0 tau_sigma d' - F) / tau_eps,   d'' = -F / m_r,   F(0) = d(0) = 0, d'(0) = dV
/// ```
///
/// integrated here by the classical Runge-Kutta method (the force is a sum of exponentials,
/// which it follows to the step's fourth order).
#[test]
fn gamma_one_follows_the_equations_of_motion() {
    let mut rng = Rng::new(7);
    for k in 0..25 {
        let (m1, m2) = (
            log_uniform(&mut rng, 0.1, 20.0),
            log_uniform(&mut rng, 0.1, 20.0),
        );
        let e_inf = log_uniform(&mut rng, 1e4, 1e10);
        let e0 = e_inf * log_uniform(&mut rng, 0.05, 0.95);
        let mr = m1 * m2 / (m1 + m2);
        let tau_eps = log_uniform(&mut rng, 1e-2, 1e2) / (e_inf / mr).sqrt();
        let tau_sigma = tau_eps * e_inf / e0;
        let dv = 0.5 + 10.0 * rng.open01();
        let mut request = rigid(
            m1,
            m2,
            0.0,
            dv,
            json!({"radius": 0.03, "e0": e0, "e_inf": e_inf, "gamma": 1.0, "tau_eps": tau_eps}),
        );
        request["output"] = json!({"samples": 9});
        let answer = solve(&request);
        let time = numbers(&answer["history"]["time"]);
        let force = numbers(&answer["history"]["force"]);
        let peak = answer["peak_force"].as_f64().unwrap();
        let rate = |s: [f64; 3]| {
            let [f, d, v] = s;
            [(e0 * d + e0 * tau_sigma * v - f) / tau_eps, v, -f / mr]
        };
        let end = *time.last().unwrap();
        let steps = 200_000;
        let h = end / steps as f64;
        let mut state = [0.0, 0.0, dv];
        let mut next = 1;
        for n in 1..=steps {
            let add = |s: [f64; 3], k: [f64; 3], c: f64| [0, 1, 2].map(|i| s[i] + c * k[i]);
            let k1 = rate(state);
            let k2 = rate(add(state, k1, h / 2.0));
            let k3 = rate(add(state, k2, h / 2.0));
            let k4 = rate(add(state, k3, h));
            state =
                [0, 1, 2].map(|i| state[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            if n * 8 == next * steps {
                // The last sample is the end of the contact, where the answer is 0 by definition.
                if next < 8 {
                    assert!(
                        (state[0] - force[next]).abs() <= 1e-9 * peak,
                        "case {k}: F({}) {} against Runge-Kutta {}: {request}",
                        time[next],
                        force[next],
                        state[0]
                    );
                } else {
                    assert!(
                        state[0].abs() <= 1e-9 * peak,
                        "case {k}: F(T) = {}",
                        state[0]
                    );
                }
                next += 1;
            }
        }
        assert_eq!(next, 9);
    }
}

/// Every reference case: the forces at seven times within 1e-12 of the peak; the peak, the
/// impulse, the time of the peak and the contact duration to 1e-12 relative (both methods find
/// the time of the peak as the zero of F', not as the top of F).
#[test]
fn the_rigid_reference_cases_match_an_independent_inversion() {
    let data: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/rigid_cases.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 100);
    // The largest error of each figure: peak, impulse, time of peak, duration (relative), forces
    // (of the peak).
    let mut worst = [0.0f64; 5];
    for (k, case) in cases.iter().enumerate() {
        let expected = &case["expected"];
        let mut request = case["request"].clone();
        request["output"] = json!({"times": expected["times"]});
        let answer = solve(&request);
        let peak = expected["peak_force"].as_f64().unwrap();
        let context = format!("case {k}: {}", case["request"]);
        let figure = |name: &str| answer[name].as_f64().unwrap();
        let want = |name: &str| expected[name].as_f64().unwrap();
        for (i, name) in ["peak_force", "impulse", "time_of_peak"].iter().enumerate() {
            worst[i] = worst[i].max(((figure(name) - want(name)) / want(name)).abs());
        }
        assert!(
            (figure("peak_force") - peak).abs() <= 1e-12 * peak,
            "peak {} against {peak}: {context}",
            figure("peak_force")
        );
        assert!(
            (figure("impulse") - want("impulse")).abs() <= 1e-12 * want("impulse"),
            "impulse {} against {}: {context}",
            figure("impulse"),
            want("impulse")
        );
        assert!(
            (figure("time_of_peak") - want("time_of_peak")).abs() <= 1e-12 * want("time_of_peak"),
            "time_of_peak {} against {}: {context}",
            figure("time_of_peak"),
            want("time_of_peak")
        );
        match expected["contact_duration"].as_f64() {
            Some(duration) => {
                let got = answer["contact_duration"].as_f64().expect(&context);
                worst[3] = worst[3].max(((got - duration) / duration).abs());
                assert!(
                    (got - duration).abs() <= 1e-12 * duration,
                    "contact_duration {got} against {duration}: {context}"
                );
            }
            None => assert!(answer["contact_duration"].is_null(), "{context}"),
        }
        let forces = numbers(&answer["history"]["force"]);
        for (i, (got, want)) in forces.iter().zip(numbers(&expected["forces"])).enumerate() {
            worst[4] = worst[4].max((got - want).abs() / peak);
            assert!(
                (got - want).abs() <= 1e-12 * peak,
                "F(t{i}) {got} against {want}: {context}"
            );
        }
    }
    eprintln!(
        "{} rigid cases: peak {:.1e}, impulse {:.1e}, time of peak {:.1e}, duration {:.1e} \
         relative; forces {:.1e} of the peak",
        cases.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4]
    );
}
