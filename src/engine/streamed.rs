//! A batch streamed in: `application/x-ndjson` lines read, solved and answered as they arrive,
//! in memory bounded whatever the number of lines.
//!
//! The lines are taken in groups: as many as have arrived, up to [`GROUP_LINES`]. Each group is
//! validated on the blocking pool and solved through [`super::jobs::solve_jobs`] (the cache,
//! every free solver permit), and its answers go to a bounded channel that the response body
//! drains. At most [`GROUPS_IN_FLIGHT`] groups are out at once, so a client that stops reading
//! the answers stops the reading of its body too (TCP back-pressure), instead of letting
//! answers pile up. `head-impact batch` runs the same pipeline on standard input.

use super::core::{deadline_after, within, Deadline, Engine};
use super::jobs::solve_jobs;
use crate::contract::many::BatchItemFailed;
use crate::contract::Problem;
use crate::service::ndjson::{line_items, stream_cut, Line, LineSplitter, StreamCut};
use bytes::Bytes;
use futures_util::{FutureExt, Stream, StreamExt};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, Notify, Semaphore};

/// Most lines of one group.
pub const GROUP_LINES: usize = 256;
/// Most groups being validated or solved at once.
pub const GROUPS_IN_FLIGHT: usize = 3;
/// How long the last line of a stream cut short may wait for the client to take it.
const LAST_LINE_GRACE: Duration = Duration::from_secs(5);
/// Answer lines waiting for the client.
pub const ANSWERS_QUEUED: usize = 256;

/// How a stream ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamEnd {
    /// Lines read (and answered, unless `cut`).
    pub lines: usize,
    /// Why the stream ended early, if it did; a last line saying so was sent.
    pub cut: Option<StreamCut>,
}

/// Reads request lines from `chunks` (each line at most `line_limit` bytes) and sends one
/// answer line (`BatchItem` JSON and `\n`) per request line to `answers`, in order of
/// completion. Stops reading at `timeout` after the start (`None`: at the end of the input)
/// or when `answers` is closed; a stream cut short ends with a line naming the first index
/// not answered.
pub async fn solve_stream<S, E>(
    engine: Engine,
    chunks: S,
    line_limit: usize,
    timeout: Option<Duration>,
    answers: mpsc::Sender<Vec<u8>>,
) -> StreamEnd
where
    S: Stream<Item = Result<Bytes, E>> + Unpin,
    E: std::fmt::Display,
{
    let deadline = deadline_after(timeout);
    let limit_ms = timeout.map_or(u64::MAX, |t| {
        u64::try_from(t.as_millis()).unwrap_or(u64::MAX)
    });
    let mut chunks = chunks;
    let mut out = Dispatcher {
        engine,
        groups: Arc::new(Semaphore::new(GROUPS_IN_FLIGHT)),
        group_done: Arc::new(Notify::new()),
        answers,
        answered: Arc::new(AtomicUsize::new(0)),
        first_index: 0,
        line_limit,
        deadline,
    };
    let mut splitter = LineSplitter::new(line_limit);
    let mut group: Vec<Line> = Vec::new();
    let mut cut = None;
    let mut ended = false;
    while !ended && !out.answers.is_closed() {
        // Wait for input only with nothing to solve; otherwise take what has already come.
        let next = if group.is_empty() {
            match within(deadline, chunks.next()).await {
                Some(next) => next,
                None => {
                    cut = Some(StreamCut::Timeout { limit_ms });
                    break;
                }
            }
        } else {
            // Lines are waiting. With the solver idle they go at once (a client that sends
            // a line and waits for its answer gets it); with groups out, more input is taken
            // until one of them is done, so groups stay large while the solver is busy.
            let busy = out.groups.available_permits() < GROUPS_IN_FLIGHT;
            let ready = match chunks.next().now_or_never() {
                Some(next) => Some(next),
                None if busy => tokio::select! {
                    next = within(deadline, chunks.next()) => next,
                    () = out.group_done.notified() => None,
                },
                None => None,
            };
            match ready {
                Some(next) => next,
                None => {
                    out.send(&mut group).await;
                    continue;
                }
            }
        };
        match next {
            Some(Ok(bytes)) => splitter.push(&bytes, &mut group),
            Some(Err(e)) => {
                cut = Some(StreamCut::Unreadable(e.to_string()));
                break;
            }
            None => ended = true,
        }
        if ended {
            std::mem::replace(&mut splitter, LineSplitter::new(line_limit)).finish(&mut group);
        }
        while group.len() >= GROUP_LINES || (ended && !group.is_empty()) {
            out.send(&mut group).await;
        }
    }
    // Every group out has answered once all the permits are back.
    let _all = out.groups.acquire_many(GROUPS_IN_FLIGHT as u32).await;
    let first_unread = out.first_index;
    let unanswered = out.answered.load(Ordering::Relaxed) < first_unread;
    if cut.is_none() && unanswered && !out.answers.is_closed() {
        cut = Some(StreamCut::Timeout { limit_ms });
    }
    if let Some(why) = &cut {
        let last = BatchItemFailed {
            index: first_unread,
            problem: stream_cut(first_unread, why.clone()),
        };
        let mut line = serde_json::to_vec(&last).unwrap_or_default();
        line.push(b'\n');
        let _ = tokio::time::timeout(LAST_LINE_GRACE, out.answers.send(line)).await;
    }
    StreamEnd {
        lines: first_unread,
        cut,
    }
}

