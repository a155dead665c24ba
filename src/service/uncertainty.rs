//! `POST /impact/uncertainty`: the samples of a request ([`draw`]) and the statistics of their
//! answers ([`summarise`]).
//!
//! The samples are a Latin hypercube over the varied fields (seeded, see [`super::sampling`]),
//! each field's distribution truncated to the field's range in the contract. For Sobol'
//! indices they are a Saltelli design instead: blocks A, A_B^(1..d), B of independent draws A
//! and B (Monte Carlo), whose outputs [`crate::math::sobol`] reduces to first-order and total
//! indices; the other statistics are over the rows A and B. Every sample is
//! the base with the drawn values written in, validated exactly as a `POST /impact` body, so
//! it is solved and cached as that request would be. A sample that breaks a rule between
//! fields (e0 <= e_inf, thickness < radius, the bodies approach) is drawn again, first within
//! its strata, then anywhere, deterministically; the answer counts those samples.

use super::cancel::Cancel;
use super::sampling::{in_stratum, latin_hypercube, stratum_of, Law, Range, Truncated};
use crate::contract::answer::ImpactResponse;
use crate::contract::check::Validator;
use crate::contract::request::set_path;
use crate::contract::uncertainty::{
    Distribution, Indices, OutputStatistics, RiskStatistics, SobolAnalysis, SobolIndex,
    SobolIndices, UncertaintyCase, UncertaintyOutputs, UncertaintyResponse,
};
use crate::contract::{ImpactRequest, Problem};
use crate::domain::{FieldError, ImpactCase, Num, OutputSpec};
use crate::math::sobol::{sobol_indices, Index};
use crate::math::Rng;
use serde_json::{Map, Value};

/// Redraws of an invalid sample within its strata, then as many anywhere, before it fails.
const REDRAWS_IN_STRATUM: usize = 16;
const REDRAWS_ANYWHERE: usize = 48;
/// Redraws of a whole draw at most, per sample on average: each costs a validation of the
/// body, and a distribution that rarely meets the rules between fields must not cost
/// 64 validations for every sample (tens of seconds at the largest `samples`). A sample whose
/// stratum is wholly invalid takes the 16 in-stratum redraws and a few more, so fewer than
/// about 20 would fail samples that today's rule finds.
const REDRAWS_PER_SAMPLE: usize = 20;
/// When this many samples come first and none is valid after its redraws, no sample is taken
/// to be: the draw is answered as the base's faults (at most 1e-9 likely to be wrong when one
/// draw in a hundred is valid).
const FAILED_PREFIX: usize = 32;

/// Offset of the redraw generator's seed from the hypercube's: another stream, so that a
/// redraw does not shift the other samples.
const REDRAW_STREAM: u64 = 0x5EED_0F4E_D4A3_0000;

/// Offset of the seed of the Sobol' indices' bootstrap: the same resamples for every output.
const BOOTSTRAP_STREAM: u64 = 0xB007_5742_0000_0001;

/// A sample's computation, or the faults of its draw.
type Validated = Result<ImpactCase, Vec<FieldError>>;

/// The drawn samples of a request.
#[derive(Debug, Clone)]
pub struct Draws {
    /// The values of the varied fields of each sample (`values[i][j]`: sample i, field j).
    pub values: Vec<Vec<f64>>,
    /// Each sample's `/impact` computation, or the problem of its last draw (no valid draw
    /// found); taken out to be solved.
    pub jobs: Vec<Result<ImpactCase, Problem>>,
    /// Per varied field, the samples the untruncated distribution would have put outside the
    /// field's range.
    pub truncated: Vec<usize>,
    /// Samples drawn again for breaking a rule between fields.
    pub redrawn: usize,
}

