//! Sobol' first-order and total indices from the evaluations of a Saltelli design, with
//! bootstrap confidence intervals: the estimators SALib's `sobol.analyze` applies (without
//! second-order indices), so that both give the same indices from the same evaluations.
//!
//! The design has N blocks of d + 2 evaluations for d inputs: row A_k, the d rows A_B^(i)_k
//! (A_k with its input i taken from B_k) and row B_k, where A and B are independent draws of
//! the inputs. With every output y centred by its mean over all N (d + 2) evaluations:
//!
//! ```text
//! V    = var(A ∪ B)                               (2N values, divided by 2N)
//! S_i  = 1/N   Σ_k B_k (A_B^(i)_k - A_k) / V      (Saltelli et al. 2010, table 2 (b))
//! S_Ti = 1/2N  Σ_k (A_k - A_B^(i)_k)^2 / V        (Jansen 1999; Saltelli et al. 2010 (f))
//! ```
//!
//! The 95 % interval of an index is the estimate plus or minus z_0.975 = 1.96 standard
//! deviations (with n - 1) of the same estimator over [`RESAMPLES`] bootstrap resamples of
//! the N blocks, drawn with replacement; this assumes independent blocks, which a Monte Carlo
//! design (not a Latin hypercube) has.
//!
//! References: A. Saltelli et al., Variance based sensitivity analysis of model output,
//! Computer Physics Communications 181 (2010) 259-270; M. J. W. Jansen, Analysis of variance
//! designs for model output, Computer Physics Communications 117 (1999) 35-43.

use super::Rng;

/// Bootstrap resamples of the blocks for each interval.
pub const RESAMPLES: usize = 200;

/// z_0.975 of the standard normal distribution.
const Z_975: f64 = 1.959_963_984_540_054;

/// One index and its 95 % confidence interval (both 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Index {
    /// The estimate.
    pub value: f64,
    /// [low, high].
    pub interval_95: [f64; 2],
}

/// The indices of one input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputIndices {
    /// First-order index S_i.
    pub first_order: Index,
    /// Total index S_Ti.
    pub total: Index,
}

/// The indices of each of the `d` inputs from `y`, the output of N whole blocks in design
/// order (`y[k (d + 2) + 0]` = A_k, `+ 1 + i` = A_B^(i)_k, `+ d + 1` = B_k); the bootstrap
/// draws its resamples from `rng`.
///
/// `None` when there are fewer than 2 blocks, `y` is not whole blocks, or the output is
/// constant over A and B (no variance to share out).
pub fn sobol_indices(y: &[f64], d: usize, rng: &mut Rng) -> Option<Vec<InputIndices>> {
    let step = d + 2;
    if d == 0 || !y.len().is_multiple_of(step) || y.len() / step < 2 {
        return None;
    }
    let n = y.len() / step;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let at = |k: usize, column: usize| y[k * step + column] - mean;
    let (lo, hi) = (0..n)
        .flat_map(|k| [at(k, 0), at(k, step - 1)])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if hi - lo <= f64::EPSILON * mean.abs().max(1.0) {
        return None;
    }
    // The estimators over the blocks `ks`, for input i.
    let estimate = |ks: &mut dyn Iterator<Item = usize>, i: usize| {
        let (mut sum, mut squares, mut first, mut total, mut count) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in ks {
            let (a, b, ab) = (at(k, 0), at(k, step - 1), at(k, 1 + i));
            sum += a + b;
            squares += a * a + b * b;
            first += b * (ab - a);
            total += (a - ab) * (a - ab);
            count += 1.0;
        }
        let variance = squares / (2.0 * count) - (sum / (2.0 * count)).powi(2);
        (first / count / variance, total / (2.0 * count) / variance)
    };
    let resamples: Vec<Vec<usize>> = (0..RESAMPLES)
        .map(|_| (0..n).map(|_| rng.below(n)).collect())
        .collect();
    let indices = (0..d)
        .map(|i| {
            let (first, total) = estimate(&mut (0..n), i);
            let (firsts, totals): (Vec<f64>, Vec<f64>) = resamples
                .iter()
                .map(|ks| estimate(&mut ks.iter().copied(), i))
                .unzip();
            let index = |value: f64, replicates: &[f64]| {
                let half = Z_975 * standard_deviation(replicates);
                Index {
                    value,
                    interval_95: [value - half, value + half],
                }
            };
            InputIndices {
                first_order: index(first, &firsts),
                total: index(total, &totals),
            }
        })
        .collect();
    Some(indices)
}