/// Sends groups of lines off to be solved, and their answers to the client.
struct Dispatcher {
    engine: Engine,
    /// One permit a group being solved ([`GROUPS_IN_FLIGHT`]).
    groups: Arc<Semaphore>,
    /// Notified as each group is done.
    group_done: Arc<Notify>,
    answers: mpsc::Sender<Vec<u8>>,
    /// Answer lines the client has taken.
    answered: Arc<AtomicUsize>,
    /// Index of the next line to be sent off.
    first_index: usize,
    line_limit: usize,
    deadline: Deadline,
}

impl Dispatcher {
    /// Sends the first [`GROUP_LINES`] lines of `group` off to be solved, once a group slot is
    /// free (waiting for one is the back-pressure).
    async fn send(&mut self, group: &mut Vec<Line>) {
        let take = group.len().min(GROUP_LINES);
        let lines: Vec<Line> = group.drain(..take).collect();
        let (offset, count) = (self.first_index, lines.len());
        self.first_index += count;
        let Ok(slot) = self.groups.clone().acquire_owned().await else {
            return;
        };
        let (engine, answers) = (self.engine.clone(), self.answers.clone());
        let (answered, group_done) = (self.answered.clone(), self.group_done.clone());
        let (line_limit, deadline) = (self.line_limit, self.deadline);
        tokio::spawn(async move {
            let parser = engine.clone();
            let jobs = match tokio::task::spawn_blocking(move || {
                line_items(&lines, parser.contract(), line_limit)
            })
            .await
            {
                Ok(jobs) => jobs,
                Err(e) => {
                    tracing::error!(error = %e, "validating a group of lines failed");
                    vec![Err(Problem::internal()); count]
                }
            };
            let (sink, mut reports) = mpsc::unbounded_channel();
            let solver = engine.clone();
            let solving = tokio::spawn(async move { solve_jobs(&solver, jobs, sink).await });
            while let Some(mut report) = reports.recv().await {
                report.index += offset;
                let line = report.to_line();
                // A client that stops reading is given until the deadline, no longer.
                if !matches!(within(deadline, answers.send(line)).await, Some(Ok(()))) {
                    break;
                }
                answered.fetch_add(1, Ordering::Relaxed);
            }
            drop(reports);
            let _ = solving.await;
            drop(slot);
            group_done.notify_one();
        });
    }
}
