//! SVG plots and CSV by content negotiation (POST /impact, /impact/sweep, /root-locus), 406,
//! the cache on repeat plots, and the page at GET /.

use crate::common::{assert_problem, case_body, edited_case, spawn_app};
use head_impact::plot::CURVE_STROKE;
use quick_xml::events::Event;
use serde_json::{json, Value};

const RUNS: &str = "head_impact_solver_runs_total";
const SVG: &str = "image/svg+xml";

/// What a test reads in an SVG document, which must be well-formed XML.
#[derive(Debug, Default)]
struct Svg {
    /// The `points` of every polyline drawn with the curve stroke width.
    curves: Vec<String>,
    /// Every text element's text, trimmed.
    texts: Vec<String>,
    /// The root element's name and its width and height attributes.
    root: Option<(String, String, String)>,
}

fn parse_svg(text: &str) -> Svg {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut svg = Svg::default();
    let mut in_text = false;
    let mut depth = 0usize;
    let attribute = |e: &quick_xml::events::BytesStart<'_>, name: &str| {
        e.attributes()
            .map(|a| a.expect("a well-formed attribute"))
            .find(|a| a.key.as_ref() == name.as_bytes())
            .map(|a| a.unescape_value().unwrap().into_owned())
    };
    let is_curve = |e: &quick_xml::events::BytesStart<'_>| {
        e.name().as_ref() == b"polyline"
            && attribute(e, "stroke-width") == Some(CURVE_STROKE.to_string())
    };
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Empty(e) if is_curve(&e) => svg.curves.push(attribute(&e, "points").unwrap()),
            Event::Start(e) => {
                if is_curve(&e) {
                    svg.curves.push(attribute(&e, "points").unwrap());
                }
                if depth == 0 {
                    let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                    let width = attribute(&e, "width").unwrap_or_default();
                    let height = attribute(&e, "height").unwrap_or_default();
                    svg.root = Some((name, width, height));
                }
                depth += 1;
                in_text = e.name().as_ref() == b"text";
            }
            Event::Text(t) if in_text => {
                svg.texts.push(t.unescape().unwrap().trim().to_owned());
            }
            Event::End(_) => {
                depth -= 1;
                in_text = false;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "every element is closed");
    svg
}

/// The number and unit at the start of `text` ("10.633 kN at ...") in the base unit.
fn quantity(text: &str) -> f64 {
    let mut words = text.split_whitespace();
    let number: f64 = words.next().unwrap().parse().unwrap();
    let factor = match words.next().unwrap() {
        "N" | "s" => 1.0,
        "kN" => 1e3,
        "MN" => 1e6,
        "ns" => 1e-9,
        "µs" => 1e-6,
        "ms" => 1e-3,
        other => panic!("unit {other}"),
    };
    number * factor
}

async fn svg_answer(response: reqwest::Response) -> Svg {
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], SVG);
    let vary: Vec<_> = response.headers().get_all("vary").iter().collect();
    assert!(
        vary.iter().any(|v| v.to_str().unwrap().contains("accept")),
        "{vary:?}"
    );
    parse_svg(&response.text().await.unwrap())
}

#[tokio::test]
async fn the_force_plot_has_one_curve_and_marks_the_peak_and_the_contact_end() {
    let app = spawn_app().await;
    let json: Value = app.post_impact(case_body(0)).await.json().await.unwrap();
    let svg = svg_answer(app.post_accepting("/impact", &case_body(0), SVG).await).await;
    assert_eq!(
        svg.root,
        Some(("svg".to_owned(), "800".to_owned(), "500".to_owned()))
    );
    assert_eq!(svg.curves.len(), 1, "one curve");
    // 256 samples, all drawn.
    assert_eq!(svg.curves[0].split_whitespace().count(), 256);
    let peak = svg
        .texts
        .iter()
        .find_map(|t| t.strip_prefix("peak "))
        .expect("a peak label");
    let (force, time) = peak.split_once(" at ").unwrap();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    // Five significant digits.
    assert!(
        rel(quantity(force), json["peak_force"].as_f64().unwrap()) < 5e-5,
        "{peak}"
    );
    assert!(
        rel(quantity(time), json["time_of_peak"].as_f64().unwrap()) < 5e-5,
        "{peak}"
    );
    assert!(force.ends_with(" kN") && time.ends_with(" µs"), "{peak}");
    let end = svg
        .texts
        .iter()
        .find_map(|t| t.strip_prefix("contact ends at "))
        .expect("a contact-end label");
    let duration = json["contact_duration"].as_f64().unwrap();
    assert!(rel(quantity(end), duration) < 5e-5, "{end}");
    assert!(
        svg.texts.iter().any(|t| t == "time (µs)"),
        "{:?}",
        svg.texts
    );
    assert!(svg.texts.iter().any(|t| t == "contact force (kN)"));
}

