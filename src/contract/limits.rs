//! The size limits of requests, set by the configuration, and where they enter the schemas:
//! the document a server publishes states the bounds it enforces.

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
        }
    }
}

impl Limits {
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
