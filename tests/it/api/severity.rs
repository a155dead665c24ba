//! POST /severity and the severity block of POST /impact over HTTP.

use crate::common::validator;
use crate::common::{
    assert_problem, case_body, cases, error_fields, relative, spawn_app, spawn_app_with,
};
use head_impact::api::openapi::document_json;
use head_impact::contract::severity::SeverityRequest;
use head_impact::contract::Request;
use head_impact::contract::{Limits, RequestError};
use serde_json::{json, Value};

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[tokio::test]
async fn impact_severity_matches_severity_of_the_densely_sampled_pulse() {
    let app = spawn_app().await;
    for (i, case) in cases().iter().enumerate() {
        let name = case["name"].as_str().unwrap();
        let body: Value = app.post_impact(case_body(i)).await.json().await.unwrap();
        let block = &body["severity"];
        let rigid = &block["rigid_head_acceleration"];
        // The same pulse, 20001 samples over the contact, through POST /severity.
        let mut dense = case["request"].clone();
        dense["output"] = json!({"samples": 20001});
        let dense: Value = app
            .post_impact(dense.to_string())
            .await
            .json()
            .await
            .unwrap();
        let history = &dense["history"];
        let response = app
            .post_severity(&json!({
                "time": history["time"], "force": history["force"], "mass": 4.5
            }))
            .await;
        assert_eq!(response.status(), 200, "{name}");
        let sampled: Value = response.json().await.unwrap();
        let duration = number(&body["contact_duration"]);
        let step = duration / 20000.0;
        for hic in ["hic15", "hic36"] {
            let (got, want) = (&rigid[hic], &sampled[hic]);
            // The chords of 20001 samples differ from F by O(h^2): ~1e-9 relative here.
            assert!(
                relative(number(&got["value"]), number(&want["value"])) < 1e-7,
                "{name} {hic}: continuous {got} vs sampled {want}"
            );
            for end in ["t1", "t2"] {
                assert!(
                    (number(&got[end]) - number(&want[end])).abs() < 2.0 * step,
                    "{name} {hic}.{end}: {got} vs {want}"
                );
            }
        }
        assert!(
            relative(number(&rigid["gsi"]), number(&sampled["gsi"])) < 1e-7,
            "{name} gsi"
        );
        assert!(
            relative(
                number(&rigid["peak_acceleration"]["value"]),
                number(&sampled["peak_acceleration"]["value"])
            ) < 1e-8,
            "{name} peak"
        );
        assert_eq!(
            rigid["clip_3ms"],
            Value::Null,
            "{name}: microsecond contact"
        );
        assert_eq!(sampled["clip_3ms"], Value::Null);
        assert_eq!(rigid["risk"].as_array().unwrap().len(), 2);

        // The other figures of the block, from the answer's own numbers.
        let r0 = number(&case["request"]["contact"]["radius"]);
        let radius = number(&case["request"]["head"]["radius"]);
        assert_eq!(block["head_mass"], 4.5);
        assert!(
            relative(
                number(&block["peak_contact_pressure"]),
                number(&body["peak_force"]) / (std::f64::consts::PI * r0 * r0)
            ) < 1e-15
        );
        assert!(
            relative(
                number(&block["head_velocity_change"]),
                number(&body["impulse"]) / 4.5
            ) < 1e-15
        );
        let head = &body["derived"]["head"];
        for (front, speed) in [
            ("longitudinal", "longitudinal_wave_speed"),
            ("transverse", "transverse_wave_speed"),
        ] {
            let want = std::f64::consts::PI * radius / number(&head[speed]);
            assert!(relative(number(&block["antipode_arrival"][front]), want) < 1e-15);
        }
    }
}

