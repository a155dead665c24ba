//! The response cache of POST /impact (shared by the items of /impact/batch and the points of
//! /impact/sweep), keyed on the validated computation. A cached answer keeps its typed form
//! beside its bytes, so SVG, CSV and sweeps never parse JSON the server wrote itself.
//!
//! Two tiers: this process's memory, then (when `cache.redis_url` is set) a Redis shared with
//! the other replicas ([`super::redis_tier`]). A lookup tries them in that order before it
//! solves; a Redis hit fills memory, and a solve is written to both.

use super::redis_tier::RedisTier;
use crate::contract::answer::ImpactResponse;
use crate::domain::{ImpactCase, OutputSpec};
use bytes::Bytes;
use moka::future::Cache;
use std::future::Future;
use std::hash::{BuildHasher, Hash, Hasher};
use std::sync::Arc;
use std::time::Duration;

/// What the solver said about one parameter set; both outcomes are deterministic and cached.
#[derive(Debug, Clone)]
pub enum Answer {
    /// The answer and its exact HTTP 200 body.
    Solved(Arc<Solved>),
    /// The solver declined (HTTP 422); its explanation.
    Refused(Arc<str>),
}

/// A solved computation: the typed answer and its serialization.
#[derive(Debug)]
pub struct Solved {
    /// The answer.
    pub response: ImpactResponse,
    /// `response` serialized: the exact HTTP 200 body of POST /impact.
    pub body: Bytes,
}

/// Which tier of the cache gave an answer, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tier {
    /// This process's memory.
    Memory,
    /// The Redis shared by the replicas.
    Redis,
    /// Neither: computed for this request (or not cacheable at all).
    Miss,
}

impl Tier {
    /// Whether the answer came from a cache.
    pub fn is_hit(self) -> bool {
        self != Tier::Miss
    }
}

/// Redis values larger than this are parsed on the blocking pool.
const PARSE_INLINE_BYTES: usize = 64 * 1024;
const TAG_SOLVED: u8 = b'S';
const TAG_REFUSED: u8 = b'R';

/// An answer as stored in Redis: a tag byte and the exact bytes it is served with, `S` and the
/// 200 body of POST /impact (parsed back into its typed form on a hit, for SVG, CSV and
/// sweeps), or `R` and the refusal's explanation.
fn encode(answer: &Answer) -> Vec<u8> {
    let (tag, bytes) = match answer {
        Answer::Solved(solved) => (TAG_SOLVED, solved.body.as_ref()),
        Answer::Refused(detail) => (TAG_REFUSED, detail.as_bytes()),
    };
    let mut value = Vec::with_capacity(1 + bytes.len());
    value.push(tag);
    value.extend_from_slice(bytes);
    value
}

/// The answer stored as `value`; `None` if it is not one this release wrote.
fn decode(value: Bytes) -> Option<Answer> {
    match *value.first()? {
        TAG_SOLVED => {
            let body = value.slice(1..);
            let response: ImpactResponse = serde_json::from_slice(&body).ok()?;
            Some(Answer::Solved(Arc::new(Solved { response, body })))
        }
        TAG_REFUSED => std::str::from_utf8(&value[1..])
            .ok()
            .map(|text| Answer::Refused(Arc::from(text))),
        _ => None,
    }
}

/// [`decode`], on the blocking pool for a large value.
async fn decode_off_the_workers(value: Bytes) -> Option<Answer> {
    if value.len() <= PARSE_INLINE_BYTES {
        return decode(value);
    }
    tokio::task::spawn_blocking(move || decode(value))
        .await
        .ok()
        .flatten()
}

/// The answer of a value Redis returned (counted as a hit, or as an error if unusable).
async fn redis_answer(redis: &RedisTier, value: Option<Bytes>) -> Option<Answer> {
    let answer = decode_off_the_workers(value?).await;
    redis.found(answer.is_some());
    answer
}

/// A failure to produce an [`Answer`] at all (a bug: a panic in the solver, ...).
#[derive(Debug, Clone, thiserror::Error)]
#[error("{0}")]
pub struct InternalError(pub String);