#[tokio::test]
async fn the_csv_rows_are_the_json_history_exactly() {
    let app = spawn_app().await;
    let body = edited_case(|r| r["output"] = json!({"samples": 1000, "t_end": 3e-6}));
    let json: Value = app.post_impact(body.clone()).await.json().await.unwrap();
    let response = app.post_accepting("/impact", &body, "text/csv").await;
    assert_eq!(response.status(), 200);
    assert_eq!(
        response.headers()["content-type"],
        "text/csv; charset=utf-8; header=present"
    );
    assert_eq!(
        response.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    let text = response.text().await.unwrap();
    assert!(text.ends_with("\r\n"));
    let mut lines = text.split("\r\n");
    assert_eq!(lines.next(), Some("time,force"));
    let rows: Vec<&str> = lines.filter(|l| !l.is_empty()).collect();
    let (times, forces) = (
        json["history"]["time"].as_array().unwrap(),
        json["history"]["force"].as_array().unwrap(),
    );
    assert_eq!(rows.len(), 1000);
    for ((row, t), f) in rows.iter().zip(times).zip(forces) {
        let (time, force) = row.split_once(',').unwrap();
        assert_eq!(time.parse::<f64>().unwrap(), t.as_f64().unwrap(), "{row}");
        assert_eq!(force.parse::<f64>().unwrap(), f.as_f64().unwrap(), "{row}");
    }
}

#[tokio::test]
async fn json_stays_the_default_byte_for_byte() {
    let app = spawn_app().await;
    let contract =
        head_impact::contract::Contract::new(crate::common::test_settings().request_limits());
    let expected =
        head_impact::service::impact::solve_body(case_body(1).as_bytes(), &contract).unwrap();
    for accept in [
        None,
        Some("*/*"),
        Some("application/json"),
        Some("application/*"),
        Some("text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"),
        Some("image/svg+xml;q=0.5, application/json"),
    ] {
        let response = match accept {
            Some(accept) => app.post_accepting("/impact", &case_body(1), accept).await,
            None => app.post_impact(case_body(1)).await,
        };
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["content-type"], "application/json");
        assert_eq!(response.bytes().await.unwrap(), expected, "{accept:?}");
    }
}

#[tokio::test]
async fn quality_values_choose_the_representation() {
    let app = spawn_app().await;
    for (accept, media) in [
        ("application/json;q=0.5, image/svg+xml", SVG),
        ("image/*", SVG),
        (
            "text/csv;q=0.9, image/svg+xml;q=0.8",
            "text/csv; charset=utf-8; header=present",
        ),
        ("application/json;q=0, */*", SVG),
    ] {
        let response = app.post_accepting("/impact", &case_body(0), accept).await;
        assert_eq!(response.status(), 200, "{accept}");
        assert_eq!(response.headers()["content-type"], media, "{accept}");
    }
}

