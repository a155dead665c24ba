//! POST /impact/sweep over HTTP: per-point problems, ranges, whole-request errors, the
//! shared cache, and the paper's Fig. 7 statement on the fractional order.

use crate::common::{assert_problem, cases, error_fields, relative, spawn_app};
use serde_json::{json, Value};

fn base() -> Value {
    cases()[0]["request"].clone()
}

#[tokio::test]
async fn an_invalid_value_fails_only_its_point() {
    let app = spawn_app().await;
    let values = [0.3, 0.6, 1.5, 1.0];
    let response = app
        .post_sweep(&json!({"base": base(), "parameter": "contact.gamma", "values": values}))
        .await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    assert_eq!(answer["parameter"], "contact.gamma");
    let points = answer["points"].as_array().unwrap();
    assert_eq!(points.len(), values.len());
    for (point, &value) in points.iter().zip(&values) {
        assert_eq!(point["value"], value);
        if value > 1.0 {
            let problem = &point["problem"];
            assert_eq!(problem["status"], 422);
            assert_eq!(problem["errors"][0]["field"], "contact.gamma");
            assert!(point.get("result").is_none());
            continue;
        }
        // Each result is the summary of the /impact answer for the same request.
        let mut request = base();
        request["contact"]["gamma"] = json!(value);
        let single: Value = app
            .post_impact(request.to_string())
            .await
            .json()
            .await
            .unwrap();
        let result = &point["result"];
        for figure in ["peak_force", "time_of_peak", "contact_duration", "impulse"] {
            assert_eq!(result[figure], single[figure], "gamma {value} {figure}");
        }
        assert!(result.get("history").is_none(), "history only on request");
    }
    // The reference case itself (gamma 0.6) was one of the points.
    let expect = &cases()[0]["expect"];
    let peak = points[1]["result"]["peak_force"].as_f64().unwrap();
    assert!(relative(peak, expect["peak_force"].as_f64().unwrap()) < 1e-10);
}