/// The sample standard deviation (n - 1) of `xs`; 0 for fewer than 2 values.
fn standard_deviation(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let squares: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
    (squares / (xs.len() - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::distribution::{Binomial, DiscreteCDF};
    use std::f64::consts::PI;

    /// Ishigami's function, a = 7, b = 0.1, of inputs uniform on (-pi, pi).
    fn ishigami(x: &[f64]) -> f64 {
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    /// Its analytic indices: S_1, S_2, S_3, S_T1, S_T2, S_T3.
    fn ishigami_indices() -> [f64; 6] {
        let (a, b) = (7.0, 0.1);
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = b * b * PI.powi(8) * 8.0 / 225.0;
        let v = v1 + v2 + v13;
        [v1 / v, v2 / v, 0.0, (v1 + v13) / v, v2 / v, v13 / v]
    }

    /// The design's outputs of `n` Monte Carlo blocks of Ishigami's function.
    fn ishigami_design(n: usize, rng: &mut Rng) -> Vec<f64> {
        let mut y = Vec::with_capacity(n * 5);
        for _ in 0..n {
            let draw = |rng: &mut Rng| -> Vec<f64> {
                (0..3).map(|_| PI * (2.0 * rng.open01() - 1.0)).collect()
            };
            let (a, b) = (draw(rng), draw(rng));
            y.push(ishigami(&a));
            for i in 0..3 {
                let mut ab = a.clone();
                ab[i] = b[i];
                y.push(ishigami(&ab));
            }
            y.push(ishigami(&b));
        }
        y
    }

    #[test]
    fn ishigami_indices_are_found_with_intervals_at_their_nominal_coverage() {
        let truth = ishigami_indices();
        let repetitions = 300;
        let mut covered = [0u64; 6];
        let mut rng = Rng::new(33);
        for _ in 0..repetitions {
            let y = ishigami_design(1000, &mut rng);
            let found = sobol_indices(&y, 3, &mut rng).unwrap();
            let intervals = found
                .iter()
                .map(|f| f.first_order.interval_95)
                .chain(found.iter().map(|f| f.total.interval_95));
            for (k, [lo, hi]) in intervals.enumerate() {
                covered[k] += u64::from(lo <= truth[k] && truth[k] <= hi);
            }
        }
        // The 99 % band of a binomial(300, 0.95) count.
        let binomial = Binomial::new(0.95, repetitions).unwrap();
        let band = (binomial.inverse_cdf(0.005), binomial.inverse_cdf(0.995));
        for (k, &count) in covered.iter().enumerate() {
            assert!(
                band.0 <= count && count <= band.1,
                "index {k} (truth {}): {count} of {repetitions} intervals cover it, band {band:?}",
                truth[k]
            );
        }
    }

    #[test]
    fn one_large_design_finds_the_analytic_indices() {
        let mut rng = Rng::new(7);
        let y = ishigami_design(100_000, &mut rng);
        let found = sobol_indices(&y, 3, &mut rng).unwrap();
        let truth = ishigami_indices();
        let estimates = found
            .iter()
            .map(|f| f.first_order)
            .chain(found.iter().map(|f| f.total));
        for (k, index) in estimates.enumerate() {
            assert!(
                (index.value - truth[k]).abs() < 0.01,
                "{k}: {index:?}, truth {}",
                truth[k]
            );
            let [lo, hi] = index.interval_95;
            assert!(
                hi - lo < 0.03 && lo < index.value && index.value < hi,
                "{k}: {index:?}"
            );
        }
    }

    #[test]
    fn a_constant_output_or_a_partial_block_has_no_indices() {
        let mut rng = Rng::new(1);
        assert_eq!(sobol_indices(&[2.5; 50], 3, &mut rng), None);
        assert_eq!(
            sobol_indices(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], 3, &mut rng),
            None
        );
        assert_eq!(sobol_indices(&[1.0, 2.0, 3.0, 4.0, 5.0], 3, &mut rng), None);
    }

    #[test]
    fn an_additive_output_gives_each_input_its_share_of_the_variance() {
        // y = x1 + 2 x2: shares 1/5 and 4/5, no interaction (S_i = S_Ti).
        let mut rng = Rng::new(5);
        let mut y = Vec::new();
        for _ in 0..50_000 {
            let a = [rng.open01(), rng.open01()];
            let b = [rng.open01(), rng.open01()];
            let f = |x: [f64; 2]| x[0] + 2.0 * x[1];
            y.extend([f(a), f([b[0], a[1]]), f([a[0], b[1]]), f(b)]);
        }
        let found = sobol_indices(&y, 2, &mut rng).unwrap();
        for (f, share) in found.iter().zip([0.2, 0.8]) {
            assert!((f.first_order.value - share).abs() < 0.01, "{f:?}");
            assert!((f.total.value - share).abs() < 0.01, "{f:?}");
        }
    }
}