#[tokio::test]
async fn an_accept_that_allows_nothing_offered_is_406_listing_the_offered_types() {
    let app = spawn_app().await;
    let locus = json!({"dimensionless": {"b_star": 0.9, "xi": 0.3, "gamma": 1.0},
        "zeta": {"min": 0.01, "max": 100, "points": 5}})
    .to_string();
    let sweep = json!({"base": serde_json::from_str::<Value>(&case_body(0)).unwrap(),
        "parameter": "contact.gamma", "values": [0.5]})
    .to_string();
    for (path, body, accept, offered) in [
        (
            "/impact",
            case_body(0),
            "text/html",
            "application/json, image/svg+xml, text/csv",
        ),
        (
            "/impact",
            case_body(0),
            "application/json;q=0, */*;q=0",
            "application/json, image/svg+xml, text/csv",
        ),
        (
            "/impact/sweep",
            sweep,
            "image/png",
            "application/json, image/svg+xml, text/csv",
        ),
        (
            "/root-locus",
            locus,
            "image/png",
            "application/json, image/svg+xml",
        ),
    ] {
        let response = app.post_accepting(path, &body, accept).await;
        assert!(response.headers()["vary"]
            .to_str()
            .unwrap()
            .contains("accept"));
        let problem = assert_problem(response, 406).await;
        assert_eq!(problem["type"], "urn:head-impact:problem:not-acceptable");
        assert!(
            problem["detail"].as_str().unwrap().contains(offered),
            "{problem}"
        );
    }
    assert_eq!(app.metric(RUNS).await, 0.0, "nothing was solved");
}

#[tokio::test]
async fn problems_stay_problem_json_whatever_accept_says() {
    let app = spawn_app().await;
    let invalid = edited_case(|r| r["contact"]["gamma"] = json!(1.5));
    for accept in [SVG, "text/csv"] {
        let response = app.post_accepting("/impact", &invalid, accept).await;
        let problem = assert_problem(response, 422).await;
        assert_eq!(problem["errors"][0]["field"], "contact.gamma");
    }
}

