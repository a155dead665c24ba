//! Seeded Latin hypercube samples of truncated distributions, for `POST /impact/uncertainty`.
//!
//! The draws come from [`crate::math::Rng`], whose stream this crate fixes, so that the same
//! request draws the same values and gets the same answer byte for byte.
//!
//! A distribution restricted to the valid range [lo, hi] of its field is sampled directly by
//! inverse transform: the stratum's uniform u is mapped into [F(lo), F(hi)] and then through
//! F^-1, which keeps the hypercube's stratification in the truncated distribution. The draws
//! the untruncated distribution would have put outside the range are counted (u < F(lo) or
//! u > F(hi)), so that a client sees how much of its distribution the range cut off.

use crate::math::{inverse_normal_cdf, normal_cdf, Rng};

/// A Latin hypercube of `n` points in `dimensions` dimensions: `u[i][j]` lies in stratum
/// `perm_j(i)` of n equal strata of (0, 1), each stratum of each dimension hit exactly once.
/// Dimension by dimension, a Fisher-Yates permutation, then one uniform offset per point.
pub fn latin_hypercube(n: usize, dimensions: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; dimensions]; n];
    let mut strata: Vec<usize> = (0..n).collect();
    for j in 0..dimensions {
        for (k, s) in strata.iter_mut().enumerate() {
            *s = k;
        }
        for k in (1..n).rev() {
            strata.swap(k, rng.below(k + 1));
        }
        for (point, &stratum) in points.iter_mut().zip(&strata) {
            point[j] = in_stratum(stratum, n, rng.open01());
        }
    }
    points
}

/// The point at `offset` (in (0, 1)) of stratum `stratum` of `n`: inside (0, 1).
pub fn in_stratum(stratum: usize, n: usize, offset: f64) -> f64 {
    ((stratum as f64 + offset) / n as f64).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)
}

/// The stratum of `n` that `u` lies in.
pub fn stratum_of(u: f64, n: usize) -> usize {
    ((u * n as f64) as usize).min(n - 1)
}

/// A distribution of one field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Normal with this mean and standard deviation (> 0).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
    /// ln x normal with mean ln(median) and standard deviation ln(gsd) (gsd > 1).
    Lognormal {
        /// Median (> 0).
        median: f64,
        /// Geometric standard deviation (> 1).
        gsd: f64,
    },
    /// Uniform on [min, max] (min < max).
    Uniform {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
}

/// A field's valid range: `lo` and `hi` (infinite when unbounded); whether an end is
/// admitted matters only to the check of a draw, not to the probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest valid value (or the exclusive bound), -inf if none.
    pub lo: f64,
    /// Largest valid value (or the exclusive bound), +inf if none.
    pub hi: f64,
}

impl Range {
    /// No bounds.
    pub const ALL: Range = Range {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
}

/// A distribution truncated to a range, ready for inverse-transform sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truncated {
    law: Law,
    /// Cumulative probabilities of the range's ends, in the frame the sampling uses (for a
    /// mirrored normal, those of the mirrored variable).
    p_lo: f64,
    p_hi: f64,
    /// Whether the standardized variable is mirrored (z -> -z), so that the range lies in
    /// the lower tail where Phi keeps its relative precision.
    mirrored: bool,
}

impl Truncated {
    /// `law` restricted to `range`; `None` if the range holds no probability (to f64
    /// precision).
    pub fn new(law: Law, range: Range) -> Option<Self> {
        let (p_lo, p_hi, mirrored) = match law {
            Law::Normal { mean, sd } => {
                standard_bounds((range.lo - mean) / sd, (range.hi - mean) / sd)
            }
            Law::Lognormal { median, gsd } => {
                let (mu, sigma) = (median.ln(), gsd.ln());
                let log = |x: f64| if x <= 0.0 { f64::NEG_INFINITY } else { x.ln() };
                standard_bounds((log(range.lo) - mu) / sigma, (log(range.hi) - mu) / sigma)
            }
            Law::Uniform { min, max } => {
                // Comparisons first: no inf / inf for an unbounded end or a huge interval.
                let f = |x: f64| {
                    if x <= min {
                        0.0
                    } else if x >= max {
                        1.0
                    } else {
                        (x / 2.0 - min / 2.0) / (max / 2.0 - min / 2.0)
                    }
                };
                (f(range.lo), f(range.hi), false)
            }
        };
        (p_hi > p_lo && p_lo.is_finite() && p_hi.is_finite()).then_some(Self {
            law,
            p_lo,
            p_hi,
            mirrored,
        })
    }

