//! One `/impact` computation through the response cache: the body's bytes looked up as they
//! came (a repeated body is not parsed again), else parsed and validated, then the validated
//! case looked up, else solved under a solver permit and cached.

use super::cache::{Answer, Tier};
use super::core::Engine;
use super::offload::parse_off_the_workers;
use super::permits::{solve_blocking, solve_inline};
use crate::contract::Request;
use crate::contract::{ImpactRequest, Problem};
use crate::domain::ImpactCase;
use bytes::Bytes;
use std::sync::Arc;

/// Most output times of a computation solved on the calling async worker rather than on the
/// blocking pool. Up to here (without sensitivities) a solve takes about 100 µs on the
/// reference cases, of the order of what a hand-off to the pool and back costs; a worker then
/// waits at most one such solve. Larger work keeps the workers free for the others.
const INLINE_MAX_TIMES: usize = 1024;

/// The answer of the `/impact` request `body` and the cache tier that gave it.
///
/// # Errors
/// The request's problem (invalid JSON, a contract violation), or an internal problem if the
/// solve failed.
pub async fn answer(engine: &Engine, body: Bytes) -> Result<(Answer, Tier), Problem> {
    let cache = engine.cache();
    let key = match cache.parsed(&body).await {
        Some(key) => key,
        None => {
            let parser = engine.clone();
            let parsed = parse_off_the_workers(body.clone(), move |body| {
                ImpactRequest::from_json_slice(body, &parser.contract().validator)
                    .map_err(Problem::from)
            })
            .await?;
            let key = Arc::new(parsed);
            cache.remember(body, key.clone()).await;
            key
        }
    };
    let solver_key = key.clone();
    let solve = async move {
        if is_short(&solver_key) {
            solve_inline(engine, || crate::service::impact(&solver_key)).await
        } else {
            solve_blocking(engine, move || crate::service::impact(&solver_key)).await
        }
    };
    let (answer, tier) = cache.get_or_compute(key, solve).await.map_err(|e| {
        tracing::error!(error = %e, "solve failed");
        Problem::internal()
    })?;
    if tier.is_hit() {
        engine.metrics().cache_hit();
    } else {
        engine.metrics().cache_miss();
    }
    Ok((answer, tier))
}

/// Whether `case` is short enough to solve inline ([`INLINE_MAX_TIMES`]).
fn is_short(case: &ImpactCase) -> bool {
    !case.sensitivities() && case.output().times_count() <= INLINE_MAX_TIMES
}