#[tokio::test]
async fn a_repeat_plot_is_a_cache_hit_and_does_not_solve_again() {
    let app = spawn_app().await;
    let first = app.post_accepting("/impact", &case_body(2), SVG).await;
    assert_eq!(first.headers()["cache-status"], "head-impact; fwd=miss");
    let first = first.bytes().await.unwrap();
    let second = app.post_accepting("/impact", &case_body(2), SVG).await;
    assert_eq!(
        second.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(second.bytes().await.unwrap(), first, "the same plot");
    let json = app.post_impact(case_body(2)).await;
    assert_eq!(
        json.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    let csv = app
        .post_accepting("/impact", &case_body(2), "text/csv")
        .await;
    assert_eq!(
        csv.headers()["cache-status"],
        "head-impact; hit; detail=memory"
    );
    assert_eq!(app.metric(RUNS).await, 1.0, "one solve for all four");
}

#[tokio::test]
async fn the_sweep_plot_has_a_curve_and_a_legend_entry_per_value() {
    let app = spawn_app().await;
    let body = json!({"base": serde_json::from_str::<Value>(&case_body(0)).unwrap(),
        "parameter": "contact.gamma", "values": [0.3, 0.6, 1.0, 1.5]})
    .to_string();
    let svg = svg_answer(app.post_accepting("/impact/sweep", &body, SVG).await).await;
    assert_eq!(svg.curves.len(), 3, "one curve per solved value");
    for legend in [
        "contact.gamma = 0.3",
        "contact.gamma = 0.6",
        "contact.gamma = 1",
        "contact.gamma = 1.5: no answer",
    ] {
        assert!(
            svg.texts.iter().any(|t| t == legend),
            "{legend} in {:?}",
            svg.texts
        );
    }
    // A unit with the value; the JSON answer still has no history unless asked.
    let velocity = json!({"base": serde_json::from_str::<Value>(&case_body(0)).unwrap(),
        "parameter": "impactor.velocity", "range": {"min": 1, "max": 3, "points": 3}})
    .to_string();
    let svg = svg_answer(app.post_accepting("/impact/sweep", &velocity, SVG).await).await;
    assert_eq!(svg.curves.len(), 3);
    assert!(
        svg.texts.iter().any(|t| t == "impactor.velocity = 2 m/s"),
        "{:?}",
        svg.texts
    );
    let json: Value = app
        .post_json("/impact/sweep", velocity)
        .await
        .json()
        .await
        .unwrap();
    assert!(json["points"][0]["result"].get("history").is_none());
}

#[tokio::test]
async fn the_locus_plot_has_a_line_per_branch_and_names_the_aperiodic_interval() {
    let app = spawn_app().await;
    let body = json!({"dimensionless": {"b_star": 0.894427190999916, "xi": 0.3, "gamma": 1.0},
        "zeta": {"min": 0.01, "max": 100, "points": 40}})
    .to_string();
    let json: Value = app
        .post_json("/root-locus", body.clone())
        .await
        .json()
        .await
        .unwrap();
    let svg = svg_answer(app.post_accepting("/root-locus", &body, SVG).await).await;
    let branches = json["branches"].as_array().unwrap();
    let drawn = branches
        .iter()
        .filter(|b| b.as_array().unwrap().len() > 1)
        .count();
    assert!(drawn >= 2);
    assert_eq!(svg.curves.len(), branches.len());
    let interval = &json["aperiodic_intervals"][0];
    let legend = format!(
        "aperiodic: zeta from {} to {}",
        head_impact::plot::format_significant(interval["from"].as_f64().unwrap(), 4),
        head_impact::plot::format_significant(interval["to"].as_f64().unwrap(), 4)
    );
    assert_eq!(legend, "aperiodic: zeta from 2.368 to 4.038");
    assert!(svg.texts.iter().any(|t| t == &legend), "{:?}", svg.texts);
    assert!(svg.texts.iter().any(|t| t == "Re p* (p / Omega_inf)"));
}

#[tokio::test]
async fn the_page_is_one_self_contained_document_with_a_field_for_every_parameter() {
    let app = spawn_app().await;
    let response = app.get("/").await;
    assert_eq!(response.status(), 200);
    assert_eq!(
        response.headers()["content-type"],
        "text/html; charset=utf-8"
    );
    let csp = response.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_owned();
    assert!(csp.contains("default-src 'none'") && csp.contains("connect-src 'self'"));
    let page = response.text().await.unwrap();
    // The form is built in the browser from the served document (the browser test checks
    // every input): here, that the page reads it and has a place for each body, and that the
    // document's example, which fills the form, is the first reference case.
    assert!(page.contains(r#"fetch("/openapi.json""#));
    for fields in ["head", "impactor", "*"] {
        assert!(
            page.contains(&format!(r#"data-fields="{fields}""#)),
            "fieldset {fields}"
        );
    }
    let document: Value = app.get("/openapi.json").await.json().await.unwrap();
    let example = &document["components"]["schemas"]["ImpactRequest"]["example"];
    let request: Value = serde_json::from_str(&case_body(0)).unwrap();
    for body in ["head", "impactor", "contact"] {
        for (field, value) in request[body].as_object().unwrap() {
            assert_eq!(
                example[body][field].as_f64(),
                value.as_f64(),
                "{body}.{field}"
            );
        }
    }
    assert!(page.contains(r#"href="/docs""#));
    assert!(!page.contains("http://") && !page.contains("https://"));
    // HEAD too; other methods are 405 problems.
    let head = app
        .client
        .head(format!("{}/", app.address))
        .send()
        .await
        .unwrap();
    assert_eq!(head.status(), 200);
    let post = app.post_json("/", "{}").await;
    assert_problem(post, 405).await;
}

#[tokio::test]
async fn a_long_history_is_drawn_reduced_and_a_contact_end_past_it_is_still_marked() {
    let app = spawn_app().await;
    let body = edited_case(|r| r["output"] = json!({"samples": 20000, "t_end": 1e-6}));
    let json: Value = app.post_impact(body.clone()).await.json().await.unwrap();
    let svg = svg_answer(app.post_accepting("/impact", &body, SVG).await).await;
    assert_eq!(svg.curves.len(), 1);
    let drawn = svg.curves[0].split_whitespace().count();
    assert!(
        (1000..=2002).contains(&drawn),
        "{drawn} points drawn of 20000"
    );
    // The history stops at 1 µs, before the contact ends (2.34 µs): the mark is still there.
    assert!(json["contact_duration"].as_f64().unwrap() > 1e-6);
    assert!(svg
        .texts
        .iter()
        .any(|t| t.starts_with("contact ends at 2.3414 µs")));
}
