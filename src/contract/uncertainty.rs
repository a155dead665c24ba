//! The `POST /impact/uncertainty` request and answer: a base `/impact` request, a distribution
//! for each of some of its numeric fields, how many samples and the seed; the statistics of
//! the summary figures over the samples and which field drives each of them.
//!
//! The request is judged here as a sweep is (its own rules and the base's faults on fields it
//! does not vary); drawing the samples, which needs the distributions' quantile functions, is
//! [`crate::service::uncertainty`]'s.

use super::check::Validator;
use super::fields::{numeric_field_schemas, NumericField};
use super::impact::{optional_count, touches, typed, ImpactRequest};
use super::request::Request;
use crate::domain::{FieldError, Num};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// A POST /impact/uncertainty request: the base /impact request, the distribution of each
/// varied field, the number of samples and the seed. Unknown fields are rejected (422).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "base": {
        "head": {
            "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
            "poisson_ratio": 0.22, "velocity": 0.0
        },
        "impactor": {
            "radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6500000000.0,
            "poisson_ratio": 0.22, "velocity": 3.0
        },
        "contact": {
            "radius": 0.012, "e0": 5025000000.0, "e_inf": 5690000000.0, "gamma": 0.6, "tau_eps": 1e-06
        }
    },
    "vary": {
        "contact.gamma": {"normal": {"mean": 0.6, "sd": 0.05}},
        "contact.tau_eps": {"lognormal": {"median": 1e-6, "gsd": 1.5}},
        "impactor.velocity": {"uniform": {"min": 3, "max": 5}}
    },
    "samples": 100,
    "seed": 7
}))]
pub struct UncertaintyRequest {
    /// The /impact request every sample starts from (its `head_mass` applies to every
    /// sample; its `output` is checked but each sample is solved with the default output,
    /// since no reported figure depends on it). Its own values of the varied fields are
    /// ignored and may be absent. Range: a valid /impact request once the varied fields are
    /// set; a fault on another field is a 422 naming `base.<field>`.
    #[schema(value_type = ImpactRequest)]
    pub base: Map<String, Value>,
    /// The distribution of each varied field, keyed by its JSON path in the base (no unit;
    /// each distribution is in its field's unit). Range: 1 or more of the numeric fields of
    /// an /impact request but `output.*`, as listed; a draw outside the field's range comes
    /// from the distribution truncated to that range.
    #[schema(value_type = Object)]
    pub vary: Map<String, Value>,
    /// Number of samples, a dimensionless count (1). Range: integer from 2 to
    /// limits.max_uncertainty_samples.
    #[serde(deserialize_with = "super::impact::count")]
    #[schema(minimum = 2, example = 100)]
    pub samples: u64,
    /// Seed of the random generator, a dimensionless integer (1): the same request with the
    /// same seed draws the same samples and answers the same bytes. Range: integer from 0 to
    /// 4294967295 (exact in every JSON client); default 0.
    #[serde(
        default,
        deserialize_with = "optional_count",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(minimum = 0, maximum = 4294967295u64, example = 7)]
    pub seed: Option<u64>,
    /// The sensitivity measures besides the statistics, no unit: `rank_correlation`
    /// (default: Spearman's correlations over a Latin hypercube of `samples` draws) or `sobol`
    /// (those and Sobol' first-order and total indices, from a Saltelli design of blocks of
    /// d + 2 evaluations for d varied fields: `samples` is the evaluation budget, and
    /// floor(samples / (d + 2)) blocks are drawn). Range: one of the two; with `sobol`,
    /// `samples` at least 2 (d + 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indices: Option<Indices>,
}

/// The sensitivity measures of an uncertainty request.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Indices {
    /// Spearman's rank correlations only.
    #[default]
    RankCorrelation,
    /// Rank correlations and Sobol' first-order and total indices.
    Sobol,
}

/// The distribution of one varied field, in that field's unit: exactly one of `normal`,
/// `lognormal` or `uniform`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Distribution {
    /// A normal distribution.
    Normal(NormalDistribution),
    /// A lognormal distribution.
    Lognormal(LognormalDistribution),
    /// A uniform distribution.
    Uniform(UniformDistribution),
}

