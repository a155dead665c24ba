//! `head-impact fit FILE|- [--csv FILE]`: one POST /fit body, answered as the service answers
//! it, with the exit codes of `solve`.

use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;

use head_impact::config::Settings;

/// Reads `file` (or stdin for `-`).
fn read(file: &Path) -> Result<Vec<u8>, ExitCode> {
    let body = if file == Path::new("-") {
        let mut buf = Vec::new();
        std::io::stdin().read_to_end(&mut buf).map(|_| buf)
    } else {
        std::fs::read(file)
    };
    body.map_err(|e| {
        eprintln!("head-impact: cannot read {}: {e}", file.display());
        ExitCode::FAILURE
    })
}

/// Fits the request of `file`; `csv`, if given, replaces its `measured` by `{"csv": ...}`
/// with that file's text. Prints the answer (exit 0), or the problem on stderr (exit 2).
pub fn run(settings: &Settings, file: &Path, csv: Option<&Path>) -> ExitCode {
    let mut body = match read(file) {
        Ok(b) => b,
        Err(code) => return code,
    };
    if let Some(csv) = csv {
        let text = match read(csv) {
            Ok(t) => String::from_utf8_lossy(&t).into_owned(),
            Err(code) => return code,
        };
        // The JSON as given (a malformed body is reported as `solve` reports it).
        if let Ok(serde_json::Value::Object(mut request)) =
            serde_json::from_slice::<serde_json::Value>(&body)
        {
            request.insert("measured".to_owned(), serde_json::json!({ "csv": text }));
            body = serde_json::to_vec(&request).unwrap_or(body);
        }
    }
    let contract = head_impact::contract::Contract::new(settings.request_limits());
    match head_impact::service::fit::fit_body(&body, &contract) {
        Ok(answer) => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(&answer).and_then(|()| out.flush());
            ExitCode::SUCCESS
        }
        Err(problem) => {
            let mut err = std::io::stderr().lock();
            let _ = err.write_all(&problem.to_json()).and_then(|()| err.flush());
            ExitCode::from(2)
        }
    }
}