/// Draws the samples of `case` and validates each. Once `cancel` is cancelled no further
/// sample is drawn: the draws are cut short, for a caller that no longer answers them.
///
/// # Errors
/// A distribution that puts no probability in its field's range (`vary.<field>`); a fault of
/// the base on a field it does not vary (`base.<field>`, judged with every varied field at
/// its median); and, when no sample at all is valid, the faults of the first (`base.<field>`).
pub fn draw(
    case: &UncertaintyCase,
    validator: &Validator,
    cancel: &Cancel,
) -> Result<Draws, Vec<FieldError>> {
    let mut errors = Vec::new();
    let laws: Vec<Option<Truncated>> = case
        .varied
        .iter()
        .map(|v| {
            let range = Range {
                lo: v.field.lower.unwrap_or(f64::NEG_INFINITY),
                hi: v.field.upper.unwrap_or(f64::INFINITY),
            };
            let law = Truncated::new(law_of(&v.distribution), range);
            if law.is_none() {
                errors.push(FieldError::new(
                    format!("vary.{}", v.field.path),
                    format!(
                        "the distribution puts no probability within the field's range ({})",
                        range_words(range)
                    ),
                ));
            }
            law
        })
        .collect();
    if !errors.is_empty() {
        return Err(errors);
    }
    let laws: Vec<Truncated> = laws.into_iter().flatten().collect();
    let paths: Vec<&str> = case.varied.iter().map(|v| v.field.path.as_str()).collect();
    let integer: Vec<bool> = case.varied.iter().map(|v| v.field.integer).collect();
    let value_of = |j: usize, u: f64| {
        let x = laws[j].value(u);
        if integer[j] {
            x.round()
        } else {
            x
        }
    };
    // The base's own faults: those at the medians on fields that are not varied.
    let medians: Vec<f64> = (0..laws.len()).map(|j| value_of(j, 0.5)).collect();
    if let Err(found) = validate(&case.base, &paths, &medians, validator) {
        let faults = base_faults(
            found
                .into_iter()
                .filter(|e| !paths.contains(&e.field.as_str())),
        );
        if !faults.is_empty() {
            return Err(faults);
        }
    }
    let d = laws.len();
    let mut rng = Rng::new(u64::from(case.seed));
    // The points drawn: a Latin hypercube of `samples` rows, or for Sobol' indices the rows
    // A and B of each block side by side, drawn independently (a Monte Carlo design, as the
    // bootstrap of the indices assumes).
    let points = match case.indices {
        Indices::RankCorrelation => latin_hypercube(case.samples, d, &mut rng),
        Indices::Sobol => (0..case.samples / case.block_len())
            .map(|_| (0..2 * d).map(|_| rng.open01()).collect())
            .collect(),
    };
    let n = points.len();
    let mut truncated = vec![0; d];
    for point in &points {
        for (column, &u) in point.iter().enumerate() {
            truncated[column % d] += usize::from(laws[column % d].outside(u));
        }
    }
    let mut redraw = Rng::new(u64::from(case.seed) ^ REDRAW_STREAM);
    let mut redrawn = 0;
    let mut redraws_left =
        REDRAWS_PER_SAMPLE * case.samples + REDRAWS_IN_STRATUM + REDRAWS_ANYWHERE;
    // The values of one point of `d` coordinates, drawn again (within its strata first) while
    // they break a rule between fields.
    let mut draw_point = |point: &[f64]| {
        let mut x: Vec<f64> = point
            .iter()
            .enumerate()
            .map(|(j, &u)| value_of(j, u))
            .collect();
        let mut result = validate(&case.base, &paths, &x, validator);
        if result.is_err() {
            redrawn += 1;
            for attempt in 0..REDRAWS_IN_STRATUM + REDRAWS_ANYWHERE {
                if redraws_left == 0 {
                    break;
                }
                redraws_left -= 1;
                x = point
                    .iter()
                    .enumerate()
                    .map(|(j, &u)| {
                        let fresh = redraw.open01();
                        let u = if attempt < REDRAWS_IN_STRATUM {
                            in_stratum(stratum_of(u, n), n, fresh)
                        } else {
                            fresh
                        };
                        value_of(j, u)
                    })
                    .collect();
                result = validate(&case.base, &paths, &x, validator);
                if result.is_ok() {
                    break;
                }
            }
        }
        (x, result)
    };
    let mut drawn: Vec<(Vec<f64>, Validated)> = Vec::with_capacity(case.samples);
    for (index, point) in points.iter().enumerate() {
        if index == FAILED_PREFIX && drawn.iter().all(|(_, r)| r.is_err()) || cancel.is_cancelled()
        {
            break;
        }
        match case.indices {
            Indices::RankCorrelation => drawn.push(draw_point(point)),
            Indices::Sobol => {
                // A, each A_B^(i) (A with field i of B), B: the order SALib reads.
                let (a, a_result) = draw_point(&point[..d]);
                let (b, b_result) = draw_point(&point[d..]);
                drawn.push((a.clone(), a_result));
                for i in 0..d {
                    let mut x = a.clone();
                    x[i] = b[i];
                    let result = validate(&case.base, &paths, &x, validator);
                    drawn.push((x, result));
                }
                drawn.push((b, b_result));
            }
        }
    }
    if drawn.iter().all(|(_, r)| r.is_err()) {
        let first = drawn.into_iter().find_map(|(_, r)| r.err());
        return Err(base_faults(first.unwrap_or_default().into_iter()));
    }
    let (values, jobs) = drawn
        .into_iter()
        .map(|(x, result)| (x, result.map_err(Problem::invalid)))
        .unzip();
    Ok(Draws {
        values,
        jobs,
        truncated,
        redrawn,
    })
}

