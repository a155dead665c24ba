//! Work on the blocking pool under the solver concurrency limit (`solver.max_concurrent`):
//! the permit moves into the blocking task, so it is held for as long as the work really runs.
//! Long work is handed a [`Cancel`] that is cancelled when the request that started it has
//! gone away, and stops at its next check: its permit comes back then.

use super::cache::{Answer, InternalError, Solved};
use super::core::Engine;
use super::metrics::Metrics;
use crate::contract::answer::ImpactResponse;
use crate::contract::Problem;
use crate::service::cancel::Cancel;
use crate::solver::SolveError;
use bytes::Bytes;
use std::sync::Arc;
use std::time::Instant;

/// Runs `solver` on the blocking pool and makes its cacheable [`Answer`]. A panic becomes an
/// [`InternalError`] carrying the panic message (answered as a generic 500).
///
/// # Errors
/// The pool is closed, the task panicked or was cancelled, or the answer cannot be
/// serialized.
pub async fn solve_blocking<F>(engine: &Engine, solver: F) -> Result<Answer, InternalError>
where
    F: FnOnce() -> Result<ImpactResponse, SolveError> + Send + 'static,
{
    let permit = solver_permit(engine).await?;
    let metrics = engine.metrics_handle();
    let job = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        counted(&metrics, solver)
    });
    job.await.unwrap_or_else(|e| {
        // Not a panic (`counted` catches those): the runtime is shutting down.
        engine.metrics().solver_failed();
        Err(InternalError(format!("the solver task was cancelled: {e}")))
    })
}

/// [`solve_blocking`] for a computation known to be short: run at once on the calling async
/// worker, under a solver permit all the same. Handing a solve of about 100 µs to the blocking
/// pool and back costs two thread wake-ups and a cross-thread hand-off, of the order of the
/// solve itself (`docs/performance.md`).
///
/// # Errors
/// As [`solve_blocking`].
pub async fn solve_inline<F>(engine: &Engine, solver: F) -> Result<Answer, InternalError>
where
    F: FnOnce() -> Result<ImpactResponse, SolveError>,
{
    let _permit = solver_permit(engine).await?;
    counted(engine.metrics(), solver)
}

/// Runs `solver` where it is called, with its run, time and outcome counted, and makes its
/// answer; a panic becomes an [`InternalError`] carrying the panic message. Every solve of an
/// `/impact` answer (single, inline or not, and each item of a batch) goes through here.
///
/// # Errors
/// The solver panicked, or the answer cannot be serialized.
pub fn counted<F>(metrics: &Metrics, solver: F) -> Result<Answer, InternalError>
where
    F: FnOnce() -> Result<ImpactResponse, SolveError>,
{
    metrics.solver_started();
    let start = Instant::now();
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(solver)) {
        Ok(result) => {
            metrics.solver_finished(start.elapsed(), result.is_ok());
            answer_of(result)
        }
        Err(payload) => {
            metrics.solver_failed();
            Err(InternalError(format!(
                "the solver panicked: {}",
                panic_message(payload.as_ref())
            )))
        }
    }
}

async fn solver_permit(
    engine: &Engine,
) -> Result<tokio::sync::OwnedSemaphorePermit, InternalError> {
    engine
        .solver_permit()
        .await
        .map_err(|e| InternalError(format!("solver pool closed: {e}")))
}

/// The cacheable [`Answer`] of one solver result: the typed answer with its exact 200 body, or
/// the refusal's explanation.
///
/// # Errors
/// The answer cannot be serialized (a bug).
pub fn answer_of(result: Result<ImpactResponse, SolveError>) -> Result<Answer, InternalError> {
    match result {
        // Not a refusal of these parameters: nothing to cache.
        Err(SolveError::Cancelled) => Err(InternalError("the solve was cancelled".to_owned())),
        Ok(response) => response
            .to_json()
            .map(|body| {
                Answer::Solved(Arc::new(Solved {
                    response,
                    body: body.into(),
                }))
            })
            .map_err(|e| InternalError(format!("cannot serialize the answer: {e}"))),
        Err(refusal) => Ok(Answer::Refused(refusal.to_string().into())),
    }
}

/// The text of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(non-text panic payload)")
}

/// Runs `work` on the blocking pool under the solver concurrency limit and serializes its
/// answer as JSON; `what` names the work in the logs. `work` is given `cancel`, which is
/// cancelled if this future is dropped before the work is done (see
/// [`encoded_on_solver_pool`]).
pub async fn on_solver_pool<T, F>(
    engine: &Engine,
    what: &'static str,
    cancel: Cancel,
    work: F,
) -> Result<Bytes, Problem>
where
    T: serde::Serialize,
    F: FnOnce(&Cancel) -> Result<T, Problem> + Send + 'static,
{
    encoded_on_solver_pool(engine, what, cancel, move |cancel| {
        let answer = work(cancel)?;
        serde_json::to_vec(&answer).map(Bytes::from).map_err(|e| {
            tracing::error!(error = %e, what, "cannot serialize the answer");
            Problem::internal()
        })
    })
    .await
}

/// [`on_solver_pool`] for work that encodes its own answer (JSON, SVG, ...). When this future
/// is dropped unfinished (the request timed out, or the client went away), `cancel` is
/// cancelled: the work stops at its next check, and its permit comes back then.
pub async fn encoded_on_solver_pool<F>(
    engine: &Engine,
    what: &'static str,
    cancel: Cancel,
    work: F,
) -> Result<Bytes, Problem>
where
    F: FnOnce(&Cancel) -> Result<Bytes, Problem> + Send + 'static,
{
    let _cancel_on_drop = cancel.on_drop();
    let permit = engine.whole_request_permit().await.map_err(|e| {
        tracing::error!(error = %e, "solver pool closed");
        Problem::internal()
    })?;
    let job = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        work(&cancel)
    });
    job.await.map_err(|e| {
        tracing::error!(error = %e, what, "blocking task failed");
        Problem::internal()
    })?
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Settings;
    use crate::engine::metrics::{CacheGauges, LoadGauges};

    #[tokio::test]
    async fn a_panicking_solve_is_an_internal_error_and_counted() {
        let engine = Engine::new(&Settings::default());
        let result = solve_blocking(&engine, || panic!("solver bug")).await;
        assert_panic_is_counted(&engine, result, "solver bug");
    }

    #[tokio::test]
    async fn a_panicking_inline_solve_is_an_internal_error_and_counted() {
        let engine = Engine::new(&Settings::default());
        let result = solve_inline(&engine, || panic!("solver bug inline")).await;
        assert_panic_is_counted(&engine, result, "solver bug inline");
    }

    /// The panic's message is in the error, the failure counted once, and the permit came
    /// back: another solve can run at once.
    fn assert_panic_is_counted(
        engine: &Engine,
        result: Result<Answer, InternalError>,
        message: &str,
    ) {
        let error = result.unwrap_err();
        assert!(error.0.contains(message), "{error}");
        let text = engine
            .metrics()
            .render(CacheGauges::default(), LoadGauges::default());
        assert!(text.contains("head_impact_solver_failures_total 1"));
        assert_eq!(
            engine.solver_permits_free(),
            Settings::default().solver_concurrency()
        );
    }

    #[tokio::test]
    async fn a_solver_refusal_is_a_cached_answer_not_an_error() {
        let engine = Engine::new(&Settings::default());
        let answer = solve_blocking(&engine, || Err(SolveError::MultipleZero))
            .await
            .unwrap();
        let Answer::Refused(detail) = answer else {
            panic!("a refusal is an answer");
        };
        assert_eq!(detail.as_ref(), SolveError::MultipleZero.to_string());
    }
}
