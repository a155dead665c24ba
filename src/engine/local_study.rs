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
use crate::contract::study::{RowCells, StudyTable};
use crate::contract::{Contract, Problem};
use crate::domain::ImpactCase;
use crate::service::impact;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Rows a thread takes at a time.
const STRIDE: usize = 64;

/// Appends the CSV lines of the `count` data rows of `table` that `row` gives (row `i` by
/// `row(i)`, each asked for once) to `out`, in order, answered on `threads` threads (at
/// least one). A row that is invalid or that the solver refuses has its `problem`, as
/// `POST /impact/study` answers it; a solve that panics answers an internal problem for its
/// row.
pub fn answer_rows(
    table: &StudyTable,
    count: usize,
    row: &(dyn Fn(usize) -> RowCells + Sync),
    contract: &Contract,
    threads: usize,
    out: &mut Vec<u8>,
) {
    let strides = count.div_ceil(STRIDE);
    let next = AtomicUsize::new(0);
    let mut parts: Vec<(usize, Vec<u8>)> = std::thread::scope(|scope| {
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
                        let rows = stride * STRIDE..((stride + 1) * STRIDE).min(count);
                        let mut lines = Vec::with_capacity(rows.len() * 512);
                        for i in rows {
                            let cells = row(i);
                            let answer = table
                                .row(&cells, &contract.validator)
                                .and_then(|case| solve(&case));
                            table.write_row(&mut lines, &cells, answer.as_ref());
                        }
                        done.push((stride, lines));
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
    for (_, lines) in parts {
        out.extend_from_slice(&lines);
    }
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