/// A normal distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "NormalDistribution")]
pub struct NormalDistribution {
    /// Its parameters.
    pub normal: NormalParameters,
}

/// The mean and standard deviation of a normal distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NormalParameters {
    /// Mean (the varied field's unit). Range: finite.
    #[schema(example = 0.6)]
    pub mean: f64,
    /// Standard deviation (the varied field's unit). Range: sd > 0.
    #[schema(exclusive_minimum = 0.0, example = 0.05)]
    pub sd: f64,
}

/// A lognormal distribution: ln x is normal with mean ln(median) and standard deviation
/// ln(gsd).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "LognormalDistribution")]
pub struct LognormalDistribution {
    /// Its parameters.
    pub lognormal: LognormalParameters,
}

/// The median and geometric standard deviation of a lognormal distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LognormalParameters {
    /// Median (the varied field's unit). Range: median > 0.
    #[schema(exclusive_minimum = 0.0, example = 1e-6)]
    pub median: f64,
    /// Geometric standard deviation, a dimensionless factor (1). Range: gsd > 1.
    #[schema(exclusive_minimum = 1.0, example = 1.5)]
    pub gsd: f64,
}

/// A uniform distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(title = "UniformDistribution")]
pub struct UniformDistribution {
    /// Its parameters.
    pub uniform: UniformParameters,
}

/// The ends of a uniform distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UniformParameters {
    /// Lower end (the varied field's unit). Range: finite.
    #[schema(example = 3.0)]
    pub min: f64,
    /// Upper end (the varied field's unit). Range: max > min.
    #[schema(example = 5.0)]
    pub max: f64,
}

/// One varied field of a validated request.
#[derive(Debug, Clone, PartialEq)]
pub struct VariedField {
    /// The field as the schema states it: path, unit, bounds.
    pub field: NumericField,
    /// Its distribution.
    pub distribution: Distribution,
}

/// A validated uncertainty request: the base, the varied fields in the order given, the
/// number of samples and the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyCase {
    /// The base /impact request (a JSON object).
    pub base: Map<String, Value>,
    /// The varied fields, in the order of `vary`.
    pub varied: Vec<VariedField>,
    /// Number of samples (>= 2).
    pub samples: usize,
    /// The seed (0 if absent).
    pub seed: u32,
    /// The sensitivity measures asked for.
    pub indices: Indices,
}

impl UncertaintyCase {
    /// The evaluations of one block of the Saltelli design: A, the d rows A with one column of
    /// B, and B.
    pub fn block_len(&self) -> usize {
        self.varied.len() + 2
    }
}

impl UncertaintyRequest {
    /// Validates a parsed JSON value; see [`UncertaintyRequest::from_json_slice`].
    ///
    /// # Errors
    /// Every violated rule of the request, each naming its field.
    pub fn validate(
        value: &Value,
        validator: &Validator,
    ) -> Result<UncertaintyCase, Vec<FieldError>> {
        let mut errors = validator.check("UncertaintyRequest", value, "");
        // The base is judged sample by sample, with the drawn values in it.
        errors.retain(|e| !e.field.starts_with("base.") && !e.field.starts_with("base["));
        distribution_rules(value, &mut errors);
        if !errors.is_empty() {
            return Err(errors);
        }
        let request: UncertaintyRequest = typed(value, "").map_err(|e| vec![e])?;
        let fields = numeric_field_schemas(validator);
        let mut varied = Vec::with_capacity(request.vary.len());
        for (path, distribution) in &request.vary {
            let field = fields
                .iter()
                .find(|f| f.path == *path)
                .cloned()
                .ok_or_else(|| vec![FieldError::new(format!("vary.{path}"), "unknown field")])?;
            let distribution: Distribution =
                typed(distribution, &format!("vary.{path}")).map_err(|e| vec![e])?;
            varied.push(VariedField {
                field,
                distribution,
            });
        }
        let case = UncertaintyCase {
            base: request.base,
            varied,
            samples: request.samples as usize,
            seed: request.seed.unwrap_or(0) as u32,
            indices: request.indices.unwrap_or_default(),
        };
        let least = 2 * case.block_len();
        if case.indices == Indices::Sobol && case.samples < least {
            return Err(vec![FieldError::new(
                "samples",
                format!(
                    "must be at least {least} with indices \"sobol\" and {} varied field(s) \
                     (2 blocks of d + 2 = {} evaluations), got {}",
                    case.varied.len(),
                    case.block_len(),
                    case.samples
                ),
            )]);
        }
        Ok(case)
    }
}

