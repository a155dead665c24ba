//! The README against the running service: the figures of its curl example, its units table and
//! its endpoint table. Each test reads README.md when it runs, so an edit to the README is
//! checked without a rebuild.

use crate::common::spawn_app;
use serde_json::{Map, Value};
use std::collections::{BTreeMap, BTreeSet};

const README_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");

fn readme() -> String {
    std::fs::read_to_string(README_FILE).unwrap_or_else(|e| panic!("{README_FILE}: {e}"))
}

/// The fenced code blocks of a Markdown text, in order: (info string, contents).
fn fenced_blocks(text: &str) -> Vec<(String, String)> {
    let mut blocks = Vec::new();
    let mut open: Option<(String, String)> = None;
    for line in text.lines() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => open = Some((info.trim().to_owned(), String::new())),
            (Some(_), Some(rest)) if rest.trim().is_empty() => {
                blocks.push(open.take().expect("an open block"));
            }
            (Some((_, body)), _) => {
                body.push_str(line);
                body.push('\n');
            }
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "README.md: a code block is never closed");
    blocks
}

/// The text of the `## {title}` section, up to the next `## ` heading.
fn section<'a>(text: &'a str, title: &str) -> &'a str {
    let heading = format!("## {title}\n");
    let start = text
        .find(&heading)
        .map(|i| i + heading.len())
        .unwrap_or_else(|| panic!("README.md has no `{}` heading", heading.trim()));
    let end = text[start..]
        .find("\n## ")
        .map_or(text.len(), |i| start + i);
    &text[start..end]
}

/// The contents of the inline code spans of `text` (`` `radius` ``, `` `risk[]` ``).
fn code_spans(text: &str) -> Vec<&str> {
    text.split('`').skip(1).step_by(2).collect()
}

/// The GET document of the server under test.
async fn served_document(app: &crate::common::TestApp) -> Value {
    let response = app.get("/openapi.json").await;
    assert_eq!(response.status(), 200);
    response.json().await.expect("the document is JSON")
}

/// `json` without the blanks between its tokens (those inside strings kept).
fn without_blanks(json: &str) -> String {
    let (mut out, mut in_string, mut escaped) = (String::new(), false, false);
    for c in json.chars() {
        if in_string {
            in_string = escaped || c != '"';
            escaped = !escaped && c == '\\';
        } else if c == '"' {
            in_string = true;
        } else if c.is_whitespace() {
            continue;
        }
        out.push(c);
    }
    out
}

/// Every number of `want`, with its JSON path, must be the same f64 in `got` at that path;
/// every other scalar must be equal. Returns how many numbers were compared.
fn compare_numbers(got: &Value, want: &Value, path: &str, mismatches: &mut Vec<String>) -> usize {
    match want {
        Value::Object(members) => members
            .iter()
            .map(|(key, w)| match got.get(key) {
                Some(g) => compare_numbers(g, w, &format!("{path}.{key}"), mismatches),
                None => {
                    mismatches.push(format!("{path}.{key}: not in the server's answer"));
                    0
                }
            })
            .sum(),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .map(|(i, w)| match got.get(i) {
                Some(g) => compare_numbers(g, w, &format!("{path}[{i}]"), mismatches),
                None => {
                    mismatches.push(format!("{path}[{i}]: not in the server's answer"));
                    0
                }
            })
            .sum(),
        Value::Number(w) => {
            let w = w.as_f64().expect("a JSON number is an f64");
            if got.as_f64() != Some(w) {
                mismatches.push(format!("{path}: README {w:e}, server {got}"));
            }
            1
        }
        other => {
            if got != other {
                mismatches.push(format!("{path}: README {other}, server {got}"));
            }
            0
        }
    }
}

/// README's curl examples (the shells' and the rigid model's), sent to the server: every number
/// of the JSON excerpt after each is the server's, to the last bit, and written as the server
/// writes it.
#[tokio::test]
async fn the_curl_examples_answer_the_figures_readme_shows() {
    let readme = readme();
    let blocks = fenced_blocks(&readme);
    let examples: Vec<usize> = (0..blocks.len())
        .filter(|&at| {
            let (info, body) = &blocks[at];
            info == "sh"
                && body.contains("curl")
                && body.contains("/impact")
                && !body.contains("/impact/study")
        })
        .collect();
    assert!(
        examples.len() >= 2,
        "README.md: a ```sh block with `curl` and `/impact` for each model"
    );
    let app = spawn_app().await;
    for at in examples {
        check_curl_example(&app, &blocks, at).await;
    }
}

