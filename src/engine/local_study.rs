//! A study's rows answered in this process, on threads of its own: what `head-impact study`
//! and the Python module's `study` run, where no other request shares the cores.
//!
//! `POST /impact/study` ([`super::study`]) solves its rows in chunks of 32 under the server's
//! solver permits, through the cache, so that other requests get their turn between chunks;
//! each hand-off (permit, blocking task, cache inserts) costs the 2-core development VM a
//! share of the rate that a process alone with its table need not pay. Here `threads` threads
//! take [`STRIDE`] rows at a time, each row validated, solved and written as its CSV line on
//! the thread that took it (a repeated row is solved again), and the lines are joined in the
//! input's order. The answers are byte for byte those of the route: the same
//! validation ([`StudyTable::row`]), the same solve ([`crate::service::impact`]), the same
//! rows ([`StudyTable::write_row`]).

use crate::contract::answer::ImpactResponse;
use crate::contract::study::{problem_cell, warning_codes, RowCells, StudyTable};
use crate::contract::{Contract, Problem};
use crate::domain::ImpactCase;
use crate::service::impact;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Rows a thread takes at a time.
const STRIDE: usize = 64;

/// Where answered rows go, in order: CSV lines (`Vec<u8>`) or [`FigureColumns`].
pub trait AnsweredRows: Send {
    /// No rows yet, of `table`'s answer columns.
    fn empty(table: &StudyTable) -> Self;
    /// Adds one row: its cells, and its answer or problem.
    fn add(
        &mut self,
        table: &StudyTable,
        cells: &RowCells,
        answer: Result<&ImpactResponse, &Problem>,
    );
    /// Adds the rows of `later` after these.
    fn append(&mut self, later: Self);
}

impl AnsweredRows for Vec<u8> {
    fn empty(_table: &StudyTable) -> Self {
        Vec::new()
    }
    fn add(
        &mut self,
        table: &StudyTable,
        cells: &RowCells,
        answer: Result<&ImpactResponse, &Problem>,
    ) {
        table.write_row(self, cells, answer);
    }
    fn append(&mut self, later: Self) {
        self.extend_from_slice(&later);
    }
}

/// The answer columns of rows (those after the inputs), a vector each: the figures (NaN where
/// a row has none), `warnings` and `problem` as the CSV cells read.
#[derive(Debug)]
pub struct FigureColumns {
    /// One column per [`crate::contract::study::FigureTable::figures`], in order.
    pub figures: Vec<Vec<f64>>,
    pub warnings: Vec<String>,
    pub problems: Vec<String>,
}

impl AnsweredRows for FigureColumns {
    fn empty(table: &StudyTable) -> Self {
        Self {
            figures: vec![Vec::new(); table.output().figures().len()],
            warnings: Vec::new(),
            problems: Vec::new(),
        }
    }
    fn add(
        &mut self,
        table: &StudyTable,
        _cells: &RowCells,
        answer: Result<&ImpactResponse, &Problem>,
    ) {
        for (column, figure) in self.figures.iter_mut().zip(table.output().figures()) {
            let value = answer.ok().and_then(|a| figure.value(a));
            column.push(value.unwrap_or(f64::NAN));
        }
        match answer {
            Ok(answer) => {
                self.warnings.push(warning_codes(answer));
                self.problems.push(String::new());
            }
            Err(problem) => {
                self.warnings.push(String::new());
                self.problems.push(problem_cell(problem));
            }
        }
    }
    fn append(&mut self, later: Self) {
        for (column, more) in self.figures.iter_mut().zip(later.figures) {
            column.extend(more);
        }
        self.warnings.extend(later.warnings);
        self.problems.extend(later.problems);
    }
}

/// The answers of the `count` data rows of `table` that `row` gives (row `i` by `row(i)`,
/// each asked for once), in order, solved on `threads` threads (at least one). A row that is
/// invalid or that the solver refuses has its `problem`, as `POST /impact/study` answers it;
/// a solve that panics answers an internal problem for its row.
pub fn answer_rows<R: AnsweredRows>(
    table: &StudyTable,
    count: usize,
    row: &(dyn Fn(usize) -> RowCells + Sync),
    contract: &Contract,
    threads: usize,
) -> R {
    let strides = count.div_ceil(STRIDE);
    let next = AtomicUsize::new(0);
    let mut parts: Vec<(usize, R)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.clamp(1, strides.max(1)))
            .map(|_| {
                let next = &next;
                scope.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let stride = next.fetch_add(1, Ordering::Relaxed);
                        if stride >= strides {
                            return done;
                        }
                        let mut rows = R::empty(table);
                        for i in stride * STRIDE..((stride + 1) * STRIDE).min(count) {
                            let cells = row(i);
                            let answer = table
                                .row(&cells, &contract.validator)
                                .and_then(|case| solve(&case));
                            rows.add(table, &cells, answer.as_ref());
                        }
                        done.push((stride, rows));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    });
    parts.sort_unstable_by_key(|(stride, _)| *stride);
    let mut all = R::empty(table);
    for (_, rows) in parts {
        all.append(rows);
    }
    all
}

/// One computation's answer, or the problem `POST /impact` answers for it.
fn solve(case: &ImpactCase) -> Result<ImpactResponse, Problem> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| impact(case))) {
        Ok(Ok(response)) => Ok(response),
        Ok(Err(refusal)) => Err(Problem::solver_refused(refusal.to_string())),
        Err(_) => {
            tracing::error!("the solver panicked on a study row");
            Err(Problem::internal())
        }
    }
}
