//! Many `/impact` computations of one request (the items of a batch, the points of a sweep).
//!
//! Both turn their body into a list of jobs, each a validated [`ImpactCase`] or the problem
//! that item answers, and hand it to [`solve_jobs`]:
//!
//! - every item goes through the response cache of `POST /impact` (a repeated item is a hit,
//!   and what a batch computes later serves `/impact`); identical items of one request are
//!   solved once;
//! - the misses are solved in chunks on the blocking pool, each chunk under one solver permit
//!   (`solver.max_concurrent`), by as many workers as there are permits: a batch uses every
//!   core that is free, and between its chunks other requests get their turn (the permits are
//!   handed out first come, first served);
//! - each item's answer is reported as soon as it is known, which is what the
//!   `application/x-ndjson` stream of a batch sends.

use super::budget::{Reservation, Window};
use super::cache::{Answer, InternalError, Solved, Tier};
use super::core::Engine;
use super::permits::counted;
use crate::contract::many::{item_inputs, item_inputs_json_bound, solved_line_bytes_bound};
use crate::contract::{Problem, ProblemKind};
use crate::domain::ImpactCase;
use crate::service::cancel::Cancel;
use std::collections::HashMap;
use std::io::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::sync::mpsc;

/// Largest number of items one worker solves under one permit before it lets others queue.
const MAX_CHUNK: usize = 32;
/// Most output samples of one chunk's items together (two items of 65,536 samples), so that
/// a chunk of large items holds its permit no longer than one of small ones.
const CHUNK_SAMPLES: usize = 131_072;

/// What one item of a batch (or one point of a sweep) answers.
#[derive(Debug, Clone)]
pub enum ItemAnswer {
    /// What `POST /impact` answers with 200 for this item.
    Solved(Arc<Solved>),
    /// The problem `POST /impact` answers for this item: invalid (422), solver refusal (422)
    /// or an internal error (500).
    Failed(Problem),
}

/// The answer of item `index`, and whether it came from the cache.
#[derive(Debug, Clone)]
pub struct ItemReport {
    /// Position of the item in the request, from 0.
    pub index: usize,
    /// Its answer.
    pub answer: ItemAnswer,
    /// The cache tier that served the answer ([`Tier::Miss`]: solved, or invalid).
    pub cache: Tier,
    /// The bytes this answer holds in its stream's window, given back when the last report
    /// of its chunk is dropped (`None` outside a stream).
    pub held: Option<Arc<Reservation>>,
    /// The computation answered (`None` for an item that was not valid): its inputs are
    /// echoed in the batch line.
    pub case: Option<Arc<ImpactCase>>,
}

impl ItemReport {
    /// `{"index":i,"inputs":{...},"result":<the /impact body>}` (a
    /// [`crate::contract::many::BatchItemSolved`]) or `{"index":i,"problem":<problem>}`.
    pub fn to_json(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.json_len_hint());
        self.write_json(&mut out);
        out
    }

    /// [`Self::to_json`] appended to `out`: the 12 KB body of a solved item is copied once,
    /// straight into the answer.
    pub fn write_json(&self, out: &mut Vec<u8>) {
        // Formatted in place: no String a line.
        write!(out, "{{\"index\":{}", self.index).expect("a Vec takes every write");
        match &self.answer {
            ItemAnswer::Solved(solved) => {
                if let Some(case) = &self.case {
                    out.extend_from_slice(b",\"inputs\":");
                    serde_json::to_writer(&mut *out, &item_inputs(case))
                        .expect("numbers serialize");
                }
                out.extend_from_slice(b",\"result\":");
                out.extend_from_slice(&solved.body);
            }
            ItemAnswer::Failed(problem) => {
                out.extend_from_slice(b",\"problem\":");
                serde_json::to_writer(&mut *out, problem).expect("a problem serializes");
            }
        }
        out.push(b'}');
    }

    /// The length of [`Self::to_json`]: for a solved item an upper bound, found without
    /// formatting its inputs (a problem is estimated).
    pub fn json_len_hint(&self) -> usize {
        let index_digits = self.index.checked_ilog10().unwrap_or(0) as usize + 1;
        let answer = match &self.answer {
            ItemAnswer::Solved(solved) => {
                let inputs = self.case.as_ref().map_or(0, |case| {
                    r#","inputs":"#.len() + item_inputs_json_bound(case)
                });
                solved.body.len() + inputs
            }
            ItemAnswer::Failed(_) => 512,
        };
        r#"{"index":,"result":}"#.len() + index_digits + answer
    }

    /// [`Self::to_json`] and a line ending: one line of an ndjson answer.
    pub fn to_line(&self) -> Vec<u8> {
        let mut line = Vec::with_capacity(self.json_len_hint() + 1);
        self.write_json(&mut line);
        line.push(b'\n');
        line
    }
}

