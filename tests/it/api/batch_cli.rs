//! Issue 15 §3: `head-impact batch [FILE|-]`, the ndjson batch without a server. Its lines are
//! the lines `POST /impact/batch` streams, byte for byte; exit 0 when every line was answered
//! (problems included), 1 on an I/O error, 2 when FILE cannot be used; nothing on stderr when
//! it is not a terminal.

use crate::common::{case_body, run, spawn_app};
use serde_json::Value;

/// The answer lines by index (each index exactly once).
fn by_index(stdout: &[u8], count: usize) -> Vec<Value> {
    let mut slots: Vec<Option<Value>> = vec![None; count];
    for line in std::str::from_utf8(stdout).unwrap().lines() {
        let answer: Value = serde_json::from_str(line).expect("an answer line is JSON");
        let index = answer["index"].as_u64().unwrap() as usize;
        assert!(slots[index].is_none(), "index {index} answered twice");
        slots[index] = Some(answer);
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(i, slot)| slot.unwrap_or_else(|| panic!("index {i} never answered")))
        .collect()
}

fn requests() -> String {
    // Three requests, a blank line (no index), a line that is not JSON, an invalid request.
    format!(
        "{}\n{}\n\n{}\n{{not json\n{}\n",
        case_body(0),
        case_body(1),
        case_body(2),
        crate::common::edited_case(|r| r["contact"]["gamma"] = serde_json::json!(1.5)),
    )
}

#[tokio::test]
async fn batch_answers_every_line_as_the_server_streams_it() {
    let input = requests();
    let path =
        std::env::temp_dir().join(format!("head-impact-batch-{}.ndjson", std::process::id()));
    std::fs::write(&path, &input).unwrap();
    let from_file = run(&["batch", path.to_str().unwrap()], b"", &[]);
    let from_stdin = run(&["batch", "-"], input.as_bytes(), &[]);
    let by_default = run(&["batch"], input.as_bytes(), &[]);
    std::fs::remove_file(&path).unwrap();
    let app = spawn_app().await;
    let streamed = app
        .client
        .post(format!("{}/impact/batch", app.address))
        .header("content-type", "application/x-ndjson")
        .body(input)
        .send()
        .await
        .unwrap();
    assert_eq!(streamed.status(), 200);
    let server = by_index(&streamed.bytes().await.unwrap(), 5);
    for output in [&from_file, &from_stdin, &by_default] {
        assert!(output.status.success(), "{:?}", output.status);
        assert!(
            output.stderr.is_empty(),
            "stderr is not a terminal: nothing on it"
        );
        let lines = by_index(&output.stdout, 5);
        assert_eq!(
            lines, server,
            "the same lines as POST /impact/batch streams"
        );
    }
    let lines = by_index(&from_file.stdout, 5);
    for (index, line) in lines.iter().enumerate().take(3) {
        let direct = app
            .post_impact(case_body(index))
            .await
            .bytes()
            .await
            .unwrap();
        let result = serde_json::to_vec(&line["result"]).unwrap();
        assert_eq!(
            serde_json::from_slice::<Value>(&direct).unwrap(),
            serde_json::from_slice::<Value>(&result).unwrap(),
            "line {index} answers what POST /impact answers"
        );
    }
    assert_eq!(lines[3]["problem"]["status"], 400);
    assert_eq!(lines[4]["problem"]["status"], 422);
    assert_eq!(lines[4]["problem"]["errors"][0]["field"], "contact.gamma");
}

#[test]
fn batch_exit_statuses_say_what_went_wrong() {
    let missing = run(&["batch", "/no/such/file.ndjson"], b"", &[]);
    assert_eq!(
        missing.status.code(),
        Some(2),
        "a FILE that cannot be opened"
    );
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/no/such/file.ndjson"));
    // A directory opens but cannot be read: an I/O error.
    let unreadable = run(&["batch", "/"], b"", &[]);
    assert_eq!(unreadable.status.code(), Some(1), "{unreadable:?}");
    assert!(String::from_utf8_lossy(&unreadable.stderr).contains("cannot read"));
    let bad_flag = run(&["batch", "--no-such-flag"], b"", &[]);
    assert_eq!(bad_flag.status.code(), Some(2));
    let empty = run(&["batch"], b"", &[]);
    assert!(empty.status.success() && empty.stdout.is_empty());
}
