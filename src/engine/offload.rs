//! Parsing off the async workers: a large body is parsed on the blocking pool, so that one
//! client's megabytes of JSON never hold up the workers that answer everyone else.

use crate::contract::Problem;
use bytes::Bytes;

/// Bodies larger than this are parsed on the blocking pool, not on an async worker.
const PARSE_INLINE_BYTES: usize = 64 * 1024;

/// Runs `parse` on `bytes`, on the blocking pool when the body is large.
///
/// # Errors
/// What `parse` returns, or an internal problem if the blocking task is lost.
pub async fn parse_off_the_workers<T, F>(bytes: Bytes, parse: F) -> Result<T, Problem>
where
    T: Send + 'static,
    F: FnOnce(&[u8]) -> Result<T, Problem> + Send + 'static,
{
    if bytes.len() <= PARSE_INLINE_BYTES {
        return parse(&bytes);
    }
    tokio::task::spawn_blocking(move || parse(&bytes))
        .await
        .map_err(|e| {
            tracing::error!(error = %e, "request parsing task failed");
            Problem::internal()
        })?
}