fn law_of(distribution: &Distribution) -> Law {
    match distribution {
        Distribution::Normal(d) => Law::Normal {
            mean: d.normal.mean,
            sd: d.normal.sd,
        },
        Distribution::Lognormal(d) => Law::Lognormal {
            median: d.lognormal.median,
            gsd: d.lognormal.gsd,
        },
        Distribution::Uniform(d) => Law::Uniform {
            min: d.uniform.min,
            max: d.uniform.max,
        },
    }
}

fn range_words(range: Range) -> String {
    match (range.lo.is_finite(), range.hi.is_finite()) {
        (true, true) => format!("{} to {}", Num(range.lo), Num(range.hi)),
        (true, false) => format!("above {}", Num(range.lo)),
        (false, true) => format!("below {}", Num(range.hi)),
        (false, false) => "any number".to_owned(),
    }
}

/// Errors of a sample's request, named as faults of the base.
fn base_faults(errors: impl Iterator<Item = FieldError>) -> Vec<FieldError> {
    errors
        .map(|e| {
            let field = if e.field == "request body" {
                "base".to_owned()
            } else {
                format!("base.{}", e.field)
            };
            FieldError::new(field, e.message)
        })
        .collect()
}

/// The base with field `paths[j]` set to `values[j]`, validated as an /impact request, with
/// the default output: none of the figures the answer reports depends on the output times, and
/// the default grid is the one the severity criteria resample anyway, so each sample costs
/// one ordinary solve whatever the base's `output` asks (and shares the cache entry of an
/// /impact request without `output`).
fn validate(
    base: &Map<String, Value>,
    paths: &[&str],
    values: &[f64],
    validator: &Validator,
) -> Result<ImpactCase, Vec<FieldError>> {
    let mut point = base.clone();
    for (path, &value) in paths.iter().zip(values) {
        set_path(&mut point, path, Value::from(value));
    }
    let case = ImpactRequest::validate(&Value::Object(point), validator)?;
    Ok(ImpactCase::new(*case.scenario(), OutputSpec::default()).with_head_mass(case.head_mass()))
}

/// What the statistics need of one solved sample's /impact answer (the answers themselves,
/// histories included, are not kept: 10,000 of them would hold hundreds of megabytes).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleFigures {
    /// Peak force (N).
    pub peak_force: f64,
    /// Its time (s).
    pub time_of_peak: f64,
    /// Contact duration (s), `None` if the contact did not end.
    pub contact_duration: Option<f64>,
    /// Impulse (N s).
    pub impulse: f64,
    /// HIC15 of the rigid-head acceleration (1).
    pub hic15: f64,
    /// Every probability of every risk curve, curve by curve, lowest level first.
    pub risk: Vec<f64>,
}

impl SampleFigures {
    /// The figures of an /impact answer.
    pub fn of(response: &ImpactResponse) -> Self {
        let criteria = &response.severity.rigid_head_acceleration;
        Self {
            peak_force: response.peak_force,
            time_of_peak: response.time_of_peak,
            contact_duration: response.contact_duration,
            impulse: response.impulse,
            hic15: criteria.hic15.value,
            risk: criteria
                .risk
                .iter()
                .flat_map(|curve| curve.probabilities.iter().map(|p| p.probability))
                .collect(),
        }
    }
}

