//! A batch streamed in: `application/x-ndjson` lines read, solved and answered as they arrive,
//! in memory bounded whatever the number of lines.
//!
//! The lines are taken in groups: as many as have arrived, up to [`GROUP_LINES`]. Each group is
//! validated on the blocking pool and solved through [`super::jobs::solve_jobs`] (the cache,
//! every free solver permit), and its answers go to a channel that the response body drains.
//! At most [`GROUPS_IN_FLIGHT`] groups are out at once, and every answer line holds the bytes
//! it may take in the stream's window ([`STREAM_WINDOW_BYTES`], inside the server's
//! `server.answer_memory_bytes`) until it is written out: a client that stops reading the
//! answers stops the solving, then the reading of its body (TCP back-pressure), instead of
//! letting answers pile up. (The HTTP service puts a spool between the lines and the client,
//! [`super::spool`], so that a client that reads only once it has sent its whole body is
//! served.) A stream that makes no progress for its idle timeout (no byte of the body read,
//! no answer line taken) ends with a last line saying so. `head-impact batch` runs the same
//! pipeline on standard input, with no timeouts.

use super::budget::{Reservation, Window};
use super::core::{deadline_after, Deadline, Engine};
use super::jobs::{solve_jobs, ItemReport};
use crate::contract::many::BatchItemFailed;
use crate::contract::Problem;
use crate::service::ndjson::{line_items, stream_cut, Line, LineSplitter, StreamCut};
use bytes::Bytes;
use futures_util::{FutureExt, Stream, StreamExt};
use std::future::Future;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, Notify, Semaphore};

/// Most lines of one group.
pub const GROUP_LINES: usize = 256;
/// Most groups being validated or solved at once.
pub const GROUPS_IN_FLIGHT: usize = 3;
/// How long the last line of a stream cut short may wait for the client to take it.
const LAST_LINE_GRACE: Duration = Duration::from_secs(5);
/// Answer lines waiting for the client (their bytes are bounded by the window).
pub const ANSWERS_QUEUED: usize = 256;
/// Most bytes of answer lines one stream holds in memory, solved or being solved: 8 MiB is
/// about 290 lines of 256 samples, or two of 65,536.
pub const STREAM_WINDOW_BYTES: usize = 8 * 1024 * 1024;

/// One answer line (`BatchItem` JSON and `\n`) and the bytes it holds in its stream's window.
#[derive(Debug)]
pub struct AnswerLine {
    /// The line.
    pub bytes: Vec<u8>,
    /// Given back when the line has been written out (to the client or the spool).
    pub held: Option<Arc<Reservation>>,
}

impl AnswerLine {
    /// The line of `report`, holding what the report held.
    pub fn of(mut report: ItemReport) -> Self {
        Self {
            held: report.held.take(),
            bytes: report.to_line(),
        }
    }

    /// A line that holds nothing.
    pub fn unheld(bytes: Vec<u8>) -> Self {
        Self { bytes, held: None }
    }
}

/// When a stream last made progress: a byte of its body read, or an answer line taken.
#[derive(Debug)]
pub struct Progress {
    opened: Instant,
    last_nanos: AtomicU64,
}

impl Progress {
    /// Progress made now.
    pub fn new() -> Arc<Self> {
        Arc::new(Self {
            opened: Instant::now(),
            last_nanos: AtomicU64::new(0),
        })
    }

    /// Notes progress now.
    pub fn touch(&self) {
        let nanos = u64::try_from(self.opened.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.last_nanos.store(nanos, Ordering::Relaxed);
    }

    /// When progress was last made.
    pub fn last(&self) -> Instant {
        self.opened + Duration::from_nanos(self.last_nanos.load(Ordering::Relaxed))
    }
}

/// What ends a stream early: its timeout from the start, and its idle timeout (no progress).
#[derive(Debug, Clone)]
pub struct StreamBounds {
    /// `server.stream_timeout_ms` (`None`: none).
    pub timeout: Option<Duration>,
    /// `server.stream_idle_timeout_ms` (`None`: none).
    pub idle: Option<Duration>,
    /// The progress the idle timeout watches, touched by whoever takes the answer lines.
    pub progress: Arc<Progress>,
}

impl StreamBounds {
    /// The bounds from now on.
    pub fn start(&self) -> Watch {
        Watch {
            deadline: deadline_after(self.timeout),
            limit_ms: self.timeout.map_or(u64::MAX, millis),
            idle: self.idle,
            progress: self.progress.clone(),
        }
    }