/// The rules JSON Schema (as the validator reads it) does not state: `vary` names at least one
/// field, and a uniform distribution's max exceeds its min.
fn distribution_rules(value: &Value, errors: &mut Vec<FieldError>) {
    let Some(vary) = value.get("vary").and_then(Value::as_object) else {
        return;
    };
    if vary.is_empty() && !touches(errors, "vary") {
        errors.push(FieldError::new(
            "vary",
            "must name at least one numeric field of the base",
        ));
    }
    for (path, distribution) in vary {
        let at = format!("vary.{path}.uniform");
        let Some(uniform) = distribution.get("uniform") else {
            continue;
        };
        let number = |name: &str| {
            (!touches(errors, &format!("{at}.{name}")))
                .then(|| uniform.get(name).and_then(Value::as_f64))
                .flatten()
        };
        if let (Some(min), Some(max)) = (number("min"), number("max")) {
            if max <= min {
                errors.push(FieldError::new(
                    format!("{at}.max"),
                    format!(
                        "must be greater than {at}.min = {}, got {}",
                        Num(min),
                        Num(max)
                    ),
                ));
            }
        }
    }
}

/// The statistics of one output over the samples that have it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct OutputStatistics {
    /// The output's unit (`N`, `s`, `N s`, `1`).
    #[schema(example = "N")]
    pub unit: String,
    /// Number of samples the statistics are over, a count (1): the solved samples
    /// (`contact_duration`: those whose contact ended). Range: 0 to `samples`.
    #[schema(minimum = 0, example = 2000)]
    pub count: usize,
    /// Sample mean (the output's unit); `null` when count is 0.
    #[schema(example = 10632.7)]
    pub mean: Option<f64>,
    /// Sample standard deviation, with n - 1 (the output's unit); `null` when count < 2.
    #[schema(example = 1500.0)]
    pub sd: Option<f64>,
    /// Monte Carlo standard error of the mean, sd / sqrt(count) (the output's unit); `null`
    /// when count < 2. For a Latin hypercube it is an upper bound.
    #[schema(example = 33.5)]
    pub standard_error: Option<f64>,
    /// The 5th, 25th, 50th, 75th and 95th percentiles (the output's unit), linear between
    /// order statistics (type 7); empty when count is 0.
    #[schema(example = json!([8400.0, 9600.0, 10600.0, 11700.0, 13100.0]))]
    pub percentiles: Vec<f64>,
    /// Spearman's rank correlation (1, from -1 to 1) of each varied field, keyed by its path
    /// in the order of `vary`, with this output over the same samples; `null` when either
    /// is constant or count < 2.
    #[schema(value_type = HashMap<String, Option<f64>>, example = json!({"contact.gamma": -0.31, "impactor.velocity": 0.93}))]
    pub rank_correlation: Map<String, Value>,
    /// Sobol' indices of this output; present only with `indices: "sobol"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sobol: Option<SobolAnalysis>,
}

/// The Sobol' indices of one output over the blocks of a Saltelli design.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SobolAnalysis {
    /// Blocks the indices are over, a count (1): those whose d + 2 evaluations all have the
    /// output. Range: 0 to floor(samples / (d + 2)).
    #[schema(minimum = 0, example = 400)]
    pub blocks: usize,
    /// The indices of each varied field, keyed by its path in the order of `vary`.
    #[schema(value_type = HashMap<String, SobolIndices>)]
    pub indices: Map<String, Value>,
}

