//! The force on an even grid of times tau_k = k h, each exponential advanced by one
//! multiplication a sample:
//!
//! ```text
//! R e^{q (k+1) h} = (R e^{q k h}) e^{q h},   c_j e^{-s_j (k+1) h} = (c_j e^{-s_j k h}) e^{-s_j h}
//! ```
//!
//! restarted from direct evaluation every RESTART samples. The nodes with s_j tau_last <= 1 are
//! summed as one Taylor series in tau, and those with s_j tau > 40 are dropped.

use super::cut_sums::LANES;
use super::decay::decay;
use super::simd;
use super::solution::{Solution, NEGLIGIBLE_DECAY};
use num_complex::Complex64;

impl Solution {
    /// Scaled force on the grid k * step, k = 0..count, by recurrences on the exponentials.
    /// `whole`: the walk will be taken to its end (a scan that stops early does better without
    /// the slow nodes' series, which is computed for every time at the start).
    pub(super) fn scaled_grid(&self, step: f64, count: usize, whole: bool) -> GridWalk<'_> {
        GridWalk::new(self, step, count, whole)
    }

    /// Contact force (N) at t_k = k * step, k = 0..samples; zero from `contact_end` on.
    pub fn force_on_grid(&self, step: f64, samples: usize, contact_end: Option<f64>) -> Vec<f64> {
        let active = match contact_end {
            Some(end) if step > 0.0 => ((end / step).ceil() as usize).min(samples),
            Some(_) => 1,
            None => samples,
        };
        let mut out: Vec<f64> = self
            .scaled_grid(step * self.omega, active, true)
            .map(|g| g * self.force_scale)
            .collect();
        if let Some(first) = out.first_mut() {
            *first = 0.0;
        }
        // The last grid point inside the contact may round onto the end itself.
        if let (Some(end), Some(last)) = (contact_end, out.len().checked_sub(1)) {
            if last as f64 * step >= end {
                out[last] = 0.0;
            }
        }
        out.resize(samples, 0.0);
        out
    }
}

/// Streams G(k step), k = 0..count, updating each exponential by one multiplication.
pub(super) struct GridWalk<'a> {
    solution: &'a Solution,
    pole_power: Vec<Complex64>,
    pole_ratio: Vec<Complex64>,
    /// The walked cut nodes' terms and ratios, LANES to a chunk (the last padded with zeros).
    cut: Vec<WalkChunk>,
    /// Nodes `slow..slow + active` are walked; the terms of the negligible ones above them
    /// are set to zero.
    active: usize,
    /// The nodes below `slow` (s_j times the last time at most 1), summed as one Taylor series
    /// in tau: their sum at each grid time.
    slow: usize,
    slow_sums: Vec<f64>,
    k: usize,
    count: usize,
    step: f64,
}

/// LANES of the grid walk's cut terms c_j e^{-s_j k step} and their ratios e^{-s_j step}, side
/// by side: the walk reads one stream, and each lane array fills one cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct WalkChunk {
    power: [f64; LANES],
    ratio: [f64; LANES],
}

/// f of each of `values`, in chunks of LANES, the last padded with zeros.
#[inline(always)]
fn chunked(values: &[f64], f: impl Fn(f64) -> f64) -> Vec<[f64; LANES]> {
    let mut chunks = vec![[0.0; LANES]; values.len().div_ceil(LANES)];
    for (out, &value) in chunks.as_flattened_mut().iter_mut().zip(values) {
        *out = f(value);
    }
    chunks
}

/// Terms of the Taylor series of the grid walk's slow nodes (s tau <= 1): the remainder is
/// below 1 / SERIES_TERMS! (4e-19) of their weight.
const SERIES_TERMS: usize = 20;

/// a_m = sum_j c_j (-s_j)^m / m!, so that sum_j c_j e^{-s_j tau} = sum_m a_m tau^m (LANES
/// nodes side by side, so that the loop vectorises; the padding has c = 0).
#[inline(always)]
fn taylor_coefficients(s: &[f64], c: &[f64]) -> [f64; SERIES_TERMS] {
    let inverse: [f64; SERIES_TERMS] = std::array::from_fn(|m| 1.0 / (m + 1) as f64);
    let mut lanes = [[0.0; LANES]; SERIES_TERMS];
    for (s, &c) in chunked(s, |s| s).iter().zip(&chunked(c, |c| c)) {
        let mut term = c;
        for (a, inverse) in lanes.iter_mut().zip(inverse) {
            for lane in 0..LANES {
                a[lane] += term[lane];
                term[lane] *= -s[lane] * inverse;
            }
        }
    }
    lanes.map(|a| a.iter().sum())
}

/// sum_m series_m tau^m at tau = k step, k = 0..count, LANES times at once (Horner's rule
/// is a chain of dependent steps; lanes side by side vectorise).
#[inline(always)]
fn series_on_grid(series: &[f64; SERIES_TERMS], step: f64, count: usize) -> Vec<f64> {
    let mut sums = vec![[0.0; LANES]; count.div_ceil(LANES)];
    for (chunk, lanes) in sums.iter_mut().enumerate() {
        let tau: [f64; LANES] = std::array::from_fn(|lane| (chunk * LANES + lane) as f64 * step);
        let mut sum = [series[SERIES_TERMS - 1]; LANES];
        for &a in series[..SERIES_TERMS - 1].iter().rev() {
            sum = std::array::from_fn(|lane| sum[lane] * tau[lane] + a);
        }
        *lanes = sum;
    }
    let mut sums = sums.into_flattened();
    sums.truncate(count);
    sums
}

