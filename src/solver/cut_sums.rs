//! Lane-wise sums over the cut's nodes: its share of G, G', G'' and of the integral of G,
//!
//! ```text
//! sum_j c_j e^{-s_j tau} (1, -s_j, s_j^2),   sum_j c_j (1 - e^{-s_j tau}) / s_j
//! ```
//!
//! each figure in LANES partial sums, in kernels compiled for the widest vectors (`simd`).

use super::decay::decay;
use super::simd;

/// Width of the lane-wise partial sums over the cut's nodes.
pub(super) const LANES: usize = 8;

/// sum_j term(s_j, c_j) over the cut's nodes, each of the K figures in LANES partial sums (one
/// running sum would serialise on the add latency, and lanes vectorise); the remainder after
/// the whole chunks goes into lane 0. The kernels below are this loop with their own term.
#[inline(always)]
fn lane_sums<const K: usize>(
    s: &[f64],
    c: &[f64],
    term: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    let mut lanes = [[0.0f64; LANES]; K];
    let whole = s.len() - s.len() % LANES;
    for (s, c) in s[..whole]
        .chunks_exact(LANES)
        .zip(c[..whole].chunks_exact(LANES))
    {
        for lane in 0..LANES {
            let figures = term(s[lane], c[lane]);
            for (sums, figure) in lanes.iter_mut().zip(figures) {
                sums[lane] += figure;
            }
        }
    }
    for (&s, &c) in s[whole..].iter().zip(&c[whole..]) {
        for (sums, figure) in lanes.iter_mut().zip(term(s, c)) {
            sums[0] += figure;
        }
    }
    lanes.map(|sums| sums.iter().sum())
}

simd::kernel! {
    /// The cut's share of G, G' and G'' at tau: sum_j c_j e^{-s_j tau} (1, -s_j, s_j^2).
    pub(super) CutJet<'a> { s: &'a [f64], c: &'a [f64], tau: f64 } -> [f64; 3] {
        lane_sums(s, c, |s, c| {
            let e = c * decay(s * tau);
            [e, -(e * s), e * s * s]
        })
    }
}

simd::kernel! {
    /// sum_j c_j (1 - e^{-s_j tau}) / s_j.
    pub(super) CutIntegral<'a> { s: &'a [f64], c: &'a [f64], tau: f64 } -> f64 {
        let [integral] = lane_sums(s, c, |s, c| [c * (1.0 - decay(s * tau)) / s]);
        integral
    }
}

simd::kernel! {
    /// sum_j c_j (e^{-s_j from} - e^{-s_j to}) / s_j.
    pub(super) CutIntegralBetween<'a> { s: &'a [f64], c: &'a [f64], from: f64, to: f64 } -> f64 {
        let [integral] =
            lane_sums(s, c, |s, c| [c / s * (decay(s * from) - decay(s * to))]);
        integral
    }
}

simd::kernel! {
    /// The cut's G and G' at `from` and at `to`, and its integral between them: one pass, the
    /// exponentials shared.
    pub(super) CutWindow<'a> { s: &'a [f64], c: &'a [f64], from: f64, to: f64 } -> [f64; 5] {
        lane_sums(s, c, |s, c| {
            let e_from = c * decay(s * from);
            let e_to = c * decay(s * to);
            [e_from, -(e_from * s), e_to, -(e_to * s), (e_from - e_to) / s]
        })
    }
}