/// The first-order and total Sobol' indices of one field for one output (each a share of the
/// output's variance); each is `null` when the output is constant over the blocks or fewer
/// than 2 blocks have it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SobolIndices {
    /// First-order index S_i: the share of the variance the field causes alone (Saltelli et
    /// al. 2010 estimator).
    pub first_order: Option<SobolIndex>,
    /// Total index S_Ti: the share the field causes alone and through its interactions
    /// (Jansen's estimator); at least `first_order` up to sampling error.
    pub total: Option<SobolIndex>,
}

/// One Sobol' index and its 95 % confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SobolIndex {
    /// The estimate (1). Range: about 0 to 1 (an estimate may fall outside).
    #[schema(example = 0.31)]
    pub value: f64,
    /// 95 % confidence interval ([low, high], 1): the estimate plus or minus 1.96 standard
    /// deviations of its bootstrap over the blocks; `null` if that is not finite.
    #[schema(example = json!([0.27, 0.35]))]
    pub interval_95: Option<[f64; 2]>,
}

/// The answer of POST /impact/uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({
    "samples": 2000, "seed": 7, "solved": 2000, "failed": 0, "contact_not_ended": 0,
    "truncated": {"contact.gamma": 0, "contact.tau_eps": 0, "impactor.velocity": 0},
    "redrawn": 0,
    "outputs": {"peak_force": {"unit": "N", "count": 2000, "mean": 14100.0, "sd": 2400.0,
        "standard_error": 54.0, "percentiles": [10300.0, 12100.0, 14000.0, 16000.0, 18100.0],
        "rank_correlation": {"contact.gamma": -0.05, "contact.tau_eps": 0.02,
            "impactor.velocity": 0.99}}}
}))]
pub struct UncertaintyResponse {
    /// Number of samples drawn, a count (1): as asked, or with `indices: "sobol"` the
    /// evaluations of the whole blocks that fit in it.
    #[schema(example = 2000)]
    pub samples: usize,
    /// The seed used, a dimensionless integer (1). Range: 0 to 4294967295.
    #[schema(value_type = u64, minimum = 0, maximum = 4294967295u64, example = 7)]
    pub seed: u32,
    /// Samples with an answer, a count (1).
    #[schema(example = 2000)]
    pub solved: usize,
    /// Samples without one, a count (1): the solver refused them, or no valid draw was found
    /// for them (see `redrawn`).
    #[schema(example = 0)]
    pub failed: usize,
    /// Solved samples whose contact did not end within the horizon, a count (1); their
    /// `contact_duration` is left out of its statistics.
    #[schema(example = 0)]
    pub contact_not_ended: usize,
    /// For each varied field, a count (1) of the samples the untruncated distribution would
    /// have put outside the field's range; those were drawn from the distribution truncated
    /// to the range instead (same stratum of the hypercube).
    #[schema(value_type = HashMap<String, usize>, example = json!({"contact.gamma": 3}))]
    pub truncated: Map<String, Value>,
    /// Samples whose draw broke a rule between fields (e0 <= e_inf, thickness < radius, the
    /// bodies approach, ...) and were drawn again, a count (1).
    #[schema(example = 0)]
    pub redrawn: usize,
    /// The statistics of each output.
    pub outputs: UncertaintyOutputs,
}

/// The statistics of each summary figure of the /impact answer over the samples.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct UncertaintyOutputs {
    /// Of `peak_force` (N).
    pub peak_force: OutputStatistics,
    /// Of `time_of_peak` (s).
    pub time_of_peak: OutputStatistics,
    /// Of `contact_duration` (s), over the samples whose contact ended.
    pub contact_duration: OutputStatistics,
    /// Of `impulse` (N s).
    pub impulse: OutputStatistics,
    /// Of `severity.rigid_head_acceleration.hic15.value` (1).
    pub hic15: OutputStatistics,
    /// Of each probability of each risk curve of `severity.rigid_head_acceleration.risk`,
    /// in its order.
    pub risk: Vec<RiskStatistics>,
}