#[tokio::test]
async fn a_log_range_gives_equal_ratios_and_the_history_on_request() {
    let app = spawn_app().await;
    let mut with_grid = base();
    with_grid["output"] = json!({"samples": 16});
    let body = json!({"base": with_grid, "parameter": "contact.tau_eps",
                      "range": {"min": 1e-9, "max": 1e-3, "points": 7, "scale": "log"},
                      "history": true});
    let answer: Value = app.post_sweep(&body).await.json().await.unwrap();
    let points = answer["points"].as_array().unwrap();
    assert_eq!(points.len(), 7);
    for (k, point) in points.iter().enumerate() {
        let want = 10f64.powi(k as i32 - 9);
        let got = point["value"].as_f64().unwrap();
        assert!(
            relative(got, want) < 1e-14,
            "point {k}: {got:e} vs {want:e}"
        );
        if let Some(result) = point.get("result") {
            let history = &result["history"];
            assert_eq!(history["time"].as_array().unwrap().len(), 16);
            assert_eq!(history["force"].as_array().unwrap().len(), 16);
        }
    }
    assert_eq!(points[0]["value"], 1e-9);
    assert_eq!(points[6]["value"], 1e-3);
    // A linear range, default scale.
    let body = json!({"base": base(), "parameter": "impactor.velocity",
                      "range": {"min": 1, "max": 3, "points": 5}});
    let answer: Value = app.post_sweep(&body).await.json().await.unwrap();
    let values: Vec<f64> = answer["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    assert_eq!(values, [1.0, 1.5, 2.0, 2.5, 3.0]);
    // The linear model: force is proportional to the closing speed.
    let peaks: Vec<f64> = answer["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["result"]["peak_force"].as_f64().unwrap())
        .collect();
    for (v, p) in values.iter().zip(&peaks) {
        assert!(relative(p / v, peaks[0] / values[0]) < 1e-9, "{v}: {p}");
    }
}

#[tokio::test]
async fn bad_sweeps_are_one_problem_naming_the_fields() {
    let app = spawn_app().await;
    let mut thick = base();
    thick["head"]["thickness"] = json!(0.09);
    let cases = [
        (
            json!({"base": base(), "parameter": "contact.colour", "values": [1]}),
            "parameter",
        ),
        (
            json!({"base": base(), "parameter": "contact.gamma",
                "range": {"min": 0.1, "max": 1, "points": 100000}}),
            "range.points",
        ),
        (
            json!({"base": base(), "parameter": "contact.gamma"}),
            "values",
        ),
        (
            json!({"base": thick, "parameter": "contact.gamma", "values": [0.5, 0.7]}),
            "base.head.thickness",
        ),
        (
            json!({"parameter": "contact.gamma", "values": [0.5]}),
            "base",
        ),
    ];
    for (body, field) in cases {
        let problem = assert_problem(app.post_sweep(&body).await, 422).await;
        let fields = error_fields(&problem);
        assert_eq!(fields, [field], "{body}");
    }
}

#[tokio::test]
async fn repeated_points_are_cache_hits() {
    let app = spawn_app().await;
    let body = json!({"base": base(), "parameter": "head_mass", "values": [4.5, 5.0, 4.5]});
    let first = app.post_sweep(&body).await;
    assert_eq!(first.headers()["cache-status"], "head-impact; fwd=miss");
    assert_eq!(app.metric("head_impact_solver_runs_total").await, 2.0);
    let first = first.bytes().await.unwrap();
    let second = app.post_sweep(&body).await;
    assert_eq!(
        second.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(second.bytes().await.unwrap(), first);
    assert_eq!(app.metric("head_impact_solver_runs_total").await, 2.0);
    // The base itself (head_mass 4.5) is now an /impact hit.
    let single = app.post_impact(base().to_string()).await;
    assert_eq!(
        single.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
}

/// The paper's Fig. 7 parameter set (section 5): equal shells, rho = 1e3 kg/m^3,
/// E0 = 5.025 GPa and E_inf = 5.69 GPa (stiffnesses, N/m), V0 = 1 m/s, r0 = 5 cm. The paper
/// does not give R, h, E or nu for this figure; those are the first reference case's. Its
/// tau_eps is garbled in the text ("2022 s"), so the test sweeps gamma at `tau_eps`.
fn fig7_base(tau_eps: f64) -> Value {
    let shell = |velocity: f64| {
        json!({"radius": 0.08, "thickness": 0.007, "density": 1000, "youngs_modulus": 6.5e9,
               "poisson_ratio": 0.22, "velocity": velocity})
    };
    json!({"head": shell(0.0), "impactor": shell(1.0),
           "contact": {"radius": 0.05, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.5,
                       "tau_eps": tau_eps}})
}

/// Peak force and contact duration of a gamma sweep from 0.1 to 1 at `tau_eps`.
async fn gamma_trend(app: &crate::common::TestApp, tau_eps: f64) -> (Vec<f64>, Vec<f64>) {
    let body = json!({"base": fig7_base(tau_eps), "parameter": "contact.gamma",
                      "range": {"min": 0.1, "max": 1.0, "points": 10}});
    let answer: Value = app.post_sweep(&body).await.json().await.unwrap();
    let points = answer["points"].as_array().unwrap();
    let figure = |name: &str| -> Vec<f64> {
        points
            .iter()
            .map(|p| p["result"][name].as_f64().unwrap_or_else(|| panic!("{p}")))
            .collect()
    };
    (figure("peak_force"), figure("contact_duration"))
}

/// Each value at least the one before, up to a relative 1e-12 (rounding), and the last
/// clearly above the first.
fn rises(values: &[f64]) -> bool {
    values.windows(2).all(|w| w[1] >= w[0] * (1.0 - 1e-12))
        && values[values.len() - 1] > values[0] * (1.0 + 1e-6)
}

fn falls(values: &[f64]) -> bool {
    let negated: Vec<f64> = values.iter().map(|v| -v).collect();
    rises(&negated)
}

/// Fig. 7: "maximum of the contact force increases tending to the maximal contact force at
/// the fractional parameter equal to unity. The duration of contact of colliding bodies also
/// increases with the increase in the fractional parameter."
///
/// What the model computes for the paper's parameter set (tau_eps = 2022 s as printed): the
/// peak force does rise with gamma towards its gamma = 1 value (the first half holds), but
/// the contact duration falls (the second half does not). With tau_eps = 1 us instead, both
/// trends reverse: the statement depends on the parameters, as the issue warns.
#[tokio::test]
async fn fig7_fractional_order_trend() {
    let app = spawn_app().await;
    let (peak, duration) = gamma_trend(&app, 2022.0).await;
    println!("tau_eps 2022 s, gamma 0.1..1: peak {peak:?}\n  duration {duration:?}");
    assert!(
        rises(&peak),
        "the paper's first half: peak rises with gamma: {peak:?}"
    );
    let top = peak.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        top <= peak[9] * (1.0 + 1e-12),
        "the largest peak is at gamma = 1"
    );
    assert!(
        falls(&duration),
        "computed: the duration falls with gamma, against the paper: {duration:?}"
    );

    let (peak, duration) = gamma_trend(&app, 1e-6).await;
    println!("tau_eps 1 us, gamma 0.1..1: peak {peak:?}\n  duration {duration:?}");
    assert!(
        falls(&peak),
        "at tau_eps = 1 us the peak falls with gamma: {peak:?}"
    );
    assert!(
        rises(&duration),
        "at tau_eps = 1 us the duration rises: {duration:?}"
    );
}
