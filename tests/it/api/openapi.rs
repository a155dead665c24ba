//! The OpenAPI document: committed copy, served copy, and agreement with the parser.

use crate::common::validator;
use crate::common::{cases, spawn_app, OPENAPI_FILE};
use head_impact::api::openapi::document_json;
use head_impact::contract::Request;
use head_impact::contract::{ImpactRequest, Limits, RequestError};
use serde_json::{json, Value};

/// Fails when `openapi/openapi.json` is not the generated document. Regenerate with
/// `cargo run -- openapi > openapi/openapi.json` or `UPDATE_OPENAPI=1 cargo test --test it openapi`.
#[test]
fn committed_document_is_up_to_date() {
    let generated = document_json(&Limits::default());
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(OPENAPI_FILE, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(OPENAPI_FILE).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.json differs from the generated document; regenerate it with \
         `cargo run -- openapi > openapi/openapi.json`"
    );
}

fn document() -> Value {
    serde_json::from_str(&document_json(&Limits::default())).unwrap()
}

#[tokio::test]
async fn served_document_is_the_committed_one() {
    let app = spawn_app().await;
    let response = app.get("/openapi.json").await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    assert_eq!(
        response.text().await.unwrap(),
        document_json(&Limits::default())
    );
    assert_eq!(document()["openapi"].as_str().unwrap(), "3.1.0");
}

#[tokio::test]
async fn the_request_example_is_the_first_reference_case_and_works() {
    let doc = document();
    let example = &doc["components"]["schemas"]["ImpactRequest"]["example"];
    assert_eq!(example, &cases()[0]["request"]);
    let app = spawn_app().await;
    assert_eq!(app.post_impact(example.to_string()).await.status(), 200);
}

/// Finds one object of a request.
type Locate = Box<dyn Fn(&mut Value) -> &mut Value>;