/// The (curve name, level) of each entry of [`SampleFigures::risk`] in an /impact answer.
pub fn risk_levels(response: &ImpactResponse) -> Vec<(String, String)> {
    response
        .severity
        .rigid_head_acceleration
        .risk
        .iter()
        .flat_map(|curve| {
            curve
                .probabilities
                .iter()
                .map(|p| (curve.name.clone(), p.level.clone()))
        })
        .collect()
}

/// The answer and the raw values the plot draws.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The answer.
    pub response: UncertaintyResponse,
    /// The peak force of every solved sample (N).
    pub peak_force: Vec<f64>,
    /// The HIC15 of every solved sample (1).
    pub hic15: Vec<f64>,
}

/// The statistics of the samples of `draws`: `figures[i]` is sample i's (`None` if it has no
/// answer), `levels` names the risk entries.
pub fn summarise(
    case: &UncertaintyCase,
    draws: &Draws,
    figures: &[Option<SampleFigures>],
    levels: &[(String, String)],
) -> Summary {
    let solved: Vec<(usize, &SampleFigures)> = figures
        .iter()
        .enumerate()
        .filter_map(|(i, f)| f.as_ref().map(|f| (i, f)))
        .collect();
    let paths: Vec<&str> = case.varied.iter().map(|v| v.field.path.as_str()).collect();
    // The samples of the statistics: every one, or of a Saltelli design its rows A and B
    // (the rows A_B^(i) are draws of the same distribution, but each shares all fields but
    // one with its A: they would shrink the standard error below the truth).
    let block = case.block_len();
    let is_sample = |i: usize| {
        case.indices == Indices::RankCorrelation || {
            let row = i % block;
            row == 0 || row == block - 1
        }
    };
    let samples: Vec<(usize, &SampleFigures)> = solved
        .iter()
        .copied()
        .filter(|&(i, _)| is_sample(i))
        .collect();
    let of = |unit: &str, figure: &dyn Fn(&SampleFigures) -> Option<f64>| {
        let (indices, ys): (Vec<usize>, Vec<f64>) = samples
            .iter()
            .filter_map(|&(i, f)| figure(f).map(|y| (i, y)))
            .unzip();
        let mut statistics = statistics(unit, &ys, &indices, &draws.values, &paths);
        if case.indices == Indices::Sobol {
            statistics.sobol = Some(sobol_analysis(case, figures, figure, &paths));
        }
        statistics
    };
    let risk = levels
        .iter()
        .enumerate()
        .map(|(k, (name, level))| RiskStatistics {
            name: name.clone(),
            level: level.clone(),
            probability: of("1", &|f| f.risk.get(k).copied()),
        })
        .collect();
    let outputs = UncertaintyOutputs {
        peak_force: of("N", &|f| Some(f.peak_force)),
        time_of_peak: of("s", &|f| Some(f.time_of_peak)),
        contact_duration: of("s", &|f| f.contact_duration),
        impulse: of("N s", &|f| Some(f.impulse)),
        hic15: of("1", &|f| Some(f.hic15)),
        risk,
    };
    let truncated = paths
        .iter()
        .zip(&draws.truncated)
        .map(|(path, &count)| ((*path).to_owned(), Value::from(count)))
        .collect();
    let response = UncertaintyResponse {
        samples: draws.values.len(),
        seed: case.seed,
        solved: solved.len(),
        failed: draws.values.len() - solved.len(),
        contact_not_ended: solved
            .iter()
            .filter(|(_, f)| f.contact_duration.is_none())
            .count(),
        truncated,
        redrawn: draws.redrawn,
        outputs,
    };
    Summary {
        response,
        peak_force: samples.iter().map(|(_, f)| f.peak_force).collect(),
        hic15: samples.iter().map(|(_, f)| f.hic15).collect(),
    }
}

