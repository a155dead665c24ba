//! Latency histograms updated with atomics alone: one `fetch_add` per bucket hit and a
//! compare-and-swap on the sum, where `prometheus_client`'s histogram takes a mutex per
//! observation.

use prometheus_client::encoding::{EncodeMetric, MetricEncoder};
use prometheus_client::metrics::MetricType;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Upper bounds (s) of the latency histogram buckets, for requests and solves alike.
const BUCKETS: [f64; 19] = [
    1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 0.5,
    1.0, 2.5, 5.0, 10.0,
];

/// A latency histogram of [`BUCKETS`] updated with atomics alone.
///
/// Its count is the sum of its buckets, so `_count` and the `+Inf` bucket always agree; the sum
/// of a scrape may miss an observation whose bucket it already counts.
#[derive(Debug, Default)]
pub(crate) struct AtomicHistogram {
    /// Non-cumulative counts per bucket; the last slot is +Inf.
    counts: [AtomicU64; BUCKETS.len() + 1],
    /// The sum of the observations, as `f64` bits.
    sum_bits: AtomicU64,
}

impl AtomicHistogram {
    pub(crate) fn observe(&self, seconds: f64) {
        let slot = BUCKETS
            .iter()
            .position(|&b| seconds <= b)
            .unwrap_or(BUCKETS.len());
        self.counts[slot].fetch_add(1, Ordering::Relaxed);
        let _ = self
            .sum_bits
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |bits| {
                Some((f64::from_bits(bits) + seconds).to_bits())
            });
    }

    /// (upper bound, non-cumulative count) per bucket, +Inf last.
    pub(crate) fn buckets(&self) -> [(f64, u64); BUCKETS.len() + 1] {
        std::array::from_fn(|i| {
            let bound = BUCKETS.get(i).copied().unwrap_or(f64::INFINITY);
            (bound, self.counts[i].load(Ordering::Relaxed))
        })
    }

    pub(crate) fn count(&self) -> u64 {
        self.counts.iter().map(|c| c.load(Ordering::Relaxed)).sum()
    }

    pub(crate) fn encode_into(&self, mut encoder: MetricEncoder) -> Result<(), std::fmt::Error> {
        let buckets = self.buckets();
        let count = buckets.iter().map(|(_, n)| n).sum();
        let sum = f64::from_bits(self.sum_bits.load(Ordering::Relaxed));
        encoder.encode_histogram::<NoExemplar>(sum, count, &buckets, None)
    }
}

/// The label set of a histogram without exemplars (a type for `encode_histogram`).
type NoExemplar = [(&'static str, &'static str); 0];

/// The solver's histogram, shared by [`Metrics`] and its registry.
#[derive(Debug, Clone, Default)]
pub(crate) struct SharedHistogram(pub(crate) Arc<AtomicHistogram>);

impl EncodeMetric for SharedHistogram {
    fn encode(&self, encoder: MetricEncoder) -> Result<(), std::fmt::Error> {
        self.0.encode_into(encoder)
    }

    fn metric_type(&self) -> MetricType {
        MetricType::Histogram
    }
}