/// The properties of the documented objects are exactly the fields the parser knows, each
/// with a unit, a range and an example.
#[test]
fn request_schemas_agree_with_the_parser() {
    let doc = document();
    let schemas = &doc["components"]["schemas"];
    let base = cases()[0]["request"].clone();
    let objects: [(&str, &str, Locate); 4] = [
        ("ImpactRequest", "", Box::new(|r| r)),
        ("ShellParameters", "head.", Box::new(|r| &mut r["head"])),
        (
            "ContactParameters",
            "contact.",
            Box::new(|r| &mut r["contact"]),
        ),
        (
            "OutputGrid",
            "output.",
            Box::new(|r| {
                r["output"] = json!({});
                &mut r["output"]
            }),
        ),
    ];
    for (schema, prefix, at) in objects {
        let mut documented: Vec<String> = schemas[schema]["properties"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        documented.sort();
        assert_eq!(schemas[schema]["additionalProperties"], false, "{schema}");
        // The parser names the fields it knows when it meets an unknown one.
        let mut request = base.clone();
        at(&mut request)["zz_unknown"] = json!(1);
        let Err(RequestError::Invalid(errors)) =
            ImpactRequest::from_json_slice(request.to_string().as_bytes(), validator())
        else {
            panic!("{schema}: an unknown field must be rejected");
        };
        let error = errors
            .iter()
            .find(|e| e.field == format!("{prefix}zz_unknown"))
            .unwrap_or_else(|| panic!("{schema}: {errors:?}"));
        let known = error.message.rsplit_once(": ").unwrap().1;
        let mut parsed: Vec<String> = known.split(", ").map(str::to_owned).collect();
        parsed.sort();
        assert_eq!(documented, parsed, "{schema}");

        if schema == "ImpactRequest" {
            continue;
        }
        for (name, property) in schemas[schema]["properties"].as_object().unwrap() {
            let description = property["description"].as_str().unwrap_or_default();
            assert!(
                description.contains("Range"),
                "{schema}.{name}: {description}"
            );
            assert!(
                description.contains('('),
                "{schema}.{name} needs a unit: {description}"
            );
            assert!(
                !property["example"].is_null(),
                "{schema}.{name} needs an example"
            );
        }
    }
    // Every documented reference request deserializes into the documented types.
    for case in cases() {
        let _: ImpactRequest = serde_json::from_value(case["request"].clone()).unwrap();
    }
}

#[test]
fn every_error_answer_of_impact_is_documented_as_a_problem() {
    let doc = document();
    let responses = &doc["paths"]["/impact"]["post"]["responses"];
    for status in ["400", "405", "408", "413", "415", "422", "500", "503"] {
        let content = &responses[status]["content"]["application/problem+json"];
        assert_eq!(
            content["schema"]["$ref"], "#/components/schemas/Problem",
            "{status}"
        );
    }
    assert!(responses["200"]["headers"]["Cache-Status"].is_object());
    let problem = &doc["components"]["schemas"]["Problem"];
    for member in ["type", "title", "status", "detail", "errors"] {
        assert!(problem["properties"][member].is_object(), "{member}");
    }
}

#[tokio::test]
async fn docs_serve_the_interactive_page_offline() {
    let app = spawn_app().await;
    let page = app.get("/docs").await; // redirects to /docs/
    assert_eq!(page.status(), 200);
    assert!(page.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/html"));
    assert!(page.text().await.unwrap().contains("swagger-ui"));
    let init = app
        .get("/docs/swagger-initializer.js")
        .await
        .text()
        .await
        .unwrap();
    assert!(init.contains("\"/openapi.json\""), "{init}");
    let bundle = app.get("/docs/swagger-ui-bundle.js").await;
    assert_eq!(bundle.status(), 200);
    assert!(bundle.bytes().await.unwrap().len() > 100_000);
}

#[test]
fn batch_and_sweep_are_documented_with_every_error_and_the_stream() {
    let doc = document();
    for path in ["/impact/batch", "/impact/sweep"] {
        let responses = &doc["paths"][path]["post"]["responses"];
        for status in ["400", "405", "408", "413", "415", "422", "500", "503"] {
            let content = &responses[status]["content"]["application/problem+json"];
            assert_eq!(
                content["schema"]["$ref"], "#/components/schemas/Problem",
                "{path} {status}"
            );
        }
        assert!(
            responses["200"]["headers"]["Cache-Status"].is_object(),
            "{path}"
        );
    }
    let batch = &doc["paths"]["/impact/batch"]["post"]["responses"]["200"]["content"];
    let stream = &doc["paths"]["/impact/batch/ndjson"]["post"]["responses"]["200"]["content"];
    assert_eq!(
        stream["application/x-ndjson"]["schema"]["$ref"],
        "#/components/schemas/BatchItem"
    );
    // JSON is the only media type of the JSON operation's 200 (one type for generated clients).
    assert_eq!(batch.as_object().unwrap().len(), 1);
    assert_eq!(
        batch["application/json"]["schema"]["items"]["$ref"],
        "#/components/schemas/BatchItem"
    );
    // Every property of the sweep request has a unit or "no unit", a range and an example.
    let schemas = &doc["components"]["schemas"];
    for schema in ["SweepValues", "SweepOverRange", "SweepRange"] {
        for (name, property) in schemas[schema]["properties"].as_object().unwrap() {
            // `scale` refers to the named enum RangeScale, whose values are its documentation.
            if name == "base" || name == "range" || name == "scale" {
                continue;
            }
            let description = property["description"].as_str().unwrap_or_default();
            assert!(
                description.contains("Range"),
                "{schema}.{name}: {description}"
            );
            assert!(description.contains('('), "{schema}.{name}: {description}");
            assert!(!property["example"].is_null(), "{schema}.{name}");
        }
    }
}

/// The documented sweep example is a valid sweep whose last value fails its point.
#[tokio::test]
async fn the_sweep_example_works() {
    let doc = document();
    let example = doc["components"]["schemas"]["SweepRequest"]["example"].clone();
    let app = spawn_app().await;
    let response = app
        .client
        .post(format!("{}/impact/sweep", app.address))
        .header("content-type", "application/json")
        .body(example.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), 200);
    let answer: Value = response.json().await.unwrap();
    let points = answer["points"].as_array().unwrap();
    assert!(points[..3].iter().all(|p| p.get("result").is_some()));
    assert_eq!(points[3]["problem"]["errors"][0]["field"], "contact.gamma");
}

/// Issue 12: the served document states the bounds the configuration sets, and the server
/// enforces exactly those.
#[tokio::test]
async fn configured_limits_appear_in_the_served_document() {
    let app = crate::common::spawn_app_with(|s| {
        s.limits.max_samples = 100;
        s.limits.max_times = 7;
        s.limits.max_sweep_points = 5;
    })
    .await;
    let doc: Value = app.get("/openapi.json").await.json().await.unwrap();
    let schemas = &doc["components"]["schemas"];
    assert_eq!(
        schemas["OutputGrid"]["properties"]["samples"]["maximum"],
        100
    );
    assert_eq!(schemas["OutputTimes"]["properties"]["times"]["maxItems"], 7);
    assert_eq!(schemas["SweepRange"]["properties"]["points"]["maximum"], 5);
    assert_eq!(
        schemas["AccelerationPulse"]["properties"]["time"]["maxItems"],
        100
    );
    let body = crate::common::edited_case(|r| r["output"] = json!({"samples": 101}));
    let problem = crate::common::assert_problem(app.post_impact(body).await, 422).await;
    assert_eq!(crate::common::error_fields(&problem), ["output.samples"]);
    let body = crate::common::edited_case(|r| r["output"] = json!({"samples": 100}));
    assert_eq!(app.post_impact(body).await.status(), 200);
}