async fn check_curl_example(app: &crate::common::TestApp, blocks: &[(String, String)], at: usize) {
    let command = &blocks[at].1;
    let start = command.find("-d '").expect("the curl command has -d '...'") + "-d '".len();
    let length = command[start..]
        .find('\'')
        .expect("the body after -d ' is closed by '");
    let body = &command[start..start + length];
    // The path of the URL: after `http://host:port`, up to a blank or a quote.
    let url = command
        .find("http://")
        .map(|i| &command[i + "http://".len()..])
        .expect("the curl command has an http:// URL");
    let path: String = url[url.find('/').expect("the URL has a path")..]
        .chars()
        .take_while(|c| !c.is_whitespace() && *c != '\'' && *c != '"')
        .collect();
    assert!(
        path.starts_with("/impact"),
        "the curl example posts to {path}"
    );

    let (info, excerpt) = blocks
        .get(at + 1)
        .expect("README.md: a block after the curl example");
    assert_eq!(
        info, "json",
        "README.md: the block after the curl example is its ```json excerpt"
    );
    let written = without_blanks(excerpt);
    let excerpt: Value = serde_json::from_str(excerpt)
        .unwrap_or_else(|e| panic!("README.md: the excerpt is not JSON ({e}):\n{excerpt}"));

    let response = app.post_json(&path, body).await;
    assert_eq!(
        response.status(),
        200,
        "POST {path} of README's body {body}"
    );
    let answer: Value = response.json().await.unwrap();
    let mut mismatches = Vec::new();
    let compared = compare_numbers(&answer, &excerpt, "", &mut mismatches);
    assert!(
        mismatches.is_empty(),
        "README.md's excerpt differs from the answer of POST {path}:\n{}",
        mismatches.join("\n")
    );
    assert!(compared > 0, "README.md: the excerpt holds no number");
    // Two texts of one f64 (`...695` and `...694`) parse alike: the excerpt must also be written
    // as serde_json writes it (the shortest text that reads back exactly), as the server does.
    assert_eq!(
        written,
        excerpt.to_string(),
        "README.md: the excerpt's numbers are not written as the server writes them"
    );
}

/// The schemas of a document by name, with the properties of each (an `allOf`'s own parts
/// included).
fn properties_by_schema(document: &Value) -> Vec<(String, Map<String, Value>)> {
    let schemas = document["components"]["schemas"]
        .as_object()
        .expect("components.schemas");
    schemas
        .iter()
        .map(|(name, schema)| {
            let mut properties = schema["properties"]
                .as_object()
                .cloned()
                .unwrap_or_default();
            for part in schema["allOf"].as_array().into_iter().flatten() {
                if let Some(own) = part["properties"].as_object() {
                    properties.extend(own.clone());
                }
            }
            (name.clone(), properties)
        })
        .collect()
}

/// Whether a property holds a number or integer, or an array of them, through `$ref`s and the
/// `oneOf` of an optional field.
fn is_numeric(schemas: &Value, property: &Value) -> bool {
    let mut schema = property;
    while let Some(reference) = schema["$ref"].as_str() {
        let name = reference.rsplit('/').next().unwrap();
        schema = &schemas[name];
    }
    for either in ["oneOf", "anyOf"] {
        if let Some(alternatives) = schema[either].as_array() {
            return alternatives.iter().any(|a| is_numeric(schemas, a));
        }
    }
    let types: Vec<&str> = match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(list) => list.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    if types.contains(&"number") || types.contains(&"integer") {
        return true;
    }
    types.contains(&"array") && is_numeric(schemas, &schema["items"])
}

/// The names of the README's units table: every code span of the section, `[]` and `?` cut off
/// (`risk[]` names `risk`).
fn units_table_names(readme: &str) -> BTreeSet<String> {
    code_spans(section(readme, "Units"))
        .into_iter()
        .map(|span| span.trim_end_matches(['[', ']', '?']).to_owned())
        .collect()
}

/// Properties of the served document's schemas that `keep` selects and the units table does not
/// name, each with the schemas that have it.
async fn missing_from_the_units_table(keep: fn(&Value, &Value) -> bool) -> (usize, Vec<String>) {
    let app = spawn_app().await;
    let document = served_document(&app).await;
    let schemas = &document["components"]["schemas"];
    let named = units_table_names(&readme());
    let mut wanted: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (schema, properties) in properties_by_schema(&document) {
        for (name, property) in &properties {
            if keep(schemas, property) {
                wanted.entry(name.clone()).or_default().push(schema.clone());
            }
        }
    }
    let missing = wanted
        .iter()
        .filter(|(name, _)| !named.contains(*name))
        .map(|(name, owners)| format!("{name} ({})", owners.join(", ")))
        .collect();
    (wanted.len(), missing)
}