/// Bounded, weighed, optionally expiring cache with in-flight de-duplication.
#[derive(Clone)]
pub struct ResponseCache {
    cache: Cache<Hashed<Arc<ImpactCase>>, Answer, KeyHasher>,
    /// Small request bodies already parsed, by their exact bytes: a repeated body skips the
    /// JSON parse and validation (equal bytes always give the same request).
    bodies: Cache<Hashed<Bytes>, Arc<ImpactCase>, KeyHasher>,
    /// The seed of the keys' own hashes ([`Hashed`]).
    seed: KeyHasher,
    capacity: u64,
    /// Weight inserted since evictions were last applied ([`ResponseCache::insert`]).
    unapplied: Arc<std::sync::atomic::AtomicU64>,
    /// The shared tier behind memory, if configured.
    redis: Option<RedisTier>,
}

/// The hasher of both tiers' keys: foldhash, seeded at random per process (a key is made of
/// request numbers, so a predictable hash would let requests collide on purpose); hashing the
/// 21 or so words of a key with SipHash cost more than looking it up.
type KeyHasher = foldhash::fast::RandomState;

/// A key with its hash, computed once when the key is made.
///
/// moka's table hashes every key again whenever it grows or sheds the tombstones of evicted
/// entries, which under a stream of distinct requests is all the time: hashing each request's
/// key words (or a body's bytes) there, through a pointer to each, costs about 5 % of the
/// server's CPU. The table hashes this one word instead, held in the key itself.
#[derive(Debug, Clone)]
struct Hashed<K> {
    hash: u64,
    key: K,
}

impl<K: Hash> Hashed<K> {
    fn new(key: K, seed: &KeyHasher) -> Self {
        Self {
            hash: seed.hash_one(&key),
            key,
        }
    }
}

impl<K: PartialEq> PartialEq for Hashed<K> {
    fn eq(&self, other: &Self) -> bool {
        self.hash == other.hash && self.key == other.key
    }
}

impl<K: Eq> Eq for Hashed<K> {}

impl<K> Hash for Hashed<K> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash);
    }
}

/// Bodies up to this size are remembered by their bytes.
pub const REMEMBERED_BODY_BYTES: usize = 16 * 1024;

/// Bookkeeping of one entry beyond its key and body: moka's entry, deque nodes and hash table
/// slot, and the Arcs around them.
const ENTRY_BOOKKEEPING_BYTES: usize = 512;

/// What one entry costs the process, not just the bytes it holds: the body and the typed
/// answer (or the refusal text) and the key, times 2 for the heap the allocator cannot give
/// back while entries are evicted and replaced, plus bookkeeping. Measured with
/// `scripts/soak.sh` (docs/hardening.md): under eviction the resident set beyond what the same
/// load needs without a cache came to 1.8 x the bytes held (glibc; jemalloc and mimalloc did no
/// better), so weighing by length alone let the process grow to nearly twice `cache.max_bytes`.
fn weight(key: &ImpactCase, value: &Answer) -> u32 {
    let key_bytes = std::mem::size_of::<ImpactCase>()
        + match key.output() {
            OutputSpec::Times(times) => times.len() * std::mem::size_of::<f64>(),
            OutputSpec::Grid { .. } => 0,
        };
    let value_bytes = match value {
        Answer::Solved(solved) => {
            let response = &solved.response;
            solved.body.len()
                + std::mem::size_of::<Solved>()
                + response
                    .history
                    .as_ref()
                    .map_or(0, |h| h.time.len() + h.force.len())
                    * std::mem::size_of::<f64>()
                + response.poles.len() * 2 * std::mem::size_of::<f64>()
        }
        Answer::Refused(text) => text.len(),
    };
    let held = key_bytes + value_bytes;
    u32::try_from(2 * held + ENTRY_BOOKKEEPING_BYTES).unwrap_or(u32::MAX)
}

impl ResponseCache {
    /// A cache holding at most `max_bytes` (see `weight`), entries living at most `ttl`;
    /// a sixteenth of the budget goes to the parsed request bodies, the rest to the answers.
    pub fn new(max_bytes: u64, ttl: Option<Duration>) -> Self {
        let bodies_budget = max_bytes / 16;
        let mut builder = Cache::builder()
            .max_capacity(max_bytes - bodies_budget)
            .weigher(|k: &Hashed<Arc<ImpactCase>>, v: &Answer| weight(&k.key, v));
        let mut bodies = Cache::builder().max_capacity(bodies_budget).weigher(
            |body: &Hashed<Bytes>, key: &Arc<ImpactCase>| {
                let body = body.key.len();
                u32::try_from(body + weight(key, &Answer::Refused(Arc::from(""))) as usize)
                    .unwrap_or(u32::MAX)
            },
        );
        if let Some(ttl) = ttl {
            builder = builder.time_to_live(ttl);
            bodies = bodies.time_to_live(ttl);
        }
        Self {
            cache: builder.build_with_hasher(KeyHasher::default()),
            bodies: bodies.build_with_hasher(KeyHasher::default()),
            seed: KeyHasher::default(),
            capacity: max_bytes,
            unapplied: Arc::default(),
            redis: None,
        }
    }