/// The Sobol' indices of one output over the whole blocks of the design whose every
/// evaluation has it ([`crate::math::sobol`]).
fn sobol_analysis(
    case: &UncertaintyCase,
    figures: &[Option<SampleFigures>],
    figure: &dyn Fn(&SampleFigures) -> Option<f64>,
    paths: &[&str],
) -> SobolAnalysis {
    let mut y = Vec::with_capacity(figures.len());
    let mut blocks = 0;
    for block in figures.chunks_exact(case.block_len()) {
        let outputs: Option<Vec<f64>> = block.iter().map(|f| f.as_ref().and_then(figure)).collect();
        if let Some(outputs) = outputs {
            y.extend(outputs);
            blocks += 1;
        }
    }
    let mut rng = Rng::new(u64::from(case.seed) ^ BOOTSTRAP_STREAM);
    let found = sobol_indices(&y, paths.len(), &mut rng);
    let indices = paths
        .iter()
        .enumerate()
        .map(|(i, path)| {
            let input = found.as_ref().map(|all| all[i]);
            let index = |x: Index| {
                let [lo, hi] = x.interval_95;
                x.value.is_finite().then(|| SobolIndex {
                    value: x.value,
                    interval_95: (lo.is_finite() && hi.is_finite()).then_some([lo, hi]),
                })
            };
            let indices = SobolIndices {
                first_order: input.and_then(|x| index(x.first_order)),
                total: input.and_then(|x| index(x.total)),
            };
            let value = serde_json::to_value(indices).expect("numbers serialize");
            ((*path).to_owned(), value)
        })
        .collect();
    SobolAnalysis { blocks, indices }
}

/// The statistics of `ys`, the output of samples `samples` (whose field values are
/// `values[samples[k]]`).
fn statistics(
    unit: &str,
    ys: &[f64],
    samples: &[usize],
    values: &[Vec<f64>],
    paths: &[&str],
) -> OutputStatistics {
    let n = ys.len();
    let mean = (n > 0).then(|| ys.iter().sum::<f64>() / n as f64);
    let sd = mean.filter(|_| n > 1).map(|m| {
        let squares: f64 = ys.iter().map(|y| (y - m) * (y - m)).sum();
        (squares / (n - 1) as f64).sqrt()
    });
    let mut sorted = ys.to_vec();
    sorted.sort_by(f64::total_cmp);
    let percentiles = if n == 0 {
        Vec::new()
    } else {
        [0.05, 0.25, 0.5, 0.75, 0.95]
            .iter()
            .map(|&p| percentile(&sorted, p))
            .collect()
    };
    let y_ranks = ranks(ys);
    let rank_correlation = paths
        .iter()
        .enumerate()
        .map(|(j, path)| {
            let xs: Vec<f64> = samples.iter().map(|&i| values[i][j]).collect();
            let rho = pearson(&ranks(&xs), &y_ranks);
            ((*path).to_owned(), rho.map_or(Value::Null, Value::from))
        })
        .collect();
    OutputStatistics {
        unit: unit.to_owned(),
        count: n,
        mean,
        sd,
        standard_error: sd.map(|s| s / (n as f64).sqrt()),
        percentiles,
        rank_correlation,
        sobol: None,
    }
}

/// The `p` quantile of sorted data, linear between order statistics (Hyndman-Fan type 7).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The ranks of `xs` from 1, ties sharing their mean rank.
pub fn ranks(xs: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    let mut out = vec![0.0; xs.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && xs[order[end]] == xs[order[start]] {
            end += 1;
        }
        let rank = (start + end + 1) as f64 / 2.0;
        for &k in &order[start..end] {
            out[k] = rank;
        }
        start = end;
    }
    out
}

/// Pearson's correlation of `a` and `b`; `None` if either is constant or there are fewer than
/// two points.
pub fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 2 {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    (saa > 0.0 && sbb > 0.0).then(|| (sab / (saa * sbb).sqrt()).clamp(-1.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_share_their_mean_rank_and_spearman_sees_monotone_relations() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0]);
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let cubed: Vec<f64> = x.iter().map(|v| (v - 20.0).powi(3)).collect();
        let rho = pearson(&ranks(&x), &ranks(&cubed)).unwrap();
        assert!((rho - 1.0).abs() < 1e-15);
        let falling: Vec<f64> = x.iter().map(|v| -v.exp()).collect();
        assert!((pearson(&ranks(&x), &ranks(&falling)).unwrap() + 1.0).abs() < 1e-15);
        assert_eq!(pearson(&x, &[1.0; 50]), None);
    }

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let sorted = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&sorted, 0.5), 3.0);
        assert_eq!(percentile(&sorted, 0.25), 2.0);
        assert_eq!(percentile(&sorted, 0.05), 1.2);
        assert_eq!(percentile(&[7.0], 0.95), 7.0);
    }
}