impl<'a> GridWalk<'a> {
    fn new(solution: &'a Solution, step: f64, count: usize, whole: bool) -> Self {
        let (s, c) = (&solution.cut.s, &solution.cut.c);
        let last = step * count.saturating_sub(1) as f64;
        // A node costs one step a sample, the series SERIES_TERMS: worth it for more nodes.
        let slow = match s.partition_point(|&s| s * last <= 1.0) {
            slow if whole && slow > SERIES_TERMS => slow,
            _ => 0,
        };
        let slow_sums = if slow > 0 {
            simd::vectorised(SlowSeries {
                s: &s[..slow],
                c: &c[..slow],
                step,
                count,
            })
        } else {
            Vec::new()
        };
        Self {
            solution,
            pole_power: solution
                .terms
                .iter()
                .map(|t| t.residue * t.weight)
                .collect(),
            pole_ratio: solution.terms.iter().map(|t| (t.q * step).exp()).collect(),
            cut: simd::vectorised(WalkChunks {
                c: &c[slow..],
                s: &s[slow..],
                step,
            }),
            active: s.len() - slow,
            slow,
            slow_sums,
            k: 0,
            count,
            step,
        }
    }
}

simd::kernel! {
    /// The slow nodes' sums on the grid k step, k = 0..count.
    SlowSeries<'a> { s: &'a [f64], c: &'a [f64], step: f64, count: usize } -> Vec<f64> {
        series_on_grid(&taylor_coefficients(s, c), step, count)
    }
}

simd::kernel! {
    /// The walk's chunks at k = 0: the terms c_j and their ratios e^{-s_j step}.
    WalkChunks<'a> { c: &'a [f64], s: &'a [f64], step: f64 } -> Vec<WalkChunk> {
        // The ratios by `chunked`, whose loop vectorises (filling each chunk lane by lane does
        // not), then paired with the terms.
        let ratios = chunked(s, |s| decay(s * step));
        chunked(c, |c| c)
            .into_iter()
            .zip(ratios)
            .map(|(power, ratio)| WalkChunk { power, ratio })
            .collect()
    }
}

simd::kernel! {
    /// Each term c_j e^{-s_j tau}, into `terms`.
    FillTerms<'a> { terms: &'a mut [WalkChunk], s: &'a [f64], c: &'a [f64], tau: f64 } -> () {
        let slots = terms.iter_mut().flat_map(|chunk| chunk.power.iter_mut());
        for ((term, &s), &c) in slots.zip(s).zip(c) {
            *term = c * decay(s * tau);
        }
    }
}

/// Every this many samples the grid walk computes its exponentials afresh: the recurrences
/// round once a sample, so their error grows with the sample's index (to 2e-13 of the peak at
/// 4096 samples without restarts).
const RESTART: usize = 128;

impl GridWalk<'_> {
    /// Each term at scaled time `tau` evaluated directly, in place of its recurrence.
    fn restart(&mut self, tau: f64) {
        let solution = self.solution;
        for (power, term) in self.pole_power.iter_mut().zip(&solution.terms) {
            *power = term.residue * term.weight * (term.q * tau).exp();
        }
        let walked = self.slow..self.slow + self.active;
        let (s, c) = (&solution.cut.s[walked.clone()], &solution.cut.c[walked]);
        simd::vectorised(FillTerms {
            terms: &mut self.cut,
            s,
            c,
            tau,
        });
    }
}

impl Iterator for GridWalk<'_> {
    type Item = f64;

    fn next(&mut self) -> Option<f64> {
        if self.k >= self.count {
            return None;
        }
        let tau = self.k as f64 * self.step;
        let s = &self.solution.cut.s[self.slow..];
        while self.active > 0 && s[self.active - 1] * tau > NEGLIGIBLE_DECAY {
            self.active -= 1;
            // Zero rather than decay on: the term is negligible, and would turn subnormal.
            self.cut[self.active / LANES].power[self.active % LANES] = 0.0;
        }
        if self.k > 0 && self.k.is_multiple_of(RESTART) {
            self.restart(tau);
        }
        let mut value = self.slow_sums.get(self.k).copied().unwrap_or(0.0);
        for (power, ratio) in self.pole_power.iter_mut().zip(&self.pole_ratio) {
            value += power.re;
            *power *= ratio;
        }
        let chunks = self.active.div_ceil(LANES);
        let cut = simd::vectorised(SumAndAdvance {
            terms: &mut self.cut[..chunks],
        });
        self.k += 1;
        Some(value + cut)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.count.saturating_sub(self.k);
        (left, Some(left))
    }
}

simd::kernel! {
    /// The sum of the terms, then each term times its ratio.
    SumAndAdvance<'a> { terms: &'a mut [WalkChunk] } -> f64 {
        // Independent partial sums: one running sum would serialise on the add latency.
        let mut partial = [0.0f64; LANES];
        for WalkChunk { power, ratio } in terms.iter_mut() {
            let now = *power;
            for lane in 0..LANES {
                partial[lane] += now[lane];
            }
            *power = std::array::from_fn(|lane| now[lane] * ratio[lane]);
        }
        partial.iter().sum()
    }
}
