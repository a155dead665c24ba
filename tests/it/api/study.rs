//! Issue 32 §3: parameter studies as CSV tables, `POST /impact/study` and `head-impact study`.
//! Each solved row carries exactly the figures `POST /impact` answers for its scenario (read
//! here through JSON pointers written out by hand, not through the product's column table),
//! every row is answered in the order it came, a bad row is answered in its `problem` column
//! without stopping the table, and the command line writes the bytes the route answers.

use crate::common::{assert_problem, error_fields, run, spawn_app, TestApp};
use serde_json::{json, Value};
use std::collections::HashMap;

/// The README's rigid example: a padded 5 kg impactor at 5 m/s on a 4.5 kg head.
fn rigid_base() -> Value {
    json!({
        "model": "rigid",
        "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 200000.0, "e_inf": 400000.0, "gamma": 0.6, "tau_eps": 0.001}
    })
}

/// Where each figure column is in an /impact answer.
fn pointer_of(column: &str) -> Option<&'static str> {
    Some(match column {
        "peak_force" => "/peak_force",
        "time_of_peak" => "/time_of_peak",
        "contact_duration" => "/contact_duration",
        "impulse" => "/impulse",
        "head_velocity_change" => "/severity/head_velocity_change",
        "peak_acceleration" => "/severity/rigid_head_acceleration/peak_acceleration/value",
        "hic15" => "/severity/rigid_head_acceleration/hic15/value",
        "hic36" => "/severity/rigid_head_acceleration/hic36/value",
        "gsi" => "/severity/rigid_head_acceleration/gsi",
        "clip_3ms" => "/severity/rigid_head_acceleration/clip_3ms/continuous",
        "peak_contact_pressure" => "/severity/peak_contact_pressure",
        "restitution" => "/separation/restitution",
        _ => return None,
    })
}

/// The probability of AIS `level`+ by the curve whose name starts with `curve` in an answer.
fn risk_of(answer: &Value, column: &str) -> Option<f64> {
    let rest = column.strip_prefix("risk_ais")?;
    let (level, curve) = rest.split_once('_')?;
    let name = match curve {
        "prasad_mertz" => "Prasad-Mertz",
        "nhtsa_lognormal" => "NHTSA lognormal",
        _ => panic!("unknown risk column {column}"),
    };
    let curves = answer["severity"]["rigid_head_acceleration"]["risk"]
        .as_array()
        .unwrap();
    let curve = curves
        .iter()
        .find(|c| c["name"].as_str().unwrap().starts_with(name))
        .unwrap();
    curve["probabilities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["level"] == format!("AIS{level}+").as_str())
        .map(|p| p["probability"].as_f64().unwrap())
}

/// A table of results: its header and its rows as maps.
fn parse(csv_text: &[u8]) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let mut reader = csv::ReaderBuilder::new().from_reader(csv_text);
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    let rows = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            assert_eq!(r.len(), header.len(), "every row has the header's width");
            header
                .iter()
                .cloned()
                .zip(r.iter().map(str::to_owned))
                .collect()
        })
        .collect();
    (header, rows)
}

async fn post_study(app: &TestApp, base: Option<&Value>, table: &str) -> reqwest::Response {
    let mut url = reqwest::Url::parse(&format!("{}/impact/study", app.address)).unwrap();
    if let Some(base) = base {
        url.query_pairs_mut().append_pair("base", &base.to_string());
    }
    app.client
        .post(url)
        .header("content-type", "text/csv")
        .body(table.to_owned())
        .send()
        .await
        .expect("POST /impact/study")
}

/// The /impact answer of `base` with `cells` set at their paths, as a summary.
async fn impact_of(app: &TestApp, base: &Value, cells: &[(&str, f64)]) -> Value {
    let mut request = base.clone();
    for (path, value) in cells {
        let (part, key) = path.split_once('.').unwrap();
        request[part][key] = json!(value);
    }
    request["history"] = json!(false);
    let response = app.post_impact(request.to_string()).await;
    assert_eq!(response.status(), 200);
    response.json().await.unwrap()
}

const TABLE: &str = "impactor.velocity,contact.gamma,impactor.mass\n\
    5,0.6,5\n\
    3,0.3,2\n\
    4,1.5,5\n\
    fast,0.6,5\n\
    ,0.9,\n\
    6,0.6\n\
    -1,0.6,5\n";

