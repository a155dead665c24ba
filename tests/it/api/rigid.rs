//! `"model": "rigid"` over HTTP: the model decides the bodies' form (errors name the foreign and
//! the missing fields), every operation takes it (sweep and uncertainty over the masses, roots,
//! the root locus, the cache key), and every answer's `warnings` say what it is.

use crate::common::{assert_problem, case_body, error_fields, spawn_app};
use serde_json::{json, Value};

/// README's whole-impact example: a 5 kg padded impactor at 5 m/s on a 4.5 kg head.
fn rigid() -> Value {
    json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 400000.0, "e_inf": 800000.0, "gamma": 0.5,
            "tau_eps": 0.001}})
}

fn codes(answer: &Value) -> Vec<&str> {
    answer["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .map(|w| w["code"].as_str().unwrap())
        .collect()
}

#[tokio::test]
async fn the_model_decides_the_bodies_form_and_every_fault_is_named() {
    let app = spawn_app().await;
    let mut request = rigid();
    request["head"]["radius"] = json!(0.08);
    request["impactor"].as_object_mut().unwrap().remove("mass");
    request["head_mass"] = json!(4.0);
    let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
    assert_eq!(
        error_fields(&problem),
        ["head.radius", "impactor.mass", "head_mass"],
        "{problem}"
    );
    assert!(problem["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("not of the rigid model"));

    // Rigid bodies without the model: one error per body, which says what to write.
    let mut request = rigid();
    request.as_object_mut().unwrap().remove("model");
    let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
    assert_eq!(error_fields(&problem), ["head", "impactor"], "{problem}");
    assert!(problem["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains(r#""model": "rigid""#));

    // A shell in a rigid request, and a model that is not one.
    let mut request: Value = serde_json::from_str(&case_body(0)).unwrap();
    request["model"] = json!("rigid");
    let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
    assert_eq!(error_fields(&problem), ["head", "impactor"], "{problem}");
    request["model"] = json!("Rigid");
    let problem = assert_problem(app.post_impact(request.to_string()).await, 422).await;
    assert_eq!(error_fields(&problem), ["model"], "{problem}");
}

#[tokio::test]
async fn a_rigid_answer_is_the_whole_impact_and_says_so() {
    let app = spawn_app().await;
    let response = app.post_impact(rigid().to_string()).await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    // A contact of milliseconds, a velocity change of metres per second, a crash-test HIC.
    let duration = answer["contact_duration"].as_f64().unwrap();
    assert!((1e-3..1e-2).contains(&duration), "{duration}");
    let severity = &answer["severity"];
    let dv = severity["head_velocity_change"].as_f64().unwrap();
    assert!((1.0..10.0).contains(&dv), "{dv}");
    let hic = severity["rigid_head_acceleration"]["hic15"]["value"]
        .as_f64()
        .unwrap();
    assert!((100.0..2000.0).contains(&hic), "{hic}");
    assert!(severity.get("antipode_arrival").is_none());
    assert_eq!(severity["head_mass"], 4.5);
    let restitution = answer["separation"]["restitution"].as_f64().unwrap();
    assert!(0.0 < restitution && restitution < 1.0, "{restitution}");
    assert_eq!(answer["derived"]["reduced_mass"], 4.5 * 5.0 / 9.5);
    assert_eq!(codes(&answer), Vec::<&str>::new());

    // The shells answer says it is the shock stage's; unit slips are flagged.
    let mut shells: Value = serde_json::from_str(&case_body(0)).unwrap();
    let answer: Value = app
        .post_impact(shells.to_string())
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(codes(&answer), ["shock_stage_only"]);
    assert!(answer.get("separation").is_none());
    shells["impactor"]["velocity"] = json!(40.0);
    shells["head"]["youngs_modulus"] = json!(6.5);
    let response = app.post_impact(shells.to_string()).await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    let warnings = answer["warnings"].as_array().unwrap();
    let fields: Vec<&str> = warnings
        .iter()
        .filter_map(|w| w["field"].as_str())
        .collect();
    assert!(codes(&answer).contains(&"velocity_units"), "{warnings:?}");
    assert!(
        codes(&answer).contains(&"youngs_modulus_units"),
        "{warnings:?}"
    );
    assert_eq!(fields, ["impactor.velocity", "head.youngs_modulus"]);
}

#[tokio::test]
async fn sweeps_and_uncertainty_vary_the_masses() {
    let app = spawn_app().await;
    let sweep = json!({"base": rigid(), "parameter": "impactor.mass", "values": [2.0, 5.0, 10.0]});
    let answer: Value = app.post_sweep(&sweep).await.json().await.unwrap();
    let peaks: Vec<f64> = answer["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["result"]["peak_force"].as_f64().unwrap())
        .collect();
    assert!(peaks.windows(2).all(|w| w[0] < w[1]), "{peaks:?}");
    // The point at the base's own mass carries the base's severity figures.
    let base: Value = app
        .post_impact(rigid().to_string())
        .await
        .json()
        .await
        .unwrap();
    let criteria = &base["severity"]["rigid_head_acceleration"];
    assert_eq!(
        answer["points"][1]["result"]["hic15"],
        criteria["hic15"]["value"]
    );
    assert_eq!(
        answer["points"][1]["result"]["peak_acceleration"],
        criteria["peak_acceleration"]["value"]
    );
    // A shell field is no parameter of a rigid base.
    let sweep = json!({"base": rigid(), "parameter": "head.radius", "values": [0.08]});
    let answer: Value = app.post_sweep(&sweep).await.json().await.unwrap();
    assert!(answer["points"][0]["problem"].is_object(), "{answer}");

    let request = json!({"base": rigid(), "samples": 64, "seed": 3,
        "vary": {"head.mass": {"uniform": {"min": 3.5, "max": 5.5}}}});
    let response = app
        .post_json("/impact/uncertainty", request.to_string())
        .await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    assert_eq!(answer["solved"], 64);
    // A heavier head takes a larger impulse and a smaller velocity change.
    let impulse = answer["outputs"]["impulse"]["rank_correlation"]["head.mass"]
        .as_f64()
        .unwrap();
    assert!(impulse > 0.9, "{impulse}");
}

#[tokio::test]
async fn roots_and_the_root_locus_take_the_rigid_model() {
    let app = spawn_app().await;
    let answer: Value = app
        .post_impact(rigid().to_string())
        .await
        .json()
        .await
        .unwrap();
    let mut scenario = rigid();
    let roots: Value = app
        .post_json("/roots", scenario.to_string())
        .await
        .json()
        .await
        .unwrap();
    let poles: Vec<(f64, f64)> = roots["zeros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| (z["re"].as_f64().unwrap(), z["im"].as_f64().unwrap()))
        .collect();
    let impact: Vec<(f64, f64)> = answer["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap()))
        .collect();
    assert_eq!(poles, impact);
    // tau_eps -> 0 and -> infinity: the springs e0 and e_inf, +-i sqrt(E / m_r).
    let reduced: f64 = 4.5 * 5.0 / 9.5;
    for (limit, stiffness) in [
        ("tau_eps_to_zero", 400000.0),
        ("tau_eps_to_infinity", 800000.0),
    ] {
        let im = roots["limits"][limit][0]["im"].as_f64().unwrap().abs();
        let want = (stiffness / reduced).sqrt();
        assert!(
            (im - want).abs() <= 1e-12 * want,
            "{limit}: {im} against {want}"
        );
    }
    scenario["contact"]
        .as_object_mut()
        .unwrap()
        .remove("tau_eps");
    let locus = json!({"scenario": scenario, "tau_eps": {"min": 1e-5, "max": 1e-1, "points": 9}});
    let response = app.post_json("/root-locus", locus.to_string()).await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    assert_eq!(answer["steps"].as_array().unwrap().len(), 9);
}

#[tokio::test]
async fn the_model_and_the_masses_are_in_the_cache_key() {
    let app = spawn_app().await;
    let status = |r: &reqwest::Response| r.headers()["cache-status"].to_str().unwrap().to_owned();
    let first = app.post_impact(rigid().to_string()).await;
    assert!(status(&first).contains("miss"));
    let again = app.post_impact(rigid().to_string()).await;
    assert!(status(&again).contains("hit"));
    let mut heavier = rigid();
    heavier["head"]["mass"] = json!(4.6);
    let other = app.post_impact(heavier.to_string()).await;
    assert!(status(&other).contains("miss"));
}

#[tokio::test]
async fn a_batch_mixes_the_models_item_by_item() {
    let app = spawn_app().await;
    let shells: Value = serde_json::from_str(&case_body(0)).unwrap();
    let mut mixed = rigid();
    mixed["head"]["radius"] = json!(0.08);
    let body = json!([shells, rigid(), mixed]).to_string();
    let response = app.post_batch(body, None).await;
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    let items = answer.as_array().unwrap();
    assert_eq!(codes(&items[0]["result"]), ["shock_stage_only"]);
    assert!(items[1]["result"]["separation"].is_object());
    assert_eq!(error_fields(&items[2]["problem"]), ["head.radius"]);
    // The same rigid answer as POST /impact, byte for byte once parsed.
    let single: Value = app
        .post_impact(rigid().to_string())
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(items[1]["result"], single);
}