/// The statistics of one probability of one risk curve.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RiskStatistics {
    /// Name of the curve, as in the /impact answer.
    #[schema(example = "Prasad-Mertz logistic")]
    pub name: String,
    /// The injury level ("AISn+", as "AIS3+").
    #[schema(example = "AIS3+")]
    pub level: String,
    /// Of the probability (1, a fraction from 0 to 1).
    pub probability: OutputStatistics,
}

impl Request for UncertaintyRequest {
    type Case = UncertaintyCase;

    fn from_value(value: Value, validator: &Validator) -> Result<UncertaintyCase, Vec<FieldError>> {
        UncertaintyRequest::validate(&value, validator)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn base() -> Value {
        json!({
            "head": {"radius": 0.08, "thickness": 0.007, "density": 1900, "youngs_modulus": 6.5e9,
                     "poisson_ratio": 0.22, "velocity": 0.0},
            "impactor": {"radius": 0.08, "thickness": 0.007, "density": 1900,
                         "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 3.0},
            "contact": {"radius": 0.012, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.6,
                        "tau_eps": 1e-6}
        })
    }

    fn parse(body: Value) -> Result<UncertaintyCase, Vec<FieldError>> {
        UncertaintyRequest::validate(
            &body,
            &crate::contract::Contract::new(crate::contract::Limits::default()).validator,
        )
    }

    #[test]
    fn a_valid_request_keeps_the_order_of_vary_and_the_field_bounds() {
        let case = parse(json!({"base": base(), "samples": 10, "vary": {
            "impactor.velocity": {"uniform": {"min": 3, "max": 5}},
            "contact.gamma": {"normal": {"mean": 0.6, "sd": 0.05}}}}))
        .unwrap();
        assert_eq!(case.seed, 0);
        assert_eq!(case.samples, 10);
        let paths: Vec<&str> = case.varied.iter().map(|v| v.field.path.as_str()).collect();
        assert_eq!(paths, ["impactor.velocity", "contact.gamma"]);
        let gamma = &case.varied[1].field;
        assert_eq!((gamma.lower, gamma.upper), (Some(0.0), Some(1.0)));
        assert_eq!(case.varied[0].field.unit, "m/s");
    }

    #[test]
    fn rules_name_their_fields() {
        let cases = [
            (
                json!({"base": base(), "samples": 10, "vary": {}}),
                vec!["vary"],
            ),
            (
                json!({"base": base(), "samples": 10,
                       "vary": {"contact.gamma": {"normal": {"mean": 0.6, "sd": -1}}}}),
                vec!["vary.contact.gamma.normal.sd"],
            ),
            (
                json!({"base": base(), "samples": 10,
                       "vary": {"contact.colour": {"normal": {"mean": 0.6, "sd": 1}}}}),
                vec!["vary.contact.colour"],
            ),
            (
                json!({"base": base(), "samples": 10,
                       "vary": {"contact.gamma": {"uniform": {"min": 0.7, "max": 0.6}}}}),
                vec!["vary.contact.gamma.uniform.max"],
            ),
            (
                json!({"base": base(), "samples": 10,
                       "vary": {"contact.tau_eps": {"lognormal": {"median": 0, "gsd": 1}}}}),
                vec![
                    "vary.contact.tau_eps.lognormal.median",
                    "vary.contact.tau_eps.lognormal.gsd",
                ],
            ),
            (
                json!({"base": base(), "samples": 1, "seed": -1,
                       "vary": {"contact.gamma": {"normal": {"mean": 0.6, "sd": 1}}}}),
                vec!["samples", "seed"],
            ),
            (
                json!({"base": base(), "samples": 10, "seed": 4294967296u64,
                       "vary": {"contact.gamma": {"beta": {"a": 1}}}}),
                // The validator's oneOf names the members of the closest form (the first).
                vec![
                    "seed",
                    "vary.contact.gamma.beta",
                    "vary.contact.gamma.normal",
                ],
            ),
        ];
        for (body, want) in cases {
            let errors = parse(body.clone()).unwrap_err();
            let mut got: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
            got.sort_unstable();
            got.dedup();
            let mut want = want;
            want.sort_unstable();
            assert_eq!(got, want, "{body}: {errors:?}");
        }
    }
}