/// Every number (or array of numbers) of every schema the service publishes is named in the
/// README's units table.
#[tokio::test]
async fn the_units_table_names_every_numeric_field_of_the_document() {
    let (checked, missing) = missing_from_the_units_table(is_numeric).await;
    assert!(checked > 0, "the document has no numeric property");
    assert!(
        missing.is_empty(),
        "README.md's units table (## Units) does not name these numeric fields of the served \
         document:\n{}",
        missing.join("\n")
    );
}

/// The other fields (objects, strings, booleans) are named there too.
#[tokio::test]
async fn the_units_table_names_every_other_field_of_the_document() {
    let (checked, missing) = missing_from_the_units_table(|s, p| !is_numeric(s, p)).await;
    assert!(checked > 0, "the document has no other property");
    assert!(
        missing.is_empty(),
        "README.md's units table (## Units) does not name these fields of the served \
         document:\n{}",
        missing.join("\n")
    );
}

/// The endpoint table lists every operation of the served document, and every row it has is
/// served (`GET /docs`, outside the document, answers 200).
#[tokio::test]
async fn the_endpoint_table_lists_every_path_of_the_document() {
    let readme = readme();
    let rows: BTreeSet<String> = section(&readme, "Endpoints")
        .lines()
        .filter(|line| line.starts_with('|'))
        .filter_map(|line| line.split('|').nth(1))
        .flat_map(code_spans)
        .map(str::to_owned)
        .collect();
    let app = spawn_app().await;
    let document = served_document(&app).await;
    let paths = document["paths"].as_object().expect("paths");
    assert!(!paths.is_empty());
    let mut documented = BTreeSet::new();
    for (path, operations) in paths {
        for method in operations.as_object().expect("a path item").keys() {
            documented.insert(format!("{} {path}", method.to_uppercase()));
        }
    }
    let missing: Vec<&String> = documented.difference(&rows).collect();
    assert!(
        missing.is_empty(),
        "README.md's endpoint table (## Endpoints) lacks {missing:?}"
    );
    for row in rows.difference(&documented) {
        let path = row
            .strip_prefix("GET ")
            .unwrap_or_else(|| panic!("README.md lists {row}, which the document does not have"));
        assert_eq!(
            app.get(path).await.status(),
            200,
            "README.md lists {row}, which the document does not have and the server does not serve"
        );
    }
}

/// Issue 12: README is a user's guide, under 15 KiB; figures and details live in docs/.
#[test]
fn readme_stays_a_short_guide() {
    let size = readme().len();
    assert!(
        size <= 15 * 1024,
        "README.md is {size} bytes; move details to docs/"
    );
}

/// README's study example, run as a shell script against the server (its `head-impact` the
/// binary of this build): the command line and the route write the same table, and the excerpt
/// after it is the start of each of its lines.
#[tokio::test]
async fn the_study_example_runs_and_answers_what_readme_shows() {
    let readme = readme();
    let blocks = fenced_blocks(&readme);
    let at = blocks
        .iter()
        .position(|(info, body)| info == "sh" && body.contains("/impact/study"))
        .expect("README.md: a ```sh block of the study example");
    let app = spawn_app().await;
    let dir = std::env::temp_dir().join(format!("head-impact-readme-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = blocks[at]
        .1
        .replace("http://localhost:8080", &app.address)
        .replace(
            "head-impact study",
            &format!("{} study", crate::common::BIN),
        );
    let cwd = dir.clone();
    let out = tokio::task::spawn_blocking(move || {
        std::process::Command::new("bash")
            .args(["-euo", "pipefail", "-c", &script])
            .current_dir(cwd)
            .output()
            .unwrap()
    })
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let results = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        results,
        "curl's table is the CLI's"
    );
    let (info, excerpt) = &blocks[at + 1];
    assert_eq!(
        info, "text",
        "README.md: the block after the study example is its excerpt"
    );
    let lines: Vec<&str> = results.lines().collect();
    assert_eq!(
        excerpt.lines().count(),
        lines.len(),
        "one excerpt line per table line"
    );
    for (shown, line) in excerpt.lines().zip(&lines) {
        let shown = shown.strip_suffix("...").unwrap_or(shown);
        assert!(
            line.starts_with(shown),
            "README shows {shown}, the table has {line}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