#[tokio::test]
async fn head_mass_scales_the_block_and_is_part_of_the_cache_key() {
    let app = spawn_app().await;
    let mut request = cases()[0]["request"].clone();
    let light: Value = app
        .post_impact(request.to_string())
        .await
        .json()
        .await
        .unwrap();
    request["head_mass"] = json!(9.0);
    let response = app.post_impact(request.to_string()).await;
    assert_eq!(response.headers()["cache-status"], "head-impact; fwd=miss");
    let heavy: Value = response.json().await.unwrap();
    let (a, b) = (&light["severity"], &heavy["severity"]);
    assert_eq!(b["head_mass"], 9.0);
    assert!(
        relative(
            number(&a["head_velocity_change"]),
            2.0 * number(&b["head_velocity_change"])
        ) < 1e-15
    );
    // Half the acceleration: HIC scales by 2^-2.5.
    let ratio = number(&a["rigid_head_acceleration"]["hic15"]["value"])
        / number(&b["rigid_head_acceleration"]["hic15"]["value"]);
    assert!((ratio - 2f64.powf(2.5)).abs() < 1e-9 * ratio, "{ratio}");
    assert_eq!(a["peak_contact_pressure"], b["peak_contact_pressure"]);
    // 4.5 given explicitly is the default: the same cache entry.
    request["head_mass"] = json!(4.5);
    let response = app.post_impact(request.to_string()).await;
    assert_eq!(
        response.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    for bad in [json!(0.0), json!(-4.5), json!("heavy")] {
        request["head_mass"] = bad.clone();
        let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
        assert_eq!(
            problem["errors"][0]["field"], "head_mass",
            "{bad}: {problem}"
        );
    }
}

fn triangle() -> Value {
    json!({
        "time": [0.0, 0.002, 0.004, 0.006],
        "acceleration": [0.0, 60.0, 120.0, 0.0],
        "unit": "g"
    })
}

#[tokio::test]
async fn severity_answers_every_criterion_and_converts_units() {
    let app = spawn_app().await;
    let response = app.post_severity(&triangle()).await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    assert!(response.headers().get("cache-status").is_none());
    let g: Value = response.json().await.unwrap();
    assert_eq!(g["samples"], 4);
    assert_eq!(g["filter"], Value::Null);
    for member in [
        "hic15",
        "hic36",
        "gsi",
        "clip_3ms",
        "peak_acceleration",
        "risk",
    ] {
        assert!(!g[member].is_null(), "{member}: {g}");
    }
    assert_eq!(
        g["peak_acceleration"],
        json!({"value": 120.0, "time": 0.004})
    );
    let names: Vec<&str> = g["risk"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["Prasad-Mertz logistic", "NHTSA lognormal (2008 NCAP)"]
    );
    assert!(g["risk"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["hic_window"] == "HIC15"
            && c["hic"] == g["hic15"]["value"]
            && !c["citation"].as_str().unwrap().is_empty()));

    // The same pulse in m/s2, and as a force on 2 kg.
    let g0 = 9.80665;
    let scaled = |k: f64| -> Vec<f64> { [0.0, 60.0, 120.0, 0.0].iter().map(|a| a * k).collect() };
    let si: Value = app
        .post_severity(&json!({
            "time": [0.0, 0.002, 0.004, 0.006], "acceleration": scaled(g0), "unit": "m/s2"
        }))
        .await
        .json()
        .await
        .unwrap();
    let force: Value = app
        .post_severity(&json!({
            "time": [0.0, 0.002, 0.004, 0.006], "force": scaled(2.0 * g0), "mass": 2.0
        }))
        .await
        .json()
        .await
        .unwrap();
    for other in [&si, &force] {
        for hic in ["hic15", "hic36"] {
            assert!(relative(number(&g[hic]["value"]), number(&other[hic]["value"])) < 1e-14);
        }
        assert!(relative(number(&g["gsi"]), number(&other["gsi"])) < 1e-14);
    }
}

#[tokio::test]
async fn severity_applies_the_cfc_filter_only_when_asked() {
    let app = spawn_app().await;
    // 10 ms half-sine plus a 3 kHz ripple, at 100 kHz.
    let n = 1001;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-5).collect();
    let acceleration: Vec<f64> = time
        .iter()
        .map(|&t| {
            80.0 * (std::f64::consts::PI * t / 0.01).sin()
                + 20.0 * (2.0 * std::f64::consts::PI * 3000.0 * t).sin()
        })
        .collect();
    let raw: Value = app
        .post_severity(&json!({"time": time, "acceleration": acceleration, "unit": "g"}))
        .await
        .json()
        .await
        .unwrap();
    let response = app
        .post_severity(
            &json!({"time": time, "acceleration": acceleration, "unit": "g", "cfc": 1000}),
        )
        .await;
    assert_eq!(response.status(), 200);
    let filtered: Value = response.json().await.unwrap();
    assert_eq!(filtered["filter"]["cfc"], 1000);
    assert!(filtered["filter"]["method"]
        .as_str()
        .unwrap()
        .contains("J211"));
    // The ripple (3 kHz, gain 1/(1 + (3000/2077.5)^4) = 0.19 at CFC 1000) is mostly removed.
    let (peak_raw, peak_filtered) = (
        number(&raw["peak_acceleration"]["value"]),
        number(&filtered["peak_acceleration"]["value"]),
    );
    assert!(
        peak_raw > 95.0 && peak_filtered < 86.0,
        "{peak_raw} {peak_filtered}"
    );
}