    /// Whether the untruncated distribution would put the draw of uniform `u` outside the
    /// range.
    pub fn outside(&self, u: f64) -> bool {
        u < self.p_lo || u > self.p_hi
    }

    /// The draw of uniform `u` in (0, 1) from the truncated distribution.
    pub fn value(&self, u: f64) -> f64 {
        let p = self.p_lo + u * (self.p_hi - self.p_lo);
        match self.law {
            Law::Normal { mean, sd } => mean + sd * self.standard(p),
            Law::Lognormal { median, gsd } => (median.ln() + gsd.ln() * self.standard(p)).exp(),
            // Weighted ends: finite for any finite min and max.
            Law::Uniform { min, max } => min * (1.0 - p) + max * p,
        }
    }

    fn standard(&self, p: f64) -> f64 {
        let z = inverse_normal_cdf(p);
        if self.mirrored {
            -z
        } else {
            z
        }
    }
}

/// (Phi(a), Phi(b), false), or for a range in the upper half (a > 0) the mirrored
/// (Phi(-b), Phi(-a), true).
fn standard_bounds(a: f64, b: f64) -> (f64, f64, bool) {
    if a > 0.0 {
        (normal_cdf(-b), normal_cdf(-a), true)
    } else {
        (normal_cdf(a), normal_cdf(b), false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stratum_of_every_dimension_is_hit_once() {
        let n = 257;
        let points = latin_hypercube(n, 3, &mut Rng::new(7));
        for j in 0..3 {
            let mut hits = vec![0; n];
            for point in &points {
                assert!(point[j] > 0.0 && point[j] < 1.0);
                hits[stratum_of(point[j], n)] += 1;
            }
            assert!(hits.iter().all(|&h| h == 1), "dimension {j}");
        }
        // The dimensions are permuted independently.
        assert_ne!(
            points
                .iter()
                .map(|p| stratum_of(p[0], n))
                .collect::<Vec<_>>(),
            points
                .iter()
                .map(|p| stratum_of(p[1], n))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn truncation_keeps_draws_in_range_and_counts_the_cut() {
        let gamma = Truncated::new(
            Law::Normal {
                mean: 0.98,
                sd: 0.05,
            },
            Range { lo: 0.0, hi: 1.0 },
        )
        .unwrap();
        // P(X > 1) = 1 - Phi(0.4) = 0.3446.
        let n = 10_000;
        let cut = (0..n)
            .map(|k| (k as f64 + 0.5) / n as f64)
            .filter(|&u| gamma.outside(u))
            .count();
        assert!((cut as f64 / n as f64 - 0.344_578).abs() < 2e-4, "{cut}");
        for k in 0..n {
            let x = gamma.value((k as f64 + 0.5) / n as f64);
            assert!(x > 0.0 && x <= 1.0, "{x}");
        }
        // Far in the upper tail the mirrored frame keeps the range's probability.
        let tail = Truncated::new(
            Law::Normal { mean: 0.0, sd: 1.0 },
            Range { lo: 9.0, hi: 10.0 },
        )
        .unwrap();
        let x = tail.value(0.5);
        assert!(x > 9.0 && x < 9.2, "{x}");
        assert!(Truncated::new(
            Law::Normal { mean: 0.0, sd: 1.0 },
            Range { lo: 60.0, hi: 70.0 }
        )
        .is_none());
        let lognormal = Truncated::new(
            Law::Lognormal {
                median: 1e-6,
                gsd: 1.5,
            },
            Range {
                lo: 0.0,
                hi: f64::INFINITY,
            },
        )
        .unwrap();
        assert!((lognormal.value(0.5) - 1e-6).abs() < 1e-20);
        assert!(!lognormal.outside(1e-9));
        let uniform = Truncated::new(Law::Uniform { min: 3.0, max: 5.0 }, Range::ALL).unwrap();
        assert_eq!(uniform.value(0.25), 3.5);
    }
}
