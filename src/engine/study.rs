//! A parameter study streamed in and out: CSV rows read as they arrive, solved through the
//! same jobs as a batch ([`super::jobs::solve_jobs`]: the cache, every free solver permit) and
//! answered as CSV rows in the order they came in ([`crate::contract::study`] says what the
//! columns are).
//!
//! [`open`] reads the header first, so that a table whose columns are wrong is refused whole
//! before any answer is sent. [`OpenStudy::run`] then takes the rows in groups of up to
//! [`GROUP_ROWS`]; at most [`GROUPS_IN_FLIGHT`] groups are validated and solved at once, and
//! each group's answer waits for the one before it, so the output keeps the input's order with
//! at most that many groups in memory. A client that stops reading stops the solving, then the
//! reading of its body, as a streamed batch does; the bounds (timeout, idle timeout) are the
//! same, and a study cut short ends with a row whose `problem` says from which row on nothing
//! was answered. `head-impact study` and the Python module answer their rows without the
//! server's permits and cache ([`super::local_study`]).

use super::core::Engine;
use super::jobs::{solve_jobs, ItemAnswer};
use super::streamed::{input_while_waiting, AnswerLine, StreamEnd, Watch};
use crate::contract::study::{RowCells, StudyBase, StudyTable};
use crate::contract::Problem;
use crate::service::ndjson::{stream_cut, StreamCut};
use crate::service::study::{row_items, RowSplitter};
use bytes::Bytes;
use futures_util::{Stream, StreamExt};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::{mpsc, oneshot, Notify, Semaphore};

/// Most rows of one group.
pub const GROUP_ROWS: usize = 256;
/// Most groups validated, solved or waiting for their turn to be written at once: enough that
/// the solver workers find another group's chunks while the oldest group finishes its last
/// one (the groups after it wait for it to be written). 8 groups of summary rows are about
/// 1 MB.
pub const GROUPS_IN_FLIGHT: usize = 8;

/// A study whose header has been read.
pub struct OpenStudy<S> {
    table: Arc<StudyTable>,
    chunks: S,
    splitter: RowSplitter,
    /// Rows read with the header.
    rows: Vec<RowCells>,
    ended: bool,
}

/// Reads the header of the CSV table arriving in `chunks` (rows of at most `line_limit`
/// bytes) and checks its columns over `base`.
///
/// # Errors
/// The problem of the whole table: its header is missing or names a column that is not a field
/// (422), or the input could not be read or did not come within `watch`'s bounds.
pub async fn open<S, E>(
    mut chunks: S,
    base: StudyBase,
    line_limit: usize,
    watch: &Watch,
) -> Result<OpenStudy<S>, Problem>
where
    S: Stream<Item = Result<Bytes, E>> + Unpin,
    E: std::fmt::Display,
{
    let mut splitter = RowSplitter::new(line_limit);
    let mut rows = Vec::new();
    let mut ended = false;
    while rows.is_empty() && !ended {
        match watch.wait(chunks.next()).await {
            Ok(Some(Ok(bytes))) => {
                watch.touch();
                splitter.push(&bytes, &mut rows);
            }
            Ok(Some(Err(e))) => {
                return Err(stream_cut(0, "rows", StreamCut::Unreadable(e.to_string())))
            }
            Ok(None) => {
                ended = true;
                splitter.finish(&mut rows);
            }
            Err(why) => return Err(stream_cut(0, "rows", why)),
        }
    }
    let table = StudyTable::of_header_row(base, rows.first())?;
    rows.remove(0);
    Ok(OpenStudy {
        table: Arc::new(table),
        chunks,
        splitter,
        rows,
        ended,
    })
}

impl<S, E> OpenStudy<S>
where
    S: Stream<Item = Result<Bytes, E>> + Unpin,
    E: std::fmt::Display,
{
    /// The table's columns.
    pub fn table(&self) -> &StudyTable {
        &self.table
    }

    /// Reads, solves and answers the rows: the header line first, then one
    /// [`AnswerLine`] of CSV rows a group, in the order of the input, to `answers`. Stops at
    /// `watch`'s bounds or when `answers` is closed; a study cut short ends with a row saying
    /// so. `rows` of the end are the data rows read.
    pub async fn run(
        mut self,
        engine: Engine,
        watch: Watch,
        answers: mpsc::Sender<AnswerLine>,
    ) -> StreamEnd {
        let header = AnswerLine::unheld(self.table.header_line());
        if !matches!(watch.wait(answers.send(header)).await, Ok(Ok(()))) {
            return StreamEnd {
                lines: 0,
                cut: None,
            };
        }
        let mut out = Writer {
            engine,
            table: self.table.clone(),
            groups: Arc::new(Semaphore::new(GROUPS_IN_FLIGHT)),
            group_done: Arc::new(Notify::new()),
            answers,
            answered: Arc::new(AtomicUsize::new(0)),
            first_index: 0,
            watch: watch.clone(),
            previous: None,
            cut: Arc::new(Mutex::new(None)),
        };
        let mut group = std::mem::take(&mut self.rows);
        let mut cut = None;
        loop {
            while group.len() >= GROUP_ROWS || (self.ended && !group.is_empty()) {
                out.send(&mut group).await;
            }
            if self.ended || out.answers.is_closed() || out.is_cut() {
                break;
            }
            let next = if group.is_empty() {
                match watch.wait(self.chunks.next()).await {
                    Ok(next) => next,
                    Err(why) => {
                        cut = Some(why);
                        break;
                    }
                }
            } else {
                // Rows are waiting: with the solver idle they go at once, otherwise more input
                // is taken until a group is done, so that groups stay large while it is busy.
                match input_while_waiting(
                    &mut self.chunks,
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
                    watch.touch();
                    self.splitter.push(&bytes, &mut group);
                }
                Some(Err(e)) => {
                    cut = Some(StreamCut::Unreadable(e.to_string()));
                    break;
                }
                None => {
                    self.ended = true;
                    self.splitter.finish(&mut group);
                }
            }
        }
        // Every group out has been written (or given up) once all the permits are back.
        let _all = out.groups.acquire_many(GROUPS_IN_FLIGHT as u32).await;
        let first_unread = out.first_index;
        if cut.is_none() {
            cut = out.cut.lock().ok().and_then(|mut c| c.take());
        }
        if cut.is_none()
            && out.answered.load(Ordering::Relaxed) < first_unread
            && !out.answers.is_closed()
        {
            cut = Some(StreamCut::Unreadable(
                "the answer could not be written".into(),
            ));
        }
        if let Some(why) = &cut {
            let answered = out.answered.load(Ordering::Relaxed);
            let problem = stream_cut(answered, "rows", why.clone());
            let mut line = Vec::new();
            self.table
                .write_row(&mut line, &RowCells::Cells(Vec::new()), Err(&problem));
            let grace = std::time::Duration::from_secs(5);
            let _ = tokio::time::timeout(grace, out.answers.send(AnswerLine::unheld(line))).await;
        }
        StreamEnd {
            lines: first_unread,
            cut,
        }
    }
}

