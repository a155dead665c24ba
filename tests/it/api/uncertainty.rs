//! POST /impact/uncertainty over HTTP: the statistics against an output that is linear in the
//! varied field, reproducible bytes per seed (and the cache), truncation and redraws counted,
//! errors naming the field, the SVG histograms, Sobol' indices and the CSV of the samples.

use crate::common::{assert_problem, cases, error_fields, spawn_app, spawn_app_with};
use serde_json::{json, Value};

fn base() -> Value {
    cases()[0]["request"].clone()
}

async fn post(app: &crate::common::TestApp, body: &Value) -> reqwest::Response {
    app.post_json("/impact/uncertainty", body.to_string()).await
}

async fn answer_of(app: &crate::common::TestApp, body: &Value) -> Value {
    let response = post(app, body).await;
    assert_eq!(response.status(), 200);
    response.json().await.unwrap()
}

/// The figure `name` of the /impact answer at impactor velocity `v`.
async fn figure_at(app: &crate::common::TestApp, v: f64, name: &str) -> f64 {
    let mut request = base();
    request["impactor"]["velocity"] = json!(v);
    let single: Value = app
        .post_impact(request.to_string())
        .await
        .json()
        .await
        .unwrap();
    single[name].as_f64().unwrap()
}

/// The contact law is linear (eq. 31) and the head starts at rest, so the whole force history
/// scales with the impactor's velocity: peak force and impulse are linear in it over any
/// spread. For v ~ N(3, 0.3) (truncation at v > 0 is 10 sd away) the sample mean must be
/// f(3) and the sd |f'| 0.3, f' from a central difference of two /impact answers, within 3
/// standard errors (sd / sqrt(n) for the mean, sd / sqrt(2 (n - 1)) for the sd; both upper
/// bounds for a Latin hypercube).
#[tokio::test]
async fn a_normal_field_with_a_linear_output_gives_the_analytic_mean_and_sd() {
    let app = spawn_app().await;
    let (mean_v, sd_v, n): (f64, f64, f64) = (3.0, 0.3, 400.0);
    let body = json!({"base": base(), "samples": n, "seed": 11,
                      "vary": {"impactor.velocity": {"normal": {"mean": mean_v, "sd": sd_v}}}});
    let answer = answer_of(&app, &body).await;
    assert_eq!(answer["solved"], 400);
    assert_eq!(answer["failed"], 0);
    assert_eq!(answer["truncated"]["impactor.velocity"], 0);
    for name in ["peak_force", "impulse"] {
        let stats = &answer["outputs"][name];
        assert_eq!(stats["count"], 400);
        let h = 0.01;
        let slope = (figure_at(&app, mean_v + h, name).await
            - figure_at(&app, mean_v - h, name).await)
            / (2.0 * h);
        let at_mean = figure_at(&app, mean_v, name).await;
        let (mean, sd) = (
            stats["mean"].as_f64().unwrap(),
            stats["sd"].as_f64().unwrap(),
        );
        let se = stats["standard_error"].as_f64().unwrap();
        assert!((se - sd / n.sqrt()).abs() <= 1e-12 * se, "{name}: {se}");
        assert!(
            (mean - at_mean).abs() <= 3.0 * se,
            "{name}: mean {mean} vs {at_mean} (se {se})"
        );
        let want_sd = slope.abs() * sd_v;
        let se_sd = want_sd / (2.0 * (n - 1.0)).sqrt();
        assert!(
            (sd - want_sd).abs() <= 3.0 * se_sd,
            "{name}: sd {sd} vs {want_sd} (se {se_sd})"
        );
        // The output rises with the field, so their ranks agree.
        let rho = stats["rank_correlation"]["impactor.velocity"]
            .as_f64()
            .unwrap();
        assert!(rho > 0.999, "{name}: {rho}");
        let p: Vec<f64> = stats["percentiles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(p.len(), 5);
        assert!(p.windows(2).all(|w| w[0] <= w[1]), "{name}: {p:?}");
        // The 95th percentile of a normal is mean + 1.645 sd. The sorted samples of a Latin
        // hypercube lie one per stratum, so the sample percentile is within one stratum's
        // width of it: 1 / (n phi(1.645)) sd, phi(1.645) = 0.1031.
        let p95 = at_mean + 1.644_853_626_951_472_7 * want_sd;
        let stratum = want_sd / (n * 0.103_136);
        assert!((p[4] - p95).abs() <= stratum, "{name}: {} vs {p95}", p[4]);
    }
    // The contact duration does not depend on the velocity: its rank correlation is noise.
    let duration = &answer["outputs"]["contact_duration"];
    assert_eq!(duration["count"], 400);
}

#[tokio::test]
async fn the_same_seed_gives_the_same_bytes_and_hits_the_cache() {
    let app = spawn_app().await;
    let mut body = json!({"base": base(), "samples": 60, "seed": 7, "vary": {
        "contact.gamma": {"normal": {"mean": 0.6, "sd": 0.05}},
        "contact.tau_eps": {"lognormal": {"median": 1e-6, "gsd": 1.5}},
        "impactor.velocity": {"uniform": {"min": 3, "max": 5}}}});
    let first = post(&app, &body).await;
    assert_eq!(first.headers()["cache-status"], "head-impact; fwd=miss");
    let first = first.bytes().await.unwrap();
    let again = post(&app, &body).await;
    assert_eq!(
        again.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(again.bytes().await.unwrap(), first);
    body["seed"] = json!(8);
    let other = post(&app, &body).await.bytes().await.unwrap();
    assert_ne!(other, first);
    let parsed: Value = serde_json::from_slice(&first).unwrap();
    assert_eq!(parsed["seed"], 7);
    assert_eq!(parsed["samples"], 60);
    // Every risk curve's probabilities are summarised, with the varied fields in order.
    let risk = parsed["outputs"]["risk"].as_array().unwrap();
    assert!(!risk.is_empty());
    for entry in risk {
        let keys: Vec<&String> = entry["probability"]["rank_correlation"]
            .as_object()
            .unwrap()
            .keys()
            .collect();
        assert_eq!(
            keys,
            ["contact.gamma", "contact.tau_eps", "impactor.velocity"]
        );
        assert!(entry["level"].as_str().unwrap().starts_with("AIS"));
    }
    // The peak force is driven by the velocity, not by the fractional order.
    let rho = &parsed["outputs"]["peak_force"]["rank_correlation"];
    assert!(rho["impactor.velocity"].as_f64().unwrap() > 0.9, "{rho}");
}

#[tokio::test]
async fn draws_outside_the_range_are_truncated_and_cross_field_faults_redrawn() {
    let app = spawn_app().await;
    // P(gamma > 1) = 1 - Phi(0.4) = 0.3446: about 138 of 400 strata lie beyond the range.
    let body = json!({"base": base(), "samples": 400,
                      "vary": {"contact.gamma": {"normal": {"mean": 0.98, "sd": 0.05}}}});
    let answer = answer_of(&app, &body).await;
    let truncated = answer["truncated"]["contact.gamma"].as_u64().unwrap();
    assert!((137..=139).contains(&truncated), "{truncated}");
    // Every drawn gamma was valid: no sample failed.
    assert_eq!(
        (answer["solved"].clone(), answer["failed"].clone()),
        (json!(400), json!(0))
    );
    assert_eq!(answer["redrawn"], 0);
    // e0 uniform on [5.0e9, 6.0e9] with e_inf = 5.69e9: 31 % of the draws break e0 <= e_inf
    // and are drawn again.
    let body = json!({"base": base(), "samples": 100,
                      "vary": {"contact.e0": {"uniform": {"min": 5.0e9, "max": 6.0e9}}}});
    let answer = answer_of(&app, &body).await;
    let redrawn = answer["redrawn"].as_u64().unwrap();
    assert!((30..=32).contains(&redrawn), "{redrawn}");
    assert_eq!(answer["failed"], 0);
    assert_eq!(answer["truncated"]["contact.e0"], 0);
}

#[tokio::test]
async fn invalid_requests_name_the_field() {
    let app = spawn_app_with(|s| s.limits.max_uncertainty_samples = 50).await;
    let gamma = |distribution: Value| json!({"contact.gamma": distribution});
    let cases = [
        (
            json!({"base": base(), "samples": 10,
                   "vary": gamma(json!({"normal": {"mean": 0.6, "sd": -0.1}}))}),
            vec!["vary.contact.gamma.normal.sd"],
        ),
        (
            json!({"base": base(), "samples": 10, "vary": {}}),
            vec!["vary"],
        ),
        (
            json!({"base": base(), "samples": 10,
                   "vary": {"contact.colour": {"normal": {"mean": 0.6, "sd": 0.1}}}}),
            vec!["vary.contact.colour"],
        ),
        (
            json!({"base": base(), "samples": 51,
                   "vary": gamma(json!({"uniform": {"min": 0.5, "max": 0.7}}))}),
            vec!["samples"],
        ),
        (
            json!({"base": base(), "samples": 10, "seed": 1.5,
                   "vary": gamma(json!({"lognormal": {"median": 0.5, "gsd": 0.9}}))}),
            vec!["seed", "vary.contact.gamma.lognormal.gsd"],
        ),
        (
            json!({"base": base(), "samples": 10,
                   "vary": gamma(json!({"normal": {"mean": 5.0, "sd": 0.01}}))}),
            vec!["vary.contact.gamma"],
        ),
        (
            // Sobol' indices of one field need 2 blocks of 3 evaluations.
            json!({"base": base(), "samples": 5, "indices": "sobol",
                   "vary": gamma(json!({"uniform": {"min": 0.5, "max": 0.7}}))}),
            vec!["samples"],
        ),
        (
            json!({"base": base(), "samples": 10, "indices": "sobel",
                   "vary": gamma(json!({"uniform": {"min": 0.5, "max": 0.7}}))}),
            vec!["indices"],
        ),
        (
            {
                let mut bad = base();
                bad["head"]["thickness"] = json!(0.09);
                json!({"base": bad, "samples": 10,
                       "vary": gamma(json!({"normal": {"mean": 0.6, "sd": 0.05}}))})
            },
            vec!["base.head.thickness"],
        ),
    ];
    for (body, want) in cases {
        let problem = assert_problem(post(&app, &body).await, 422).await;
        let mut got = error_fields(&problem);
        got.sort_unstable();
        let mut want = want;
        want.sort_unstable();
        assert_eq!(got, want, "{body}: {problem}");
    }
}

#[tokio::test]
async fn the_svg_answer_holds_both_histograms() {
    let app = spawn_app().await;
    let body = json!({"base": base(), "samples": 50,
                      "vary": {"impactor.velocity": {"uniform": {"min": 3, "max": 5}}}});
    for response in [
        app.post_json("/impact/uncertainty/svg", body.to_string())
            .await,
        app.post_accepting("/impact/uncertainty", &body.to_string(), "image/svg+xml")
            .await,
    ] {
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["content-type"], "image/svg+xml");
        let text = response.text().await.unwrap();
        assert!(text.starts_with("<svg"), "{}", &text[..40]);
        assert!(text.trim_end().ends_with("</svg>"));
        assert!(text.contains("peak force (50 samples)"), "peak force title");
        assert!(text.contains("HIC15 (50 samples)"), "HIC15 title");
        assert!(text.matches("<rect").count() >= 10, "bars");
        assert!(
            !text.contains("indices of HIC15"),
            "no Sobol' indices asked for"
        );
    }
    // With Sobol' indices a third panel: the first-order and total index of the one field.
    let mut sobol = body.clone();
    sobol["indices"] = json!("sobol");
    sobol["samples"] = json!(60);
    let app = &app;
    let svg_of = |body: Value| async move {
        let response = app
            .post_json("/impact/uncertainty/svg", body.to_string())
            .await;
        response.text().await.unwrap()
    };
    let (plain, text) = (svg_of(body).await, svg_of(sobol).await);
    assert!(!plain.contains("indices of HIC15"));
    // The third panel is drawn last, its caption first: its bars follow the caption.
    let panel = &text[text.find("indices of HIC15").expect("the indices' caption")..];
    assert!(panel.contains("impactor.velocity"), "the field's label");
    assert_eq!(
        panel.matches("<rect").count(),
        2,
        "a first-order and a total bar"
    );
}

/// `indices: "sobol"`: the budget of 203 evaluations holds 50 blocks of 4 (two varied fields);
/// every output gains the indices of both fields in the order of `vary`, over every block,
/// each estimate inside its interval; the velocity, which the peak force is proportional to,
/// drives it more than gamma. The CSV answer is the 200 samples in the order drawn, the same
/// bytes by `Accept: text/csv` or by `/csv`.
#[tokio::test]
async fn sobol_indices_come_from_a_saltelli_design_whose_samples_the_csv_lists() {
    let app = spawn_app().await;
    let body = json!({"base": base(), "samples": 203, "seed": 3, "indices": "sobol",
                      "vary": {"impactor.velocity": {"uniform": {"min": 2.0, "max": 4.0}},
                               "contact.gamma": {"normal": {"mean": 0.6, "sd": 0.05}}}});
    let answer = answer_of(&app, &body).await;
    assert_eq!(
        (answer["samples"].as_u64(), answer["solved"].as_u64()),
        (Some(200), Some(200))
    );
    let outputs = answer["outputs"].as_object().unwrap();
    let mut each: Vec<&Value> = ["peak_force", "time_of_peak", "impulse", "hic15"]
        .iter()
        .map(|name| &outputs[*name])
        .collect();
    each.extend(
        outputs["risk"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| &r["probability"]),
    );
    for output in each {
        // The other statistics are over the rows A and B.
        assert_eq!(output["count"], 100, "{output}");
        let sobol = &output["sobol"];
        assert_eq!(sobol["blocks"], 50, "{output}");
        let fields: Vec<&String> = sobol["indices"].as_object().unwrap().keys().collect();
        assert_eq!(fields, ["impactor.velocity", "contact.gamma"]);
        for index in sobol["indices"].as_object().unwrap().values() {
            for key in ["first_order", "total"] {
                let (Some(x), Some([lo, hi])) = (
                    index[key]["value"].as_f64(),
                    index[key]["interval_95"]
                        .as_array()
                        .map(|v| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]),
                ) else {
                    // A risk that is 0 at every sample has no variance to share out.
                    assert!(index[key].is_null(), "{index}");
                    continue;
                };
                assert!(lo < x && x < hi, "{key}: {index}");
            }
        }
    }
    let peak = &outputs["peak_force"]["sobol"]["indices"];
    assert!(
        peak["impactor.velocity"]["first_order"]["value"].as_f64()
            > peak["contact.gamma"]["total"]["value"].as_f64(),
        "{peak}"
    );
    let csv = app
        .post_json("/impact/uncertainty/csv", body.to_string())
        .await;
    assert_eq!(csv.status(), 200);
    assert!(csv.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/csv"));
    let table = csv.text().await.unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 201);
    assert!(
        lines[0].starts_with("impactor.velocity,contact.gamma,peak_force,"),
        "{}",
        lines[0]
    );
    let negotiated = app
        .post_accepting("/impact/uncertainty", &body.to_string(), "text/csv")
        .await;
    assert_eq!(negotiated.text().await.unwrap(), table);
    // Row 1 of a block is A with B's velocity: A's gamma, B's (row 3) velocity.
    let cells = |line: &str| -> Vec<String> { line.split(',').map(str::to_owned).collect() };
    let (a, ab, b) = (cells(lines[1]), cells(lines[2]), cells(lines[4]));
    assert_eq!((&ab[0], &ab[1]), (&b[0], &a[1]));
    // Without `indices` there are none.
    let mut plain = body.clone();
    plain.as_object_mut().unwrap().remove("indices");
    let plain = answer_of(&app, &plain).await;
    assert_eq!(plain["samples"], 203);
    assert!(plain["outputs"]["peak_force"].get("sobol").is_none());
}
