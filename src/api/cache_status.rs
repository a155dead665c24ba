//! The RFC 9211 `Cache-Status` header of the answers that go through the response cache.

use crate::engine::Tier;
use axum::http::HeaderValue;
use axum::response::Response;

/// Name of the RFC 9211 header on every answer that went through the cache.
pub const CACHE_STATUS: &str = "cache-status";
/// `Cache-Status` of an answer served from this process's memory.
pub const CACHE_HIT_MEMORY: &str = "head-impact; hit; detail=memory";
/// `Cache-Status` of an answer served from the Redis shared by the replicas.
pub const CACHE_HIT_REDIS: &str = "head-impact; hit; detail=redis";
/// `Cache-Status` of an answer computed for this request (or not cacheable at all).
pub const CACHE_MISS: &str = "head-impact; fwd=miss";

/// Sets `Cache-Status` on an answer.
pub fn with_cache_status(mut response: Response, tier: Tier) -> Response {
    let value = match tier {
        Tier::Memory => CACHE_HIT_MEMORY,
        Tier::Redis => CACHE_HIT_REDIS,
        Tier::Miss => CACHE_MISS,
    };
    response
        .headers_mut()
        .insert(CACHE_STATUS, HeaderValue::from_static(value));
    response
}
