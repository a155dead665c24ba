//! `POST /impact/study`: a parameter study as a CSV table, streamed in and out
//! ([`crate::engine::study`]; the columns are [`crate::contract::study`]'s).
//!
//! The answer's head is sent once the table's header has been read and accepted, so a table
//! with an unknown column is a 422 naming it; after that every row is answered in the table,
//! a bad row in its `problem` column. The body is read and answered as it arrives, within
//! `server.stream_timeout_ms` and `server.stream_idle_timeout_ms`, rows the client has not
//! read yet spooled as a streamed batch's lines are.

use super::documented::PostErrors;
use super::negotiate::CSV_CONTENT_TYPE;
use super::state::{AppState, InFlight};
use crate::contract::study::{figure_columns, input_columns, StudyBase, TRAILING_COLUMNS};
use crate::contract::{Problem, RequestError};
use crate::domain::FieldError;
use crate::engine::spool;
use crate::engine::streamed::{self, Progress, StreamBounds};
use crate::engine::study;
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;
use std::convert::Infallible;
use tokio::sync::mpsc;

/// Solves a parameter study given as a CSV table.
///
/// Each row of the table is one /impact scenario: the `base` request with the row's cells set
/// at the field paths its header names (an empty cell keeps the base's value), validated and
/// solved as `POST /impact` would with `"history": false`, through the same cache. The answer
/// is the table of the rows' input cells followed by their figures, in the order of the rows;
/// the columns are listed below.
#[utoipa::path(
    post,
    path = "/impact/study",
    tag = "impact",
    operation_id = "impact_study",
    params(
        ("base" = Option<String>, Query, description = "The base request the rows are set into, as JSON (URL-encoded): a POST /impact body, possibly partial, without `output`, `history` or `sensitivities` (a study answers figures only). Absent: the columns give every field.",
            example = r#"{"model":"rigid","head":{"mass":4.5,"velocity":0},"impactor":{"mass":5,"velocity":5},"contact":{"radius":0.03,"e0":200000,"e_inf":400000,"gamma":0.6,"tau_eps":0.001}}"#),
    ),
    request_body(
        content = String,
        content_type = "text/csv",
        description = "A CSV table (RFC 4180; `,` separated, `\"` quoted): the first row names the columns, each a field path of an /impact request (`impactor.velocity`, `contact.gamma`, `head.mass`, ..., `model`, `head_mass`; units those of the field); each further row is one scenario. Lines starting with `#` are comments; blank lines are skipped; a row may take at most server.body_limit_bytes. Any number of rows, read as they arrive."
    ),
    responses(
        (status = 200, description = "The table of results (`text/csv; charset=utf-8; header=present`), one row per input row in its order: the row's input cells as given, then the figure columns, then `warnings` (the answer's warning codes, separated by spaces) and `problem` (empty when the row was solved; otherwise the problem's title, then `field: message` of each violated rule, separated by `; `, the figures left empty). A figure the /impact answer has as `null` is an empty cell. A study cut short (timeout, idle client) ends with a row whose `problem` says from which row on nothing was answered.",
            body = String, content_type = "text/csv",
            headers(
                ("x-request-id" = String, description = "The request's id (the client's, or a new UUID).")
            )),
        (status = 422, description = "The table's header is missing, names a column that is not a field of an /impact request (`header.<name>`, the message listing the columns allowed) or repeats one; the query's `base` is not JSON (`query.base`), not a JSON object or asks for output, a history or sensitivities (`base`, `base.output`, ...); or the query has another parameter than `base` (`query.<name>`) (`invalid-request`).",
            body = Problem, content_type = "application/problem+json"),
        PostErrors,
    )
)]
pub async fn study(State(state): State<AppState>, request: Request) -> Response {
    let base = match base_of(request.uri().query()) {
        Ok(base) => base,
        Err(problem) => return problem.into_response(),
    };
    let request_permit = request
        .extensions()
        .get::<InFlight>()
        .and_then(InFlight::take);
    let engine = state.engine().clone();
    let bounds = StreamBounds {
        timeout: Some(state.stream_timeout()),
        idle: Some(engine.streams().idle_timeout),
        progress: Progress::new(),
    };
    let watch = bounds.start();
    let chunks = request.into_body().into_data_stream();
    let opened = match study::open(chunks, base, engine.line_limit(), &watch).await {
        Ok(opened) => opened,
        Err(problem) => return problem.into_response(),
    };
    let (answers, lines) = mpsc::channel(streamed::ANSWERS_QUEUED);
    let frames = spool::frames(
        lines,
        engine.streams(),
        engine.streams().spool_max_bytes,
        bounds.progress.clone(),
    );
    let run = opened.run(engine, watch, answers);
    tokio::spawn(async move {
        // The study counts against server.max_in_flight until its last row, not its head only.
        let _in_flight = request_permit;
        run.await
    });
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static(CSV_CONTENT_TYPE),
        )],
        Body::from_stream(frames.map(Ok::<_, Infallible>)),
    )
        .into_response()
}

/// The base of the query string: its `base` parameter (absent: an empty base).
///
/// # Errors
/// 422 naming `query.base` when it is not JSON, `base...` when it is not an acceptable base,
/// `query.<name>` for another parameter.
fn base_of(query: Option<&str>) -> Result<StudyBase, Problem> {
    let mut base = None;
    let mut errors = Vec::new();
    for (name, value) in form_urlencoded::parse(query.unwrap_or("").as_bytes()) {
        if name == "base" && base.is_none() {
            base = Some(value.into_owned());
        } else if name == "base" {
            errors.push(FieldError::new("query.base", "is given more than once"));
        } else {
            errors.push(FieldError::new(
                format!("query.{}", crate::contract::shown::text(&name)),
                "is not a parameter of POST /impact/study (its only parameter is base)",
            ));
        }
    }
    if !errors.is_empty() {
        return Err(Problem::invalid(errors));
    }
    let base = base.unwrap_or_default();
    // A query that is not JSON is a fault of the parameter, not of the body.
    if let Err(RequestError::Syntax(message)) =
        crate::contract::request::parse_json(base.as_bytes())
    {
        if !base.trim().is_empty() {
            return Err(Problem::invalid(vec![FieldError::new(
                "query.base",
                format!("must be the JSON of a base request, URL-encoded: {message}"),
            )]));
        }
    }
    StudyBase::from_json_slice(base.as_bytes())
}

/// The columns of a study's answer, for the OpenAPI document: `name (unit): meaning` a line.
pub fn columns_description() -> String {
    let mut text = String::from("\n\nInput columns (the unit of their cells): ");
    let inputs: Vec<String> = input_columns()
        .iter()
        .map(|c| format!("`{}` ({})", c.path, c.unit))
        .collect();
    text.push_str(&inputs.join(", "));
    text.push_str(".\n\nFigure columns, after the input columns:\n");
    for column in figure_columns() {
        text.push_str(&format!(
            "\n- `{}` ({}): {}",
            column.name, column.unit, column.meaning
        ));
    }
    text.push_str(&format!(
        "\n\nThen `{}` and `{}`.",
        TRAILING_COLUMNS[0], TRAILING_COLUMNS[1]
    ));
    text
}