/// One distinct request of a batch and the positions it occupies.
struct Job {
    request: Arc<ImpactCase>,
    indices: Vec<usize>,
}

impl Job {
    /// The bytes its answer lines may take: one bound a position (the answer and the echoed
    /// inputs).
    fn bytes(&self) -> usize {
        solved_line_bytes_bound(&self.request).saturating_mul(self.indices.len())
    }
}

/// Solves `jobs` (item `i` is `jobs[i]`), sending every item's report to `sink` as soon as it
/// is known: invalid items and cache hits at once, the others as their chunk is solved.
/// Returns when every report is sent (or the receiver has gone away: then the remaining
/// chunks are not started).
///
/// With a `window` (a stream's), each chunk first reserves the bytes its answers may take
/// ([`answer_bytes_bound`]) in it, and its reports hold them until they are dropped: a
/// client that does not take its answers stops the solving of its stream, and the chunks are
/// sized to hold no more than half the window.
pub async fn solve_jobs(
    engine: &Engine,
    jobs: Vec<Result<ImpactCase, Problem>>,
    sink: mpsc::UnboundedSender<ItemReport>,
    window: Option<Window>,
) {
    let mut distinct: Vec<Job> = Vec::new();
    let mut position: HashMap<Arc<ImpactCase>, usize> = HashMap::new();
    for (index, job) in jobs.into_iter().enumerate() {
        match job {
            Ok(request) => {
                let request = Arc::new(request);
                if let Some(&at) = position.get(&request) {
                    distinct[at].indices.push(index);
                } else {
                    position.insert(request.clone(), distinct.len());
                    distinct.push(Job {
                        request,
                        indices: vec![index],
                    });
                }
            }
            Err(problem) => {
                let _ = sink.send(ItemReport {
                    index,
                    answer: ItemAnswer::Failed(problem),
                    cache: Tier::Miss,
                    held: None,
                    case: None,
                });
            }
        }
    }
    drop(position);
    let cache = engine.cache();
    let metrics = engine.metrics();
    let mut misses = Vec::new();
    let keys: Vec<Arc<ImpactCase>> = distinct.iter().map(|job| job.request.clone()).collect();
    let found = cache.get_many(&keys).await;
    drop(keys);
    for (job, found) in distinct.into_iter().zip(found) {
        match found {
            Some((answer, tier)) => {
                for &index in &job.indices {
                    metrics.cache_hit();
                    let _ = sink.send(report(index, &job.request, Ok(answer.clone()), tier, None));
                }
            }
            None => misses.push(job),
        }
    }
    if misses.is_empty() {
        return;
    }
    let workers = engine.solver_concurrency().min(misses.len()).max(1);
    let most_samples = misses
        .iter()
        .map(|job| job.request.output().times_count())
        .max()
        .unwrap_or(1);
    let mut chunk = misses
        .len()
        .div_ceil(workers * 4)
        .clamp(1, MAX_CHUNK)
        .min((CHUNK_SAMPLES / most_samples.max(1)).max(1));
    if let Some(window) = &window {
        let largest = misses.iter().map(Job::bytes).max().unwrap_or(1).max(1);
        chunk = chunk.min(window.capacity_bytes() / 2 / largest).max(1);
    }
    let misses = Arc::new(misses);
    let next = Arc::new(AtomicUsize::new(0));
    // Dropping this future (the request timed out, the client went away) aborts the workers
    // and cancels the chunks they are solving: each stops before its next item.
    let cancel = Cancel::new();
    let _cancel_on_drop = cancel.on_drop();
    let mut pool = tokio::task::JoinSet::new();
    for _ in 0..workers {
        pool.spawn(worker(
            engine.clone(),
            misses.clone(),
            next.clone(),
            chunk,
            sink.clone(),
            window.clone(),
            cancel.clone(),
        ));
    }
    drop(sink);
    while let Some(done) = pool.join_next().await {
        if let Err(e) = done {
            tracing::error!(error = %e, "a batch worker failed");
        }
    }
}