/// Sends groups of rows off to be solved, and their CSV lines out in order.
struct Writer {
    engine: Engine,
    table: Arc<StudyTable>,
    /// One permit a group in flight ([`GROUPS_IN_FLIGHT`]).
    groups: Arc<Semaphore>,
    group_done: Arc<Notify>,
    answers: mpsc::Sender<AnswerLine>,
    /// Rows written out.
    answered: Arc<AtomicUsize>,
    /// Index of the next row to be sent off.
    first_index: usize,
    watch: Watch,
    /// Told whether the group before the next one was written.
    previous: Option<oneshot::Receiver<bool>>,
    cut: Arc<Mutex<Option<StreamCut>>>,
}

impl Writer {
    fn is_cut(&self) -> bool {
        self.cut.lock().map_or(true, |c| c.is_some())
    }

    /// Sends the first [`GROUP_ROWS`] rows of `group` off, once a group slot is free (waiting
    /// for one is the back-pressure).
    async fn send(&mut self, group: &mut Vec<RowCells>) {
        let take = group.len().min(GROUP_ROWS);
        let rows: Vec<RowCells> = group.drain(..take).collect();
        self.first_index += rows.len();
        let Ok(slot) = self.groups.clone().acquire_owned().await else {
            return;
        };
        let (written, next) = oneshot::channel();
        let previous = self.previous.replace(next);
        let (engine, table, answers) = (
            self.engine.clone(),
            self.table.clone(),
            self.answers.clone(),
        );
        let (answered, group_done) = (self.answered.clone(), self.group_done.clone());
        let (watch, cut) = (self.watch.clone(), self.cut.clone());
        tokio::spawn(async move {
            let lines = solved_rows(&engine, table, rows).await;
            let turn = match previous {
                Some(previous) => previous.await.unwrap_or(false),
                None => true,
            };
            let sent = match lines {
                Some((count, bytes)) if turn => {
                    match watch.wait(answers.send(AnswerLine::unheld(bytes))).await {
                        Ok(Ok(())) => {
                            answered.fetch_add(count, Ordering::Relaxed);
                            true
                        }
                        Ok(Err(_)) => false,
                        Err(why) => {
                            if let Ok(mut cut) = cut.lock() {
                                cut.get_or_insert(why);
                            }
                            false
                        }
                    }
                }
                _ => false,
            };
            let _ = written.send(sent);
            drop(slot);
            group_done.notify_one();
        });
    }
}

/// The CSV lines of `rows` solved, in their order, and how many there are; `None` if the
/// group could not be validated (not reached: the validation catches nothing it could lose).
async fn solved_rows(
    engine: &Engine,
    table: Arc<StudyTable>,
    rows: Vec<RowCells>,
) -> Option<(usize, Vec<u8>)> {
    let count = rows.len();
    let rows = Arc::new(rows);
    let (parser, parsed, parse_table) = (engine.clone(), rows.clone(), table.clone());
    let jobs =
        tokio::task::spawn_blocking(move || row_items(&parsed, &parse_table, parser.contract()))
            .await
            .map_err(|e| tracing::error!(error = %e, "validating a group of rows failed"))
            .ok()?;
    let (sink, mut reports) = mpsc::unbounded_channel();
    // The group is written whole: its reports are taken once it is solved, not as each comes
    // (a task woken for each report made two context switches a row).
    solve_jobs(engine, jobs, sink, None).await;
    let mut answers: Vec<Option<ItemAnswer>> = vec![None; count];
    while let Ok(report) = reports.try_recv() {
        if let Some(slot) = answers.get_mut(report.index) {
            *slot = Some(report.answer);
        }
    }
    let mut bytes = Vec::with_capacity(count * 400);
    for (row, answer) in rows.iter().zip(&answers) {
        match answer {
            Some(ItemAnswer::Solved(solved)) => {
                table.write_row(&mut bytes, row, Ok(&solved.response));
            }
            Some(ItemAnswer::Failed(problem)) => table.write_row(&mut bytes, row, Err(problem)),
            None => table.write_row(&mut bytes, row, Err(&Problem::internal())),
        }
    }
    Some((count, bytes))
}