#[tokio::test]
async fn every_severity_rule_names_its_field() {
    let app = spawn_app_with(|s| s.limits.max_samples = 8).await;
    let base = triangle();
    let with = |key: &str, value: Value| {
        let mut b = base.clone();
        b[key] = value;
        b
    };
    let without = |keys: &[&str]| {
        let mut b = base.clone();
        for k in keys {
            b.as_object_mut().unwrap().remove(*k);
        }
        b
    };
    let cases: Vec<(Value, &str)> = vec![
        (with("time", json!([0.0, "x", 0.004, 0.006])), "time[1]"),
        (
            with("acceleration", json!([0.0, null, 1.0, 0.0])),
            "acceleration[1]",
        ),
        (with("time", json!([0.0, 0.002, 0.002, 0.006])), "time[2]"),
        (with("time", json!([0.0, 0.003, 0.002, 0.006])), "time[2]"),
        (with("acceleration", json!([0.0, 1.0, 2.0])), "acceleration"),
        (with("time", json!([0.0])), "time"),
        (
            with("time", json!((0..9).map(|k| k as f64).collect::<Vec<_>>())),
            "time",
        ),
        (with("time", json!(3)), "time"),
        (without(&["time"]), "time"),
        (with("unit", json!("ft/s2")), "unit"),
        (without(&["unit"]), "unit"),
        (with("cfc", json!(100)), "cfc"),
        (with("cfc", json!("1000")), "cfc"),
        (with("mass", json!(1.0)), "mass"),
        (with("force", json!([0.0, 1.0, 2.0, 0.0])), "force"),
        (without(&["acceleration", "unit"]), "acceleration"),
        // Finite samples whose HIC and GSI overflow (found by the contract fuzzing: the answer
        // was a 200 with null criteria).
        (
            json!({"time": [-2.2250738585e-313, 5273869467439393.0],
                   "acceleration": [-6.979980984442791e16, 1.7976931348623155e308],
                   "unit": "m/s2"}),
            "acceleration",
        ),
        (
            json!({"time": [0.0, 0.01], "force": [0.0, 1e300], "mass": 1.0}),
            "force",
        ),
        (with("zz_unknown", json!(1)), "zz_unknown"),
        // Filter rules: 500 Hz sampling is too slow for CFC 1000; uneven steps for any class.
        (with("cfc", json!(1000)), "cfc"),
        (
            {
                let mut b = with("time", json!([0.0, 0.001, 0.0025, 0.003]));
                b["cfc"] = json!(60);
                b
            },
            "time",
        ),
    ];
    for (body, field) in cases {
        let problem = assert_problem(app.post_severity(&body).await, 422).await;
        assert_eq!(problem["type"], "urn:head-impact:problem:invalid-request");
        let fields = error_fields(&problem);
        assert!(
            fields.contains(&field),
            "{body}: want {field}, got {problem}"
        );
    }
    // Force without a positive mass.
    for mass in [json!(0.0), json!(-1.0), Value::Null] {
        let body = json!({"time": [0.0, 1.0], "force": [1.0, 2.0], "mass": mass});
        let problem = assert_problem(app.post_severity(&body).await, 422).await;
        assert_eq!(problem["errors"][0]["field"], "mass", "{problem}");
    }
    // Every violation at once.
    let body = json!({"time": [0.0, "a"], "acceleration": [1.0, 2.0], "unit": "furlong", "cfc": 7, "x": 1});
    let problem = assert_problem(app.post_severity(&body).await, 422).await;
    assert_eq!(problem["errors"].as_array().unwrap().len(), 4, "{problem}");
    // Not JSON; not JSON content.
    let response = app
        .client
        .post(format!("{}/severity", app.address))
        .header("content-type", "application/json")
        .body("{")
        .send()
        .await
        .unwrap();
    assert_problem(response, 400).await;
    let response = app
        .client
        .post(format!("{}/severity", app.address))
        .body("{}")
        .send()
        .await
        .unwrap();
    assert_problem(response, 415).await;
    assert_problem(app.get("/severity").await, 405).await;
}

#[test]
fn the_severity_schema_lists_exactly_the_parsers_fields() {
    let doc: Value = serde_json::from_str(&document_json(&Limits::default())).unwrap();
    let schema = &doc["components"]["schemas"]["AccelerationPulse"];
    assert_eq!(schema["additionalProperties"], false);
    let mut documented: Vec<String> = schema["properties"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    documented.sort();
    let mut body = triangle();
    body["zz_unknown"] = json!(1);
    let Err(RequestError::Invalid(errors)) =
        SeverityRequest::from_json_slice(body.to_string().as_bytes(), validator())
    else {
        panic!("an unknown field must be rejected");
    };
    let known = errors[0].message.rsplit_once(": ").unwrap().1;
    let mut parsed: Vec<String> = known.split(", ").map(str::to_owned).collect();
    parsed.sort();
    assert_eq!(documented, parsed);
    for (name, property) in schema["properties"].as_object().unwrap() {
        // A nullable named type (`cfc`) is documented by the type it refers to.
        let referenced = property["oneOf"]
            .as_array()
            .into_iter()
            .flatten()
            .find_map(|a| a["$ref"].as_str())
            .and_then(|r| r.rsplit('/').next())
            .map(|name| &doc["components"]["schemas"][name]["description"]);
        let description = property["description"]
            .as_str()
            .or_else(|| referenced.and_then(Value::as_str))
            .unwrap_or_default();
        assert!(description.contains("Range"), "{name}: {description}");
        assert!(
            description.contains('('),
            "{name} needs a unit: {description}"
        );
    }
    // The documented example is accepted.
    let example = &doc["components"]["schemas"]["SeverityRequest"]["example"];
    assert!(SeverityRequest::from_json_slice(example.to_string().as_bytes(), validator()).is_ok());
    let paths = &doc["paths"]["/severity"]["post"]["responses"];
    for status in ["400", "405", "408", "413", "415", "422", "500", "503"] {
        assert!(paths[status].is_object(), "{status}");
    }
}