/// Takes chunks of `jobs` until none is left: each chunk is solved on the blocking pool under
/// one solver permit, its reports sent as each item is done, its answers cached. A chunk stops
/// before its next item once `cancel` is cancelled or nobody takes the reports any more; the
/// items it has not solved are neither reported nor cached.
async fn worker(
    engine: Engine,
    jobs: Arc<Vec<Job>>,
    next: Arc<AtomicUsize>,
    chunk: usize,
    sink: mpsc::UnboundedSender<ItemReport>,
    window: Option<Window>,
    cancel: Cancel,
) {
    loop {
        if cancel.is_cancelled() || sink.is_closed() || next.load(Ordering::Relaxed) >= jobs.len() {
            return;
        }
        let start = next.fetch_add(chunk, Ordering::Relaxed);
        if start >= jobs.len() {
            return;
        }
        let end = (start + chunk).min(jobs.len());
        // The window's bytes before the permit: a stream whose client does not read waits
        // here without holding a solver.
        let held = match &window {
            Some(window) => {
                let bytes = jobs[start..end].iter().map(Job::bytes).sum();
                tokio::select! {
                    held = window.reserve(bytes) => Some(Arc::new(held)),
                    () = sink.closed() => return,
                }
            }
            None => None,
        };
        let Ok(permit) = engine.chunk_solver_permit().await else {
            tracing::error!("solver pool closed");
            return;
        };
        let (chunk_jobs, metrics, chunk_sink, chunk_held, cancel) = (
            jobs.clone(),
            engine.metrics_handle(),
            sink.clone(),
            held.clone(),
            cancel.clone(),
        );
        let solved = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let mut answers = Vec::with_capacity(end - start);
            for job in &chunk_jobs[start..end] {
                if cancel.is_cancelled() || chunk_sink.is_closed() {
                    break;
                }
                let answer = counted(&metrics, || crate::service::impact(&job.request));
                for &index in &job.indices {
                    metrics.cache_miss();
                    let report = report(
                        index,
                        &job.request,
                        answer.clone(),
                        Tier::Miss,
                        chunk_held.clone(),
                    );
                    let _ = chunk_sink.send(report);
                }
                answers.push(answer.ok());
            }
            answers
        })
        .await;
        match solved {
            Ok(answers) => {
                for (job, answer) in jobs[start..end].iter().zip(answers) {
                    if let Some(answer) = answer {
                        engine.cache().insert(job.request.clone(), answer).await;
                    }
                }
            }
            Err(e) => {
                // Not reached: `counted` catches panics. Report the items rather than lose them.
                tracing::error!(error = %e, "a batch chunk failed");
                for job in &jobs[start..end] {
                    for &index in &job.indices {
                        let failure = Err(InternalError(format!("batch chunk failed: {e}")));
                        let _ = sink.send(report(
                            index,
                            &job.request,
                            failure,
                            Tier::Miss,
                            held.clone(),
                        ));
                    }
                }
            }
        }
    }
}

fn report(
    index: usize,
    case: &Arc<ImpactCase>,
    answer: Result<Answer, InternalError>,
    cache: Tier,
    held: Option<Arc<Reservation>>,
) -> ItemReport {
    let answer = match answer {
        Ok(Answer::Solved(solved)) => ItemAnswer::Solved(solved),
        Ok(Answer::Refused(detail)) => ItemAnswer::Failed(Problem::solver_refused(detail.as_ref())),
        Err(e) => {
            tracing::error!(error = %e, index, "batch item failed");
            ItemAnswer::Failed(Problem::internal())
        }
    };
    ItemReport {
        index,
        answer,
        cache,
        held,
        case: Some(case.clone()),
    }
}

/// Solves `jobs` and returns the reports in item order.
pub async fn solve_in_order(
    engine: &Engine,
    jobs: Vec<Result<ImpactCase, Problem>>,
) -> Vec<ItemReport> {
    let count = jobs.len();
    let (sink, mut reports) = mpsc::unbounded_channel();
    solve_jobs(engine, jobs, sink, None).await;
    let mut slots: Vec<Option<ItemReport>> = vec![None; count];
    while let Some(report) = reports.recv().await {
        let index = report.index;
        slots[index] = Some(report);
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(index, slot)| {
            slot.unwrap_or_else(|| {
                tracing::error!(index, "batch item without an answer");
                ItemReport {
                    index,
                    answer: ItemAnswer::Failed(Problem::internal()),
                    cache: Tier::Miss,
                    held: None,
                    case: None,
                }
            })
        })
        .collect()
}