    /// The same cache with `redis` behind memory.
    pub fn with_redis(self, redis: Option<RedisTier>) -> Self {
        Self { redis, ..self }
    }

    /// The request these exact bytes were parsed into before, if remembered.
    pub async fn parsed(&self, body: &Bytes) -> Option<Arc<ImpactCase>> {
        if body.len() > REMEMBERED_BODY_BYTES {
            return None;
        }
        self.bodies
            .get(&Hashed::new(body.clone(), &self.seed))
            .await
    }

    /// Remembers that `body` parses into `request` (small bodies only).
    pub async fn remember(&self, body: Bytes, request: Arc<ImpactCase>) {
        if body.len() <= REMEMBERED_BODY_BYTES {
            // A copy: the body may be a slice of the connection's read buffer, which it would
            // keep alive whole.
            let body = Hashed::new(Bytes::copy_from_slice(&body), &self.seed);
            self.bodies.insert(body, request).await;
        }
    }

    /// The cached answer for `key` and the tier it came from (memory, then Redis), or the
    /// answer of `compute`, which runs once however many callers ask for the same key at the
    /// same time (the others wait for it, the Redis lookup included; they are reported as
    /// misses). A Redis hit fills memory; a computed answer is written to Redis without
    /// waiting. Failures are not cached.
    ///
    /// # Errors
    /// The [`InternalError`] of `compute`, shared by every waiting caller.
    pub async fn get_or_compute<F>(
        &self,
        key: Arc<ImpactCase>,
        compute: F,
    ) -> Result<(Answer, Tier), Arc<InternalError>>
    where
        F: Future<Output = Result<Answer, InternalError>>,
    {
        let key = Hashed::new(key, &self.seed);
        if let Some(answer) = self.cache.get(&key).await {
            return Ok((answer, Tier::Memory));
        }
        let from_redis = std::sync::atomic::AtomicBool::new(false);
        let lookup_key = key.key.clone();
        let entry = self
            .cache
            .entry(key)
            .or_try_insert_with(async {
                if let Some(redis) = &self.redis {
                    if let Some(answer) = redis_answer(redis, redis.get(&lookup_key).await).await {
                        from_redis.store(true, std::sync::atomic::Ordering::Relaxed);
                        return Ok(answer);
                    }
                }
                let answer = compute.await?;
                if let Some(redis) = &self.redis {
                    redis.put(&lookup_key, || encode(&answer));
                }
                Ok(answer)
            })
            .await?;
        let tier = if from_redis.load(std::sync::atomic::Ordering::Relaxed) {
            Tier::Redis
        } else {
            Tier::Miss
        };
        Ok((entry.into_value(), tier))
    }

    /// The cached answers of `keys`, in order, each with its tier (memory, then Redis for
    /// the keys memory has not), without computing or waiting for a computation in flight.
    /// Redis hits fill memory.
    pub async fn get_many(&self, keys: &[Arc<ImpactCase>]) -> Vec<Option<(Answer, Tier)>> {
        let mut found = Vec::with_capacity(keys.len());
        for key in keys {
            let key = Hashed::new(key.clone(), &self.seed);
            found.push(self.cache.get(&key).await.map(|a| (a, Tier::Memory)));
        }
        let Some(redis) = &self.redis else {
            return found;
        };
        let missing: Vec<usize> = (0..keys.len()).filter(|&i| found[i].is_none()).collect();
        if missing.is_empty() {
            return found;
        }
        let cases: Vec<&ImpactCase> = missing.iter().map(|&i| keys[i].as_ref()).collect();
        for (i, value) in missing.into_iter().zip(redis.get_many(&cases).await) {
            if let Some(answer) = redis_answer(redis, value).await {
                let key = Hashed::new(keys[i].clone(), &self.seed);
                self.cache.insert(key, answer.clone()).await;
                found[i] = Some((answer, Tier::Redis));
            }
        }
        found
    }