    /// No bounds (the command line).
    pub fn none() -> Self {
        Self {
            timeout: None,
            idle: None,
            progress: Progress::new(),
        }
    }
}

/// The bounds of a running stream: the deadline fixed at its start.
#[derive(Debug, Clone)]
pub struct Watch {
    deadline: Deadline,
    limit_ms: u64,
    idle: Option<Duration>,
    progress: Arc<Progress>,
}

fn millis(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}

impl Watch {
    /// Progress made now (a byte of the body read).
    pub fn touch(&self) {
        self.progress.touch();
    }

    /// `future`'s output, or why the stream ends first: its deadline, or no progress for the
    /// idle timeout (progress made while waiting moves that deadline on).
    ///
    /// # Errors
    /// The deadline passed, or the stream made no progress for its idle timeout.
    pub async fn wait<F: Future>(&self, future: F) -> Result<F::Output, StreamCut> {
        tokio::pin!(future);
        loop {
            let idle_at = self
                .idle
                .map(|idle| tokio::time::Instant::from_std(self.progress.last() + idle));
            let wake = match (self.deadline, idle_at) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
            let Some(wake) = wake else {
                return Ok(future.await);
            };
            tokio::select! {
                out = &mut future => return Ok(out),
                () = tokio::time::sleep_until(wake) => {}
            }
            let now = tokio::time::Instant::now();
            if self.deadline.is_some_and(|at| at <= now) {
                return Err(StreamCut::Timeout {
                    limit_ms: self.limit_ms,
                });
            }
            if let Some(idle) = self.idle {
                if tokio::time::Instant::from_std(self.progress.last() + idle) <= now {
                    return Err(StreamCut::Idle {
                        limit_ms: millis(idle),
                    });
                }
            }
        }
    }
}

/// How a stream ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamEnd {
    /// Lines read (and answered, unless `cut`).
    pub lines: usize,
    /// Why the stream ended early, if it did; a last line saying so was sent.
    pub cut: Option<StreamCut>,
}