/// The tier that answered every item that reached the cache (and there was one): `Redis` if
/// any came from Redis, `Memory` if all from memory, `Miss` if any was solved.
pub fn all_hits(reports: &[ItemReport]) -> Tier {
    let mut tier = TierOfAll::default();
    for report in reports {
        tier.add(report);
    }
    tier.tier()
}

/// [`all_hits`] folded one report at a time, for answers that are not kept.
#[derive(Debug, Clone, Copy)]
pub struct TierOfAll(Option<Tier>);

impl Default for TierOfAll {
    fn default() -> Self {
        Self(Some(Tier::Miss))
    }
}

impl TierOfAll {
    /// Takes one more report into account.
    pub fn add(&mut self, report: &ItemReport) {
        match report.cache {
            Tier::Redis => {
                if let Some(tier) = self.0.as_mut() {
                    *tier = Tier::Redis;
                }
            }
            Tier::Memory => {
                if self.0 == Some(Tier::Miss) {
                    self.0 = Some(Tier::Memory);
                }
            }
            // An invalid item never reaches the cache.
            Tier::Miss => {
                if !matches!(&report.answer, ItemAnswer::Failed(p) if p.kind == ProblemKind::InvalidRequest)
                {
                    self.0 = None;
                }
            }
        }
    }

    /// The tier of all the reports added.
    pub fn tier(self) -> Tier {
        self.0.unwrap_or(Tier::Miss)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::Request;
    use crate::contract::{Contract, ImpactRequest, Limits};
    use serde_json::Value;

    fn cases_request() -> Value {
        let cases: Value =
            serde_json::from_str(include_str!("../../tests/data/impact_cases.json")).unwrap();
        cases["cases"][0]["request"].clone()
    }

    fn solved(index: usize) -> ItemReport {
        let cases: Value =
            serde_json::from_str(include_str!("../../tests/data/impact_cases.json")).unwrap();
        let body = cases["cases"][0]["request"].to_string();
        let contract = Contract::new(Limits::default());
        let request = ImpactRequest::from_json_slice(body.as_bytes(), &contract.validator).unwrap();
        let response = crate::service::impact(&request).unwrap();
        let body = response.to_json().unwrap().into();
        ItemReport {
            index,
            answer: ItemAnswer::Solved(Arc::new(Solved { response, body })),
            cache: Tier::Miss,
            held: None,
            case: Some(Arc::new(request)),
        }
    }

    #[test]
    fn a_report_is_written_at_its_announced_length_with_the_body_unchanged() {
        let report = solved(0);
        let ItemAnswer::Solved(answer) = &report.answer else {
            unreachable!()
        };
        let body: Value = serde_json::from_slice(&answer.body).unwrap();
        for index in [0, 7, 10, 399, 12345] {
            let report = ItemReport {
                index,
                ..report.clone()
            };
            let json = report.to_json();
            let bound = report.json_len_hint();
            assert!(
                json.len() <= bound,
                "index {index}: {} > {bound}",
                json.len()
            );
            assert!(
                bound - json.len() < 24 * 18,
                "index {index}: {} of {bound}",
                json.len()
            );
            let value: Value = serde_json::from_slice(&json).unwrap();
            assert_eq!(value["index"], index);
            assert_eq!(value["result"], body);
            // The inputs are the request's own numbers (the reference case is a shells
            // scenario given in full, with the default head mass).
            let request = &cases_request();
            for (path, x) in value["inputs"].as_object().unwrap() {
                let given = match path.split_once('.') {
                    Some((part, name)) => &request[part][name],
                    None => &request[path.as_str()],
                };
                let given = given.as_f64().unwrap_or(4.5);
                assert_eq!(x.as_f64(), Some(given), "{path}");
            }
            assert_eq!(value["inputs"].as_object().unwrap().len(), 18);
            assert_eq!(report.to_line(), [json, b"\n".to_vec()].concat());
        }
        let failed = ItemReport {
            index: 3,
            answer: ItemAnswer::Failed(Problem::internal()),
            cache: Tier::Miss,
            held: None,
            case: None,
        };
        let value: Value = serde_json::from_slice(&failed.to_json()).unwrap();
        assert_eq!(value["index"], 3);
        assert_eq!(value["problem"]["status"], 500);
    }
}
