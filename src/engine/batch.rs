//! A batch of `/impact` requests sent whole (a JSON array): parsed and validated item by item,
//! solved through [`super::jobs`], answered as one JSON array in the request's order or as
//! lines in order of completion.

use super::core::Engine;
use super::jobs::{solve_in_order, solve_jobs, ItemReport};
use super::offload::parse_off_the_workers;
use super::streamed::ANSWERS_QUEUED;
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
/// arrives on the receiver as soon as it is known. Dropping the receiver stops the chunks not
/// yet started.
pub fn lines(engine: &Engine, jobs: Jobs) -> mpsc::Receiver<Vec<u8>> {
    let (sink, mut reports) = mpsc::unbounded_channel();
    let (lines_in, lines) = mpsc::channel(ANSWERS_QUEUED);
    let solver = engine.clone();
    tokio::spawn(async move { solve_jobs(&solver, jobs, sink).await });
    tokio::spawn(async move {
        while let Some(report) = reports.recv().await {
            if lines_in.send(report.to_line()).await.is_err() {
                return;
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