/// Reads request lines from `chunks` (each line at most `line_limit` bytes) and sends one
/// [`AnswerLine`] per request line to `answers`, in order of completion. Stops reading at
/// the bounds' timeout after the start or after their idle timeout without progress (`None`:
/// at the end of the input) or when `answers` is closed; a stream cut short ends with a line
/// naming the first index not answered.
pub async fn solve_stream<S, E>(
    engine: Engine,
    chunks: S,
    line_limit: usize,
    bounds: StreamBounds,
    answers: mpsc::Sender<AnswerLine>,
) -> StreamEnd
where
    S: Stream<Item = Result<Bytes, E>> + Unpin,
    E: std::fmt::Display,
{
    let watch = bounds.start();
    let mut chunks = chunks;
    let window = engine.answer_memory().window(STREAM_WINDOW_BYTES);
    let mut out = Dispatcher {
        engine,
        groups: Arc::new(Semaphore::new(GROUPS_IN_FLIGHT)),
        group_done: Arc::new(Notify::new()),
        answers,
        answered: Arc::new(AtomicUsize::new(0)),
        first_index: 0,
        line_limit,
        watch: watch.clone(),
        window,
        cut: Arc::new(Mutex::new(None)),
    };
    let mut splitter = LineSplitter::new(line_limit);
    let mut group: Vec<Line> = Vec::new();
    let mut cut = None;
    let mut ended = false;
    while !ended && !out.answers.is_closed() && !out.is_cut() {
        // Wait for input only with nothing to solve; otherwise take what has already come.
        let next = if group.is_empty() {
            match watch.wait(chunks.next()).await {
                Ok(next) => next,
                Err(why) => {
                    cut = Some(why);
                    break;
                }
            }
        } else {
            // Lines are waiting. With the solver idle they go at once (a client that sends
            // a line and waits for its answer gets it); with groups out, more input is taken
            // until one of them is done, so groups stay large while the solver is busy.
            match input_while_waiting(
                &mut chunks,
                &watch,
                &out.groups,
                GROUPS_IN_FLIGHT,
                &out.group_done,
            )
            .await
            {
                Some(Ok(next)) => next,
                Some(Err(why)) => {
                    cut = Some(why);
                    break;
                }
                None => {
                    out.send(&mut group).await;
                    continue;
                }
            }
        };
        match next {
            Some(Ok(bytes)) => {
                watch.progress.touch();
                splitter.push(&bytes, &mut group);
            }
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
    let answered = out.answered.load(Ordering::Relaxed);
    if cut.is_none() {
        cut = out.cut.lock().ok().and_then(|mut c| c.take());
    }
    if cut.is_none() && answered < first_unread && !out.answers.is_closed() {
        cut = Some(StreamCut::Timeout {
            limit_ms: watch.limit_ms,
        });
    }
    if let Some(why) = &cut {
        let last = BatchItemFailed {
            index: first_unread,
            problem: stream_cut(first_unread, "lines", why.clone()),
        };
        let mut line = serde_json::to_vec(&last).unwrap_or_default();
        line.push(b'\n');
        let _ =
            tokio::time::timeout(LAST_LINE_GRACE, out.answers.send(AnswerLine::unheld(line))).await;
    }
    StreamEnd {
        lines: first_unread,
        cut,
    }
}

/// The next input when items are waiting to be sent off: what has already arrived; otherwise,
/// while groups are out (`groups` has fewer than its `in_flight` permits), what arrives
/// before one of them is done. `None`: send the waiting items now. Shared by the streamed batch
/// and the study ([`super::study`]).
pub(crate) async fn input_while_waiting<S, T>(
    chunks: &mut S,
    watch: &Watch,
    groups: &Semaphore,
    in_flight: usize,
    group_done: &Notify,
) -> Option<Result<Option<T>, StreamCut>>
where
    S: Stream<Item = T> + Unpin,
{
    let busy = groups.available_permits() < in_flight;
    match chunks.next().now_or_never() {
        Some(next) => Some(Ok(next)),
        None if busy => tokio::select! {
            next = watch.wait(chunks.next()) => Some(next),
            () = group_done.notified() => None,
        },
        None => None,
    }
}

/// Sends groups of lines off to be solved, and their answers to the client.
struct Dispatcher {
    engine: Engine,
    /// One permit a group being solved ([`GROUPS_IN_FLIGHT`]).
    groups: Arc<Semaphore>,
    /// Notified as each group is done.
    group_done: Arc<Notify>,
    answers: mpsc::Sender<AnswerLine>,
    /// Answer lines handed to the client.
    answered: Arc<AtomicUsize>,
    /// Index of the next line to be sent off.
    first_index: usize,
    line_limit: usize,
    watch: Watch,
    /// The bytes the stream's answer lines hold.
    window: Window,
    /// Why a group stopped sending answers (the client took none for the idle timeout, ...).
    cut: Arc<Mutex<Option<StreamCut>>>,
}

impl Dispatcher {
    fn is_cut(&self) -> bool {
        self.cut.lock().map_or(true, |c| c.is_some())
    }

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
        let (line_limit, watch) = (self.line_limit, self.watch.clone());
        let (window, cut) = (self.window.clone(), self.cut.clone());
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
            let solving =
                tokio::spawn(async move { solve_jobs(&solver, jobs, sink, Some(window)).await });
            while let Some(mut report) = reports.recv().await {
                report.index += offset;
                let line = AnswerLine::of(report);
                // A client that stops reading is given until the deadline or the idle
                // timeout, no longer.
                match watch.wait(answers.send(line)).await {
                    Ok(Ok(())) => {}
                    Ok(Err(_)) => break,
                    Err(why) => {
                        if let Ok(mut cut) = cut.lock() {
                            cut.get_or_insert(why);
                        }
                        break;
                    }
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
