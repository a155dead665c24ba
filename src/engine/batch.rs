//! A batch of `/impact` requests sent whole (a JSON array): parsed and validated item by item,
//! solved through [`super::jobs`], answered as one JSON array in the request's order or as
//! lines in order of completion.

use super::budget::HeldAnswer;
use super::cache::Tier;
use super::core::Engine;
use super::jobs::{all_hits, solve_in_order, solve_jobs, ItemReport};
use super::offload::parse_off_the_workers;
use super::streamed::{AnswerLine, StreamBounds, ANSWERS_QUEUED, STREAM_WINDOW_BYTES};
use crate::contract::Problem;
use crate::domain::ImpactCase;
use bytes::Bytes;
use tokio::sync::mpsc;

/// Each item of a batch: its validated case, or the problem it answers.
pub type Jobs = Vec<Result<ImpactCase, Problem>>;

/// The items of the JSON array `body`, parsed off the async workers when it is large.
///
/// # Errors
/// The problem of the whole body (not an array, too many items).
pub async fn items(engine: &Engine, body: Bytes) -> Result<Jobs, Problem> {
    let parser = engine.clone();
    parse_off_the_workers(body, move |b| {
        crate::service::batch::batch_items(b, parser.contract())
    })
    .await
}

/// Solves `jobs` on a task of its own; each item's answer line (`BatchItem` JSON and `\n`)
/// arrives on the receiver as soon as it is known, holding its bytes in a window of
/// [`STREAM_WINDOW_BYTES`] (solving waits while the window is full). Dropping the receiver,
/// or `bounds` passing while a line waits for the client, stops the chunks not yet started.
pub fn lines(engine: &Engine, jobs: Jobs, bounds: &StreamBounds) -> mpsc::Receiver<AnswerLine> {
    let (sink, mut reports) = mpsc::unbounded_channel();
    let (lines_in, lines) = mpsc::channel(ANSWERS_QUEUED);
    let solver = engine.clone();
    let window = engine.answer_memory().window(STREAM_WINDOW_BYTES);
    tokio::spawn(async move { solve_jobs(&solver, jobs, sink, Some(window)).await });
    let watch = bounds.start();
    tokio::spawn(async move {
        while let Some(report) = reports.recv().await {
            match watch.wait(lines_in.send(AnswerLine::of(report))).await {
                Ok(Ok(())) => {}
                Ok(Err(_)) => return,
                Err(why) => {
                    tracing::info!(cut = ?why, "batch answer stream ended");
                    return;
                }
            }
        }
    });
    lines
}

/// The JSON array of the reports, in order.
pub fn json_array(reports: &[ItemReport]) -> Vec<u8> {
    let length: usize = reports.iter().map(|r| r.json_len_hint() + 1).sum();
    let mut out = Vec::with_capacity(length + 2);
    out.push(b'[');
    for (i, report) in reports.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        report.write_json(&mut out);
    }
    out.push(b']');
    out
}

/// The JSON array answer of `jobs` in item order, and the cache tier of its items
/// ([`all_hits`]). The answer is weighed before anything is solved: it may take at most
/// `limits.max_answer_bytes`, and it reserves twice its bound (the items' answers and the
/// array made of them) in the answer memory budget, waiting for room, until it is sent.
///
/// # Errors
/// 422 naming the `request body` when the answer would be larger than
/// `limits.max_answer_bytes`.
pub async fn whole(engine: &Engine, jobs: Jobs) -> Result<(HeldAnswer, Tier), Problem> {
    let bytes = engine
        .contract()
        .limits
        .whole_answer(
            jobs.iter().filter_map(|job| job.as_ref().ok()),
            &["request body"],
        )
        .map_err(Problem::invalid)?;
    let held = engine
        .answer_memory()
        .reserve(bytes.saturating_mul(2))
        .await;
    let reports = solve_in_order(engine, jobs).await;
    let tier = all_hits(&reports);
    let body = json_array(&reports).into();
    Ok((HeldAnswer { body, held }, tier))
}

/// The whole batch computation behind `POST /impact/batch` with this engine's cache and
/// permits: the JSON answer of `body`. The benchmark `benches/batch.rs` measures it.
///
/// # Errors
/// The problem of the whole body.
pub async fn solve_batch(engine: &Engine, body: &[u8]) -> Result<Vec<u8>, Problem> {
    let jobs = crate::service::batch::batch_items(body, engine.contract())?;
    let reports = solve_in_order(engine, jobs).await;
    Ok(json_array(&reports))
}
