//! The 3 ms clip of a piecewise-linear acceleration, continuous and cumulative.
//!
//! ```text
//! continuous:  max L  such that  a(t) >= L  for all t in some [s, s + W]
//!              = max_s min_{[s, s + W]} a
//! cumulative:  max L  such that  measure{ t : a(t) >= L } >= W
//! W = 3 ms; undefined (None) when the record is shorter than W
//! ```
//!
//! Both left-hand conditions are monotone in L (true below the answer, false above), and for a
//! piecewise-linear a the run lengths and measures are exact sums over segments, so the level
//! is found by bisection between min a and max a to one rounding unit of max |a|. The sorted
//! sample values bracket it first, so that most bisection steps need no scan and the others
//! scan only the segments that can change the answer.

/// Length of the clip interval (s).
pub const CLIP_DURATION: f64 = 3e-3;

/// Longest interval on which a >= level, over `segments` (k: from sample k to k + 1) in order:
/// every segment that crosses the level must be among them (one wholly above or below it does
/// not change the runs).
fn longest_run(time: &[f64], value: &[f64], segments: &[usize], level: f64) -> f64 {
    let mut longest: f64 = 0.0;
    let mut start = (value[0] >= level).then_some(time[0]);
    for &k in segments {
        let (p, q, h) = (value[k], value[k + 1], time[k + 1] - time[k]);
        match (p >= level, q >= level) {
            (true, false) => {
                let cross = time[k] + h * (p - level) / (p - q);
                if let Some(s) = start.take() {
                    longest = longest.max(cross - s);
                }
            }
            (false, true) => start = Some(time[k] + h * (level - p) / (q - p)),
            _ => {}
        }
    }
    if let Some(s) = start {
        longest = longest.max(time[time.len() - 1] - s);
    }
    longest
}

/// Total time during which a >= level: `above` (s, the segments wholly above the level) plus
/// the sum over `segments`, which must hold every other segment not wholly below it.
fn total_time(time: &[f64], value: &[f64], segments: &[usize], above: f64, level: f64) -> f64 {
    let mut total = above;
    for &k in segments {
        let (p, q, h) = (value[k], value[k + 1], time[k + 1] - time[k]);
        total += match (p >= level, q >= level) {
            (true, true) => h,
            (true, false) => h * (p - level) / (p - q),
            (false, true) => h * (q - level) / (q - p),
            (false, false) => 0.0,
        };
    }
    total
}

/// sup { L : holds(L) } for a condition true at min and monotone, by bisection of [min a,
/// max a].
///
/// The sorted sample values bracket the answer first (a binary search over them), so that a
/// bisection level outside the bracket is decided without a scan. Between two sample values
/// `below` < `above` a segment wholly at or above `above` is above every level, one wholly at or
/// below `below` under it: neither changes with the level, so `holds(level, segments, above)`
/// reads only the segments that cross the bracket (two for a single pulse, once it is narrow)
/// and the time `above` (s) of those wholly above it. The bracket, and with it the segments
/// read, narrows at each step of the search.
fn highest_level(
    time: &[f64],
    value: &[f64],
    levels: &[f64],
    holds: impl Fn(f64, &[usize], f64) -> bool,
) -> f64 {
    let mut segments: Vec<usize> = (0..value.len() - 1).collect();
    let mut wholly_above = 0.0;
    let (mut lo, mut hi) = (levels[0], levels[levels.len() - 1]);
    if holds(hi, &segments, wholly_above) {
        return hi;
    }
    // holds(levels[low]), !holds(levels[high]).
    let (mut low, mut high) = (0, levels.len() - 1);
    while high - low > 1 {
        let middle = (low + high) / 2;
        if holds(levels[middle], &segments, wholly_above) {
            low = middle;
        } else {
            high = middle;
        }
        let (below, above) = (levels[low], levels[high]);
        segments.retain(|&k| {
            let (p, q) = (value[k], value[k + 1]);
            if p.min(q) >= above {
                wholly_above += time[k + 1] - time[k];
                false
            } else {
                p.max(q) > below
            }
        });
    }
    let (below, above) = (levels[low], levels[high]);
    let decide = |level: f64| {
        if level <= below {
            true
        } else if level >= above {
            false
        } else {
            holds(level, &segments, wholly_above)
        }
    };
    // Resolution: one rounding unit of the largest magnitude (bisection towards 0 would
    // otherwise walk through every binade down to the subnormals).
    let resolution = f64::EPSILON * lo.abs().max(hi.abs());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= resolution {
            break;
        }
        if decide(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// (continuous, cumulative) clip levels over `duration`, or None if the record is shorter.
pub(crate) fn clip(time: &[f64], value: &[f64], duration: f64) -> Option<(f64, f64)> {
    let span = time[time.len() - 1] - time[0];
    if span < duration {
        return None;
    }
    let mut levels = value.to_vec();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let continuous = highest_level(time, value, &levels, |level, segments, _| {
        longest_run(time, value, segments, level) >= duration
    });
    let cumulative = highest_level(time, value, &levels, |level, segments, above| {
        total_time(time, value, segments, above, level) >= duration
    });
    Some((continuous, cumulative))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain bisection: every level decided by a scan of every segment.
    fn plain(time: &[f64], value: &[f64], duration: f64) -> (f64, f64) {
        let all: Vec<usize> = (0..value.len() - 1).collect();
        let level = |holds: &dyn Fn(f64) -> bool| {
            let mut lo = value.iter().copied().fold(f64::INFINITY, f64::min);
            let mut hi = value.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if holds(hi) {
                return hi;
            }
            while hi - lo > f64::EPSILON * lo.abs().max(hi.abs()) {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if holds(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        (
            level(&|l| longest_run(time, value, &all, l) >= duration),
            level(&|l| total_time(time, value, &all, 0.0, l) >= duration),
        )
    }

    #[test]
    fn the_bracketed_bisection_agrees_with_the_plain_one() {
        let mut rng = crate::math::Rng::new(3);
        for case in 0..300 {
            let n = 3 + rng.below(300);
            let peaks = 1 + rng.below(4);
            let mut t = 0.0;
            let (mut time, mut value) = (Vec::new(), Vec::new());
            for k in 0..n {
                time.push(t);
                t += 1e-5 * (0.2 + rng.open01());
                let x = k as f64 / n as f64 * peaks as f64 * std::f64::consts::PI;
                // Pulses, plateaus (repeated values) and noise.
                let v = 100.0 * x.sin().abs()
                    + if case % 3 == 0 {
                        5.0 * rng.open01()
                    } else {
                        0.0
                    };
                value.push(if case % 5 == 0 { v.round() } else { v });
            }
            let duration = time[n - 1] * (0.05 + 0.9 * rng.open01());
            let (continuous, cumulative) = clip(&time, &value, duration).expect("long enough");
            let (c, m) = plain(&time, &value, duration);
            // The two sum the run lengths and times in another order: their rounding, at most
            // n eps of the record's span, moves a level by up to the steepest slope times it.
            let slope = (0..n - 1)
                .map(|k| ((value[k + 1] - value[k]) / (time[k + 1] - time[k])).abs())
                .fold(0.0, f64::max);
            let resolution =
                2.0 * f64::EPSILON * 105.0 + n as f64 * f64::EPSILON * time[n - 1] * slope;
            assert!(
                (continuous - c).abs() <= resolution,
                "case {case}: {continuous} against {c}"
            );
            assert!(
                (cumulative - m).abs() <= resolution,
                "case {case}: {cumulative} against {m}"
            );
        }
    }
}
