//! POST /fit over HTTP: a fit of a pulse the service computed, CSV input, and each bad input a
//! 422 naming its field.

use crate::common::{assert_problem, cases, error_fields, spawn_app, TestApp};
use serde_json::{json, Value};

/// Reference case 0's scenario and its pulse at 60 times (from POST /impact itself).
async fn measured(app: &TestApp) -> (Value, Vec<f64>, Vec<f64>) {
    let mut scenario = cases()[0]["request"].clone();
    let object = scenario.as_object_mut().unwrap();
    object.remove("output");
    object.remove("head_mass");
    let first: Value = app
        .post_impact(scenario.to_string())
        .await
        .json()
        .await
        .unwrap();
    let end = first["contact_duration"].as_f64().unwrap();
    let time: Vec<f64> = (0..60).map(|k| 1.1 * end * k as f64 / 59.0).collect();
    let mut request = scenario.clone();
    request["output"] = json!({ "times": time });
    let answer: Value = app
        .post_impact(request.to_string())
        .await
        .json()
        .await
        .unwrap();
    let force = answer["history"]["force"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    (scenario, time, force)
}

fn request(scenario: &Value, fit: Value, measured: Value) -> Value {
    let mut r = scenario.clone();
    r["fit"] = fit;
    r["measured"] = measured;
    r
}

#[tokio::test]
async fn a_pulse_of_the_model_is_fitted_from_json_and_from_csv_alike() {
    let app = spawn_app().await;
    let (scenario, time, force) = measured(&app).await;
    let mut start = scenario.clone();
    let truth = scenario["contact"]["e_inf"].as_f64().unwrap();
    start["contact"]["e_inf"] = json!(truth * 1.5);
    let from_json = request(
        &start,
        json!(["e_inf"]),
        json!({"time": time, "force": force}),
    );
    let response = app.post_json("/fit", from_json.to_string()).await;
    assert_eq!(response.status(), 200);
    let a: Value = response.json().await.unwrap();
    assert_eq!(a["converged"], true, "{a:#}");
    let value = a["parameters"][0]["value"].as_f64().unwrap();
    assert!(((value - truth) / truth).abs() < 1e-6, "{value} vs {truth}");
    assert_eq!(a["degrees_of_freedom"], 59);
    assert_eq!(a["fitted"]["history"]["time"].as_array().unwrap().len(), 60);
    let csv: String = std::iter::once("time,force\n".to_owned())
        .chain(
            time.iter()
                .zip(&force)
                .map(|(t, f)| format!("{t:e},{f:e}\n")),
        )
        .collect();
    let from_csv = request(&start, json!(["e_inf"]), json!({ "csv": csv }));
    let b: Value = app
        .post_json("/fit", from_csv.to_string())
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(a["parameters"], b["parameters"]);
}

#[tokio::test]
async fn each_bad_input_is_a_422_naming_its_field() {
    let app = spawn_app().await;
    let (scenario, time, force) = measured(&app).await;
    let short: Vec<f64> = force[..10].to_vec();
    let mut backwards = time.clone();
    backwards.swap(3, 4);
    let mut negative = time.clone();
    negative[0] = -1e-9;
    let zeros = vec![0.0; time.len()];
    let fit = json!(["e0", "gamma"]);
    let bad: Vec<(Value, &str)> = vec![
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": time, "force": short}),
            ),
            "measured.force",
        ),
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": &time[..2], "force": &force[..2]}),
            ),
            "measured.time",
        ),
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": backwards, "force": force}),
            ),
            "measured.time",
        ),
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": negative, "force": force}),
            ),
            "measured.time",
        ),
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": time, "force": zeros}),
            ),
            "measured.force",
        ),
        (
            request(
                &scenario,
                json!(["e0", "e0"]),
                json!({"time": time, "force": force}),
            ),
            "fit[1]",
        ),
        (
            request(
                &scenario,
                json!(["stiffness"]),
                json!({"time": time, "force": force}),
            ),
            "fit[0]",
        ),
        (
            request(&scenario, json!([]), json!({"time": time, "force": force})),
            "fit",
        ),
        (
            request(&scenario, fit.clone(), json!({"csv": "t,f\n0,0\n"})),
            "measured.csv",
        ),
        (
            request(
                &scenario,
                fit.clone(),
                json!({"time": time, "force": force, "sigma": -1.0}),
            ),
            "measured.sigma",
        ),
    ];
    for (body, field) in bad {
        let response = app.post_json("/fit", body.to_string()).await;
        let problem = assert_problem(response, 422).await;
        let fields = error_fields(&problem);
        assert!(
            fields.iter().any(|f| f.starts_with(field)),
            "expected {field} among {fields:?}"
        );
    }
    // A non-fitted contact field may not be omitted.
    let mut missing = request(&scenario, fit, json!({"time": time, "force": force}));
    missing["contact"]
        .as_object_mut()
        .unwrap()
        .remove("tau_eps");
    let problem = assert_problem(app.post_json("/fit", missing.to_string()).await, 422).await;
    assert!(
        error_fields(&problem).contains(&"contact.tau_eps"),
        "{problem}"
    );
}
