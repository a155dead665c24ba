//! Seeded Latin hypercube samples of truncated distributions, for `POST /impact/uncertainty`.
//!
//! The generator is written here (xoshiro256** seeded through splitmix64, both public-domain
//! algorithms by Blackman and Vigna) rather than taken from a crate, so that the same request
//! draws the same values, and gets the same answer byte for byte, whatever a dependency
//! update does to its streams.
//!
//! A distribution restricted to the valid range [lo, hi] of its field is sampled directly by
//! inverse transform: the stratum's uniform u is mapped into [F(lo), F(hi)] and then through
//! F^-1, which keeps the hypercube's stratification in the truncated distribution. The draws
//! the untruncated distribution would have put outside the range are counted (u < F(lo) or
//! u > F(hi)), so that a client sees how much of its distribution the range cut off.

use crate::severity::risk::erfc;

/// xoshiro256**: 256 bits of state, period 2^256 - 1, passes BigCrush.
#[derive(Debug, Clone)]
pub struct Rng {
    state: [u64; 4],
}

impl Rng {
    /// The generator of `seed`, its state filled by splitmix64 (never all zero).
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Self {
            state: [next(), next(), next(), next()],
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform number strictly inside (0, 1): the midpoint of one of 2^53 equal cells.
    pub fn open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in 0..n (n > 0), without modulo bias (Lemire's method).
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        loop {
            let product = u128::from(self.next_u64()) * u128::from(n);
            let low = product as u64;
            if low >= n.wrapping_neg() % n {
                return (product >> 64) as usize;
            }
        }
    }
}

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

/// The standard normal distribution function Phi, accurate relative to itself in the lower
/// tail (through erfc).
pub fn normal_cdf(x: f64) -> f64 {
    if x == f64::INFINITY {
        return 1.0;
    }
    if x == f64::NEG_INFINITY {
        return 0.0;
    }
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// The inverse of the standard normal distribution function, to about 1e-15 relative:
/// Acklam's rational approximation (relative error 1.15e-9) and one Halley step on Phi
/// computed from erfc. The upper half is the mirror of the lower, so that small tail
/// probabilities keep their precision. 0 gives -inf and 1 gives +inf.
pub fn inverse_normal_cdf(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p > 0.5 {
        // 1 - p is exact for p in [0.5, 1].
        return -inverse_normal_cdf_lower(1.0 - p);
    }
    inverse_normal_cdf_lower(p)
}

/// Phi^-1(p) for p in [0, 0.5].
fn inverse_normal_cdf_lower(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 0.5 {
        return 0.0;
    }
    let x = if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e / phi(x), with phi(x) = exp(-x^2/2) / sqrt(2 pi); written as a product so
    // that it stays finite as long as the tail probability is a normal f64.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    if u.is_finite() {
        x - u / (1.0 + 0.5 * x * u)
    } else {
        x
    }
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
    fn the_inverse_normal_cdf_matches_known_quantiles() {
        // 20-digit values from mpmath (findroot on ncdf at 50 digits).
        let known = [
            (0.975, 1.959_963_984_540_054_2),
            (0.05, -1.644_853_626_951_472_7),
            (0.25, -0.674_489_750_196_081_7),
            (0.001, -3.090_232_306_167_813_5),
            (1e-10, -6.361_340_902_404_057),
            (1e-300, -37.047_096_299_361_2),
            (0.5, 0.0),
        ];
        for (p, want) in known {
            let got = inverse_normal_cdf(p);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "p {p}: {got} vs {want}"
            );
        }
        assert_eq!(inverse_normal_cdf(0.0), f64::NEG_INFINITY);
        assert_eq!(inverse_normal_cdf(1.0), f64::INFINITY);
        assert!(inverse_normal_cdf(1.5).is_nan());
        // Symmetry and the round trip through Phi.
        for k in 1..1000 {
            let p = k as f64 / 1000.0;
            let x = inverse_normal_cdf(p);
            assert!((x + inverse_normal_cdf(1.0 - p)).abs() < 1e-13, "{p}");
            assert!((normal_cdf(x) - p).abs() <= 2e-15, "{p}");
        }
    }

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
    fn the_generator_is_the_published_xoshiro256_starstar() {
        // splitmix64 of seed 0 gives the first state word 0xe220a8397b1dcdaf (Vigna's
        // reference implementation); the first outputs are then fixed forever.
        let mut rng = Rng::new(0);
        assert_eq!(rng.state[0], 0xe220_a839_7b1d_cdaf);
        let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
        let mut again = Rng::new(0);
        assert_eq!(first, (0..3).map(|_| again.next_u64()).collect::<Vec<_>>());
        assert_ne!(first, {
            let mut other = Rng::new(1);
            (0..3).map(|_| other.next_u64()).collect::<Vec<_>>()
        });
        let mut rng = Rng::new(3);
        for _ in 0..10_000 {
            let u = rng.open01();
            assert!(u > 0.0 && u < 1.0);
            assert!(rng.below(7) < 7);
        }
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