    /// Stores `answer` for `key` (for callers that computed it themselves, such as a batch),
    /// in memory and, without waiting, in Redis.
    ///
    /// moka applies evictions in batches, on its own schedule (every few hundred
    /// milliseconds): answers of 65,536 samples (2.6 MB) inserted at a few hundred a second
    /// grew the process by hundreds of MiB above the budget between two batches. So once the
    /// weight inserted since the last batch reaches an eighth of the budget, the insert applies
    /// the evictions itself.
    pub async fn insert(&self, key: Arc<ImpactCase>, answer: Answer) {
        use std::sync::atomic::Ordering;
        if let Some(redis) = &self.redis {
            redis.put(&key, || encode(&answer));
        }
        let weighed = u64::from(weight(&key, &answer));
        self.cache
            .insert(Hashed::new(key, &self.seed), answer)
            .await;
        let unapplied = self.unapplied.fetch_add(weighed, Ordering::Relaxed) + weighed;
        if unapplied >= self.capacity / 8 {
            self.unapplied.store(0, Ordering::Relaxed);
            self.cache.run_pending_tasks().await;
        }
    }

    /// Entries, weighted size and capacity, after applying pending evictions.
    pub async fn gauges(&self) -> super::metrics::CacheGauges {
        self.cache.run_pending_tasks().await;
        super::metrics::CacheGauges {
            entries: self.cache.entry_count(),
            weighted_bytes: self.cache.weighted_size(),
            capacity_bytes: self.capacity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::Request;
    use crate::contract::{Contract, ImpactRequest, Limits};

    /// Case 0 of the reference file.
    fn reference_case() -> ImpactCase {
        let cases: serde_json::Value =
            serde_json::from_str(include_str!("../../tests/data/impact_cases.json")).unwrap();
        let body = cases["cases"][0]["request"].to_string();
        let contract = Contract::new(Limits::default());
        ImpactRequest::from_json_slice(body.as_bytes(), &contract.validator).unwrap()
    }

    #[test]
    fn equal_requests_made_apart_are_one_key_and_other_requests_another() {
        let seed = KeyHasher::default();
        let one = Hashed::new(Arc::new(reference_case()), &seed);
        let again = Hashed::new(Arc::new(reference_case()), &seed);
        assert!(!Arc::ptr_eq(&one.key, &again.key));
        assert_eq!(one, again);
        let table = KeyHasher::default();
        assert_eq!(table.hash_one(&one), table.hash_one(&again));
        let other = Hashed::new(Arc::new(reference_case().with_sensitivities(true)), &seed);
        assert_ne!(one, other);
        assert_ne!(one.hash, other.hash);
    }

    #[tokio::test]
    async fn an_answer_is_found_again_by_an_equal_request_and_its_body_by_equal_bytes() {
        let cache = ResponseCache::new(1 << 20, None);
        let request = Arc::new(reference_case());
        let computed = cache
            .get_or_compute(request.clone(), async {
                Ok(Answer::Refused(Arc::from("for the test")))
            })
            .await
            .unwrap();
        assert!(matches!(computed.1, Tier::Miss));
        let again = cache
            .get_or_compute(Arc::new(reference_case()), async {
                Err(InternalError("must not be computed twice".into()))
            })
            .await
            .unwrap();
        assert!(matches!(again, (Answer::Refused(_), Tier::Memory)));
        let body = Bytes::from_static(b"{\"the\": \"body\"}");
        assert!(cache.parsed(&body).await.is_none());
        cache.remember(body.clone(), request.clone()).await;
        let found = cache.parsed(&Bytes::copy_from_slice(&body)).await.unwrap();
        assert_eq!(*found, *request);
    }

    #[test]
    fn a_stored_answer_decodes_to_the_same_bytes_and_typed_answer() {
        let request = reference_case();
        let response = crate::service::impact(&request).unwrap();
        let body = Bytes::from(serde_json::to_vec(&response).unwrap());
        let stored = encode(&Answer::Solved(Arc::new(Solved {
            response: response.clone(),
            body: body.clone(),
        })));
        match decode(stored.into()) {
            Some(Answer::Solved(solved)) => {
                assert_eq!(solved.body, body);
                assert_eq!(solved.response, response);
            }
            other => panic!("{other:?}"),
        }
        match decode(encode(&Answer::Refused(Arc::from("no root"))).into()) {
            Some(Answer::Refused(text)) => assert_eq!(&*text, "no root"),
            other => panic!("{other:?}"),
        }
        assert!(decode(Bytes::from_static(b"Snot json")).is_none());
        assert!(decode(Bytes::new()).is_none());
        assert!(decode(Bytes::from_static(b"X{}")).is_none());
    }
}