#[tokio::test]
async fn each_row_is_answered_with_its_impact_figures_in_order() {
    let app = spawn_app().await;
    let base = rigid_base();
    let response = post_study(&app, Some(&base), TABLE).await;
    assert_eq!(response.status(), 200);
    assert_eq!(
        response.headers()["content-type"],
        "text/csv; charset=utf-8; header=present"
    );
    let body = response.bytes().await.unwrap();
    let (header, rows) = parse(&body);
    assert_eq!(
        header[..3],
        ["impactor.velocity", "contact.gamma", "impactor.mass"]
    );
    assert_eq!(header[header.len() - 2..], ["warnings", "problem"]);
    assert_eq!(rows.len(), 7, "one answer row per input row");
    // The input cells come back as given, in order.
    let velocities: Vec<&str> = rows
        .iter()
        .map(|r| r["impactor.velocity"].as_str())
        .collect();
    assert_eq!(velocities, ["5", "3", "4", "fast", "", "6", "-1"]);

    // Solved rows: every figure column is the /impact answer's, exactly.
    let solved = [
        (
            0,
            vec![
                ("impactor.velocity", 5.0),
                ("contact.gamma", 0.6),
                ("impactor.mass", 5.0),
            ],
        ),
        (
            1,
            vec![
                ("impactor.velocity", 3.0),
                ("contact.gamma", 0.3),
                ("impactor.mass", 2.0),
            ],
        ),
        (4, vec![("contact.gamma", 0.9)]),
    ];
    let figures: Vec<&String> = header[3..header.len() - 2].iter().collect();
    assert!(
        figures.len() >= 20,
        "the figures and the AIS risks: {figures:?}"
    );
    for (index, cells) in solved {
        let row = &rows[index];
        assert_eq!(row["problem"], "", "row {index}");
        let answer = impact_of(&app, &base, &cells).await;
        for column in &figures {
            let expected = match pointer_of(column) {
                Some(pointer) => answer.pointer(pointer).and_then(Value::as_f64),
                None => risk_of(&answer, column),
            };
            let cell = &row[column.as_str()];
            match expected {
                Some(x) => assert_eq!(
                    cell.parse::<f64>().unwrap_or(f64::NAN),
                    x,
                    "row {index}, column {column}: {cell:?}"
                ),
                None => assert_eq!(cell, "", "row {index}, column {column}"),
            }
        }
        let codes: Vec<&str> = answer["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w["code"].as_str().unwrap())
            .collect();
        assert_eq!(row["warnings"], codes.join(" "), "row {index}");
    }
    // The rigid example lasts milliseconds and its HIC15 is a crash-test figure.
    assert!(rows[0]["contact_duration"].parse::<f64>().unwrap() > 1e-3);

    // Bad rows: the problem names the field, the figures are empty, the table goes on.
    let problem_of = |i: usize| rows[i]["problem"].clone();
    assert!(
        problem_of(2).contains("contact.gamma: "),
        "{}",
        problem_of(2)
    );
    assert!(
        problem_of(3).contains("impactor.velocity: must be a finite number (m/s), got \"fast\""),
        "{}",
        problem_of(3)
    );
    assert!(
        problem_of(5).contains("row: has 2 cells; the header has 3 columns"),
        "{}",
        problem_of(5)
    );
    assert!(
        problem_of(6).contains("impactor.velocity: "),
        "{}",
        problem_of(6)
    );
    for i in [2, 3, 5, 6] {
        assert_eq!(rows[i]["peak_force"], "", "row {i}");
        assert_eq!(rows[i]["hic15"], "", "row {i}");
    }
}

/// The table and a long one (10,500 rows, over two of the command line's blocks of 4096 rows,
/// its bad rows among them) through the route and through `head-impact study`, from a file and
/// from standard input: the same bytes.
#[tokio::test]
async fn the_command_line_writes_the_bytes_the_route_answers() {
    let app = spawn_app().await;
    let base = rigid_base();
    let mut long = String::from("impactor.velocity,contact.gamma,impactor.mass\n");
    for k in 0..1500 {
        let first = format!("{},0.6,5\n", 5.0 + k as f64 * 1e-4);
        long.push_str(&first);
        long.extend(TABLE.lines().skip(2).map(|line| format!("{line}\n")));
    }
    assert_eq!(long.lines().count(), 1 + 1500 * 7);
    let dir = std::env::temp_dir().join(format!("head-impact-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (table, base_file, results) = (
        dir.join("doe.csv"),
        dir.join("base.json"),
        dir.join("results.csv"),
    );
    std::fs::write(&base_file, base.to_string()).unwrap();
    for text in [TABLE, long.as_str()] {
        let over_http = post_study(&app, Some(&base), text)
            .await
            .bytes()
            .await
            .unwrap();
        std::fs::write(&table, text).unwrap();
        let out = run(
            &[
                "study",
                table.to_str().unwrap(),
                "--base",
                base_file.to_str().unwrap(),
                "-o",
                results.to_str().unwrap(),
            ],
            b"",
            &[],
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "no bar when stderr is not a terminal"
        );
        assert_eq!(std::fs::read(&results).unwrap(), over_http.to_vec());
        // Standard input to standard output.
        let out = run(
            &["study", "-", "--base", base_file.to_str().unwrap()],
            text.as_bytes(),
            &[],
        );
        assert_eq!(out.status.code(), Some(0));
        assert_eq!(out.stdout, over_http.to_vec());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn a_table_with_a_column_that_is_not_a_field_is_refused_whole() {
    let app = spawn_app().await;
    let table = "impactor.velocity,contact.gama,run\n5,0.6,1\n";
    let problem = assert_problem(post_study(&app, Some(&rigid_base()), table).await, 422).await;
    assert_eq!(
        error_fields(&problem),
        ["header.contact.gama", "header.run"]
    );
    let message = problem["errors"][0]["message"].as_str().unwrap();
    assert!(
        message.contains("contact.gamma"),
        "the known columns are listed: {message}"
    );
    let repeated = "contact.gamma,contact.gamma\n0.5,0.6\n";
    let problem = assert_problem(post_study(&app, Some(&rigid_base()), repeated).await, 422).await;
    assert_eq!(error_fields(&problem), ["header.contact.gamma"]);
    let problem = assert_problem(post_study(&app, Some(&rigid_base()), "").await, 422).await;
    assert_eq!(error_fields(&problem), ["header"]);
    // The command line says the same, with exit status 2.
    let out = run(&["study", "-"], table.as_bytes(), &[]);
    assert_eq!(out.status.code(), Some(2));
    let problem: Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(
        error_fields(&problem),
        ["header.contact.gama", "header.run"]
    );
}

#[tokio::test]
async fn a_base_that_asks_for_what_a_table_cannot_hold_is_refused() {
    let app = spawn_app().await;
    let mut base = rigid_base();
    base["sensitivities"] = json!(true);
    base["output"] = json!({"samples": 10});
    let problem = assert_problem(post_study(&app, Some(&base), TABLE).await, 422).await;
    assert_eq!(
        error_fields(&problem),
        ["base.output", "base.sensitivities"]
    );
    let problem = assert_problem(post_study(&app, Some(&json!([1, 2])), TABLE).await, 422).await;
    assert_eq!(error_fields(&problem), ["base"]);
    let url = format!("{}/impact/study?bse=%7B%7D", app.address);
    let response = app
        .client
        .post(url)
        .header("content-type", "text/csv")
        .body(TABLE)
        .send()
        .await
        .unwrap();
    let problem = assert_problem(response, 422).await;
    assert_eq!(error_fields(&problem), ["query.bse"]);
    let url = format!("{}/impact/study?base=%7Bnot%20json", app.address);
    let response = app
        .client
        .post(url)
        .header("content-type", "text/csv")
        .body(TABLE)
        .send()
        .await
        .unwrap();
    let problem = assert_problem(response, 422).await;
    assert_eq!(error_fields(&problem), ["query.base"]);
}

#[tokio::test]
async fn a_long_table_sent_in_small_pieces_keeps_its_order_and_its_figures() {
    // 3,000 rows of distinct velocities: the rigid law is linear, so the peak force over the
    // closing speed is the same on every row, and the rows come back in the order sent.
    let app = spawn_app().await;
    let rows = 3000;
    let mut table = String::from("impactor.velocity\n");
    for i in 0..rows {
        table.push_str(&format!("{}\n", 0.5 + i as f64 * 1e-3));
    }
    let pieces: Vec<Result<Vec<u8>, std::io::Error>> =
        table.as_bytes().chunks(7).map(|c| Ok(c.to_vec())).collect();
    let mut url = reqwest::Url::parse(&format!("{}/impact/study", app.address)).unwrap();
    url.query_pairs_mut()
        .append_pair("base", &rigid_base().to_string());
    let response = app
        .client
        .post(url)
        .header("content-type", "text/csv")
        .body(reqwest::Body::wrap_stream(futures_util::stream::iter(
            pieces,
        )))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), 200);
    let (_, answered) = parse(&response.bytes().await.unwrap());
    assert_eq!(answered.len(), rows);
    let first = answered[0]["peak_force"].parse::<f64>().unwrap() / 0.5;
    for (i, row) in answered.iter().enumerate() {
        let v = 0.5 + i as f64 * 1e-3;
        assert_eq!(row["impactor.velocity"], v.to_string(), "row {i} in order");
        assert_eq!(row["problem"], "", "row {i}");
        let ratio = row["peak_force"].parse::<f64>().unwrap() / v;
        assert!(
            (ratio / first - 1.0).abs() < 1e-9,
            "row {i}: {ratio} vs {first}"
        );
    }
}

#[tokio::test]
async fn a_sweep_as_csv_is_the_study_of_its_values() {
    // POST /impact/sweep/csv (and Accept: text/csv on /impact/sweep) answers the same lines as
    // a study whose one column is the swept field, bad values included.
    let app = spawn_app().await;
    let sweep =
        json!({"base": rigid_base(), "parameter": "contact.gamma", "values": [0.3, 0.6, 1.5]});
    let by_route = app.post_json("/impact/sweep/csv", sweep.to_string()).await;
    assert_eq!(by_route.status(), 200);
    assert_eq!(
        by_route.headers()["content-type"],
        "text/csv; charset=utf-8; header=present"
    );
    let by_route = by_route.text().await.unwrap();
    let by_accept = app
        .post_accepting("/impact/sweep", &sweep.to_string(), "text/csv")
        .await
        .text()
        .await
        .unwrap();
    assert_eq!(by_accept, by_route);
    let study = post_study(&app, Some(&rigid_base()), "contact.gamma\n0.3\n0.6\n1.5\n")
        .await
        .text()
        .await
        .unwrap();
    assert_eq!(by_route, study);
    let (_, rows) = parse(by_route.as_bytes());
    assert!(rows[2]["problem"].contains("contact.gamma: "));
}
