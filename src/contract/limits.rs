//! The size limits of requests, set by the configuration, and where they enter the schemas:
//! the document a server publishes states the bounds it enforces.

use super::answer::answer_bytes_bound;
use crate::domain::{FieldError, ImpactCase};
use serde_json::{Map, Value};

/// Size limits of one request (`[limits]` of the configuration).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest `output.samples`, and most samples of a POST /severity record.
    pub max_samples: usize,
    /// Largest number of entries of `output.times`.
    pub max_times: usize,
    /// Most requests of one POST /impact/batch.
    pub max_batch: usize,
    /// Most points of one POST /impact/sweep or /root-locus range.
    pub max_sweep_points: usize,
    /// Most samples of one POST /impact/uncertainty.
    pub max_uncertainty_samples: usize,
    /// Most bytes of an answer built whole (a batch's JSON array, a sweep), weighed before it
    /// is computed by [`crate::contract::answer::answer_bytes_bound`] of each item.
    pub max_answer_bytes: usize,
}

impl Default for Limits {
    /// The defaults of `config/default.toml` (a test of the configuration checks they agree).
    fn default() -> Self {
        Self {
            max_samples: 65_536,
            max_times: 65_536,
            max_batch: 1000,
            max_sweep_points: 1000,
            max_uncertainty_samples: 20_000,
            max_answer_bytes: 64 * 1024 * 1024,
        }
    }
}

impl Limits {
    /// The bytes the whole answer of `cases` may take (the sum of their
    /// [`answer_bytes_bound`]s), if it is within `max_answer_bytes`.
    ///
    /// # Errors
    /// One error on each of `fields` (the fields that make the answer large: the number of
    /// items and their samples), saying how large the answer would be and how to ask for less.
    pub fn whole_answer<'a>(
        &self,
        cases: impl IntoIterator<Item = &'a ImpactCase>,
        fields: &[&str],
    ) -> Result<usize, Vec<FieldError>> {
        let (mut bytes, mut items, mut most_samples) = (0usize, 0usize, 0usize);
        for case in cases {
            bytes = bytes.saturating_add(answer_bytes_bound(case));
            items += 1;
            most_samples = most_samples.max(case.output().times_count());
        }
        if bytes <= self.max_answer_bytes {
            return Ok(bytes);
        }
        let message = format!(
            "the answer would take up to {bytes} bytes ({items} items of up to {most_samples} history samples, about {} bytes each); at most limits.max_answer_bytes = {} are answered whole: ask for fewer items or samples, or for the answer as application/x-ndjson (POST /impact/batch/ndjson), which is sent line by line",
            bytes / items.max(1),
            self.max_answer_bytes
        );
        Err(fields
            .iter()
            .map(|field| FieldError::new(*field, message.clone()))
            .collect())
    }

    /// Writes these limits into `schemas` (`components.schemas`): each is a (component,
    /// property, keyword) whose value the configuration decides.
    pub fn apply(&self, schemas: &mut Map<String, Value>) {
        let bounds: [(&str, &str, &str, usize); 12] = [
            ("OutputGrid", "samples", "maximum", self.max_samples),
            ("OutputTimes", "times", "maxItems", self.max_times),
            ("MeasuredArrays", "time", "maxItems", self.max_times),
            ("MeasuredArrays", "force", "maxItems", self.max_times),
            ("AccelerationPulse", "time", "maxItems", self.max_samples),
            (
                "AccelerationPulse",
                "acceleration",
                "maxItems",
                self.max_samples,
            ),
            ("ForcePulse", "time", "maxItems", self.max_samples),
            ("ForcePulse", "force", "maxItems", self.max_samples),
            ("SweepValues", "values", "maxItems", self.max_sweep_points),
            ("SweepRange", "points", "maximum", self.max_sweep_points),
            ("LocusRange", "points", "maximum", self.max_sweep_points),
            (
                "UncertaintyRequest",
                "samples",
                "maximum",
                self.max_uncertainty_samples,
            ),
        ];
        for (component, property, keyword, limit) in bounds {
            let slot = schemas
                .get_mut(component)
                .and_then(|c| c.get_mut("properties"))
                .and_then(|p| p.get_mut(property))
                .and_then(Value::as_object_mut)
                .unwrap_or_else(|| panic!("the contract has no {component}.{property}"));
            slot.insert(keyword.to_owned(), Value::from(limit));
        }
        if let Some(batch) = schemas
            .get_mut("BatchRequest")
            .and_then(Value::as_object_mut)
        {
            batch.insert("maxItems".to_owned(), Value::from(self.max_batch));
        }
    }
}
