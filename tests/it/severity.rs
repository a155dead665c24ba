//! Injury criteria against analytic pulses, a brute-force search, and published figures.

use crate::common::{case_body, relative};
use head_impact::contract::Request;
use head_impact::math::{normal_cdf, Rng};
use head_impact::severity::filter::{Coefficients, UNIFORM_TOLERANCE};
use head_impact::severity::hic::exact_hic_by_rows;
use head_impact::severity::risk::{NHTSA_LOGNORMAL, PRASAD_MERTZ};
use head_impact::severity::smooth::{hic_of_window, refine_hic, SmoothPulse};
use head_impact::severity::{
    cfc_filter, hic, ChannelFrequencyClass, Criteria, FilterError, Pulse, PulseError, HIC15_LIMIT,
    HIC36_LIMIT,
};
use std::f64::consts::PI;

fn pulse(time: Vec<f64>, acceleration: Vec<f64>) -> Pulse {
    Pulse::new(time, acceleration).expect("a valid pulse")
}

fn sampled(n: usize, duration: f64, mut a: impl FnMut(f64) -> f64) -> Pulse {
    let time: Vec<f64> = (0..n)
        .map(|k| duration * k as f64 / (n - 1) as f64)
        .collect();
    let acceleration = time.iter().map(|&t| a(t)).collect();
    pulse(time, acceleration)
}

/// Root of a continuous function with a sign change on [lo, hi], by bisection.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn square_pulse_hic_and_gsi_are_a_to_the_2_5_times_duration() {
    let (level, duration) = (60.0, 8e-3);
    let p = pulse(vec![0.0, duration], vec![level, level]);
    let c = Criteria::of(&p);
    let want = level.powf(2.5) * duration;
    for window in [c.hic15, c.hic36] {
        assert!(relative(window.value, want) < 1e-14, "{window:?} vs {want}");
        assert_eq!((window.t1, window.t2), (0.0, duration));
    }
    assert!(relative(c.gsi, want) < 1e-14, "{} vs {want}", c.gsi);
    let clip = c.clip_3ms.expect("8 ms record");
    assert_eq!((clip.continuous, clip.cumulative), (level, level));
    assert_eq!((c.peak.value, c.peak.time), (level, 0.0));
}

#[test]
fn square_pulse_longer_than_the_windows_is_limited_by_them() {
    let (level, duration) = (40.0, 50e-3);
    let p = pulse(vec![0.0, duration], vec![level, level]);
    let c = Criteria::of(&p);
    for (window, limit) in [(c.hic15, HIC15_LIMIT), (c.hic36, HIC36_LIMIT)] {
        assert!(
            relative(window.value, level.powf(2.5) * limit) < 1e-12,
            "{window:?}"
        );
        assert!(window.t2 - window.t1 <= limit * (1.0 + 1e-12));
    }
    assert!(relative(c.gsi, level.powf(2.5) * duration) < 1e-14);
}

/// The optimal window of a half-sine A sin(pi t / T): [u T, (1 - u) T] with
/// a(t1) = 0.6 mean, i.e. sin(pi u) = 1.2 cos(pi u) / (pi (1 - 2u)).
fn half_sine_optimum() -> f64 {
    bisect(
        |u| (PI * u).sin() - 1.2 * (PI * u).cos() / (PI * (1.0 - 2.0 * u)),
        1e-9,
        0.5 - 1e-9,
    )
}

fn half_sine_hic(level: f64, duration: f64, u: f64) -> f64 {
    let d = duration * (1.0 - 2.0 * u);
    let integral = level * duration / PI * 2.0 * (PI * u).cos();
    d * (integral / d).powf(2.5)
}

#[test]
fn half_sine_window_is_0_673_of_the_duration() {
    let u = half_sine_optimum();
    let fraction = 1.0 - 2.0 * u;
    // The issue quotes "0.673"; the optimality condition gives 0.67023 (a direct scan of H
    // over u agrees), so the quoted figure is good to 0.003 only.
    assert!((fraction - 0.670_23).abs() < 5e-6, "fraction {fraction}");
    let (level, duration) = (80.0, 10e-3);
    let want = half_sine_hic(level, duration, u);
    let n = 4001;
    let p = sampled(n, duration, |t| level * (PI * t / duration).sin());
    let c = Criteria::of(&p);
    // The interpolant differs from the sine by O(h^2): (pi h / T)^2 / 8 ~ 8e-8 relative.
    assert!(
        relative(c.hic15.value, want) < 1e-6,
        "{:?} vs {want}",
        c.hic15
    );
    assert!(
        c.hic15.value <= want * (1.0 + 1e-12),
        "a chord lies below the sine"
    );
    let h = duration / (n - 1) as f64;
    assert!((c.hic15.t1 - u * duration).abs() < h, "{:?}", c.hic15);
    assert!(
        (c.hic15.t2 - (1.0 - u) * duration).abs() < h,
        "{:?}",
        c.hic15
    );
    assert_eq!(c.hic15, c.hic36, "the whole pulse fits into both windows");
    // GSI = A^2.5 T / pi int_0^pi sin^2.5 = A^2.5 T B(7/4, 1/2) / pi; int_0^pi sin^2.5 x dx
    // = 1.7524538... (by the 16-point Gauss rule on 64 panels here, independently).
    let sine_integral: f64 = (0..64)
        .map(|k| {
            let (a, b) = (PI * k as f64 / 64.0, PI * (k + 1) as f64 / 64.0);
            gauss(|x| x.sin().powf(2.5), a, b)
        })
        .sum();
    let gsi = level.powf(2.5) * duration / PI * sine_integral;
    assert!(relative(c.gsi, gsi) < 1e-6, "{} vs {gsi}", c.gsi);
}

/// 5-point Gauss-Legendre (independent of the crate's rule).
fn gauss(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let nodes = [
        (0.0, 0.568_888_888_888_888_9),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    nodes.iter().map(|&(x, w)| w * f(m + r * x)).sum::<f64>() * r
}

#[test]
fn triangle_hic_is_exact_on_three_samples() {
    // a rises from 0 to A at T/2 and falls back; by symmetry t1 = u T, t2 = (1 - u) T with
    // a(t1) = 2 A u = 0.6 mean = 0.6 A (1 + 2u) / 2, so u = 3/14.
    let (level, duration) = (120.0, 6e-3);
    let p = pulse(vec![0.0, duration / 2.0, duration], vec![0.0, level, 0.0]);
    let c = Criteria::of(&p);
    let u = 3.0 / 14.0;
    let want = duration * (1.0 - 2.0 * u) * (level * (1.0 + 2.0 * u) / 2.0).powf(2.5);
    assert!(
        relative(c.hic15.value, want) < 1e-13,
        "{:?} vs {want}",
        c.hic15
    );
    assert!((c.hic15.t1 - u * duration).abs() < 1e-15);
    assert!((c.hic15.t2 - (1.0 - u) * duration).abs() < 1e-15);
    // GSI of a triangle: 2 (T/2) A^2.5 / 3.5.
    assert!(relative(c.gsi, duration * level.powf(2.5) / 3.5) < 1e-13);
    assert!(c.clip_3ms.is_some());
    assert_eq!((c.peak.value, c.peak.time), (level, duration / 2.0));
}

#[test]
fn windows_longer_than_the_pulse_and_zero_padding_change_nothing() {
    let (level, duration) = (120.0, 6e-3);
    let bare = Criteria::of(&pulse(
        vec![0.0, duration / 2.0, duration],
        vec![0.0, level, 0.0],
    ));
    let padded = Criteria::of(&pulse(
        vec![-0.02, 0.0, duration / 2.0, duration, 0.05],
        vec![0.0, 0.0, level, 0.0, 0.0],
    ));
    assert!(relative(bare.hic15.value, padded.hic15.value) < 1e-13);
    assert!(relative(bare.hic36.value, padded.hic36.value) < 1e-13);
    assert_eq!(bare.hic15.value, bare.hic36.value);
    assert!(relative(bare.gsi, padded.gsi) < 1e-13);
}

#[test]
fn a_half_sine_longer_than_36_ms_uses_windows_of_exactly_the_limit() {
    // 0.673 x 100 ms > 36 ms: both limits are active; the window is centred on the peak.
    let (level, duration) = (25.0, 100e-3);
    let n = 20001;
    let p = sampled(n, duration, |t| level * (PI * t / duration).sin());
    let c = Criteria::of(&p);
    for (window, limit) in [(c.hic15, HIC15_LIMIT), (c.hic36, HIC36_LIMIT)] {
        assert!(relative(window.t2 - window.t1, limit) < 1e-12, "{window:?}");
        let centre = 0.5 * (window.t1 + window.t2);
        assert!((centre - duration / 2.0).abs() < 1e-9, "{window:?}");
        let u = (duration - limit) / (2.0 * duration);
        let want = half_sine_hic(level, duration, u);
        assert!(relative(window.value, want) < 1e-7, "{window:?} vs {want}");
    }
    assert!(c.hic36.value > c.hic15.value);
}

#[test]
fn the_3_ms_clip_needs_3_ms_of_record() {
    let level = 70.0;
    for (duration, defined) in [(2.999e-3, false), (3.0e-3, true), (3.001e-3, true)] {
        let p = sampled(6001, duration, |t| level * (PI * t / duration).sin());
        let clip = Criteria::of(&p).clip_3ms;
        assert_eq!(clip.is_some(), defined, "duration {duration}");
        if let Some(clip) = clip {
            // Held for 3 ms around the peak: from t = (T - W)/2, level A cos(pi W / (2 T)).
            let want = level * (PI * 3e-3 / (2.0 * duration)).cos();
            assert!(
                (clip.continuous - want).abs() < 1e-6 * level,
                "{clip:?} vs {want}"
            );
            assert!(
                (clip.cumulative - want).abs() < 1e-6 * level,
                "{clip:?} vs {want}"
            );
        }
    }
}

#[test]
fn continuous_and_cumulative_clips_differ_on_two_separate_plateaus() {
    // Two 2 ms plateaus at 50 g with a 1 ms dip to 10 g between them (0.01 ms ramps).
    let r = 1e-5;
    let time = vec![0.0, r, 2e-3, 2e-3 + r, 3e-3, 3e-3 + r, 5e-3, 5e-3 + r];
    let acceleration = vec![0.0, 50.0, 50.0, 10.0, 10.0, 50.0, 50.0, 0.0];
    let clip = Criteria::of(&pulse(time, acceleration)).clip_3ms.unwrap();
    // Cumulative: more than 3 ms at 50 g in total (4 ms).
    assert_eq!(clip.cumulative, 50.0);
    // Continuous: any 3 ms interval inside [0, 5 ms] meets the dip, whose floor is 10 g;
    // [2e-3 + r - ..] the best interval covers the dip fully: min is 10 g.
    assert!((clip.continuous - 10.0).abs() < 1e-9, "{clip:?}");
}

#[test]
fn negative_accelerations_count_as_documented() {
    // All negative: no window has a positive mean, GSI 0, peak the largest (least negative).
    let p = pulse(vec![0.0, 1e-3, 2e-3], vec![-5.0, -20.0, -1.0]);
    let c = Criteria::of(&p);
    assert_eq!(c.hic15.value, 0.0);
    assert_eq!((c.hic15.t1, c.hic15.t2), (0.0, 0.0));
    assert_eq!(c.gsi, 0.0);
    assert_eq!((c.peak.value, c.peak.time), (-1.0, 2e-3));
    // A triangle from -10 to +30 g and back: GSI counts only the part above 0.
    let p = pulse(vec![0.0, 1e-3, 2e-3], vec![-10.0, 30.0, -10.0]);
    let positive_width = 2.0 * 1e-3 * 30.0 / 40.0;
    let want = positive_width * 30f64.powf(2.5) / 3.5;
    assert!(relative(Criteria::of(&p).gsi, want) < 1e-13);
}

#[test]
fn pulse_errors_name_the_array_and_the_entry() {
    let errors = Pulse::new(vec![0.0], vec![1.0, 2.0]).unwrap_err();
    assert!(errors.contains(&PulseError::TooFewSamples(1)), "{errors:?}");
    assert!(matches!(
        errors[1],
        PulseError::LengthMismatch { time: 1, values: 2 }
    ));
    let errors = Pulse::new(vec![0.0, 1.0, 1.0], vec![0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(errors
        .iter()
        .any(|e| matches!(e, PulseError::NotIncreasing { index: 2, .. })));
    assert!(errors
        .iter()
        .any(|e| matches!(e, PulseError::NonFinite { index: 1, .. })));
}

// ---------------------------------------------------------------- brute force

/// A(t) of the interpolant, computed independently of the crate.
fn running_integral(time: &[f64], value: &[f64], t: f64) -> f64 {
    let mut total = 0.0;
    for k in 0..time.len() - 1 {
        let (t0, t1) = (time[k], time[k + 1]);
        if t <= t0 {
            break;
        }
        let end = t.min(t1);
        let slope = (value[k + 1] - value[k]) / (t1 - t0);
        let v_end = value[k] + slope * (end - t0);
        total += 0.5 * (end - t0) * (value[k] + v_end);
    }
    total
}

fn brute_force(time: &[f64], value: &[f64], limit: f64, cells: usize) -> (f64, f64) {
    let (start, end) = (time[0], time[time.len() - 1]);
    let delta = (end - start) / cells as f64;
    let grid: Vec<f64> = (0..=cells).map(|k| start + delta * k as f64).collect();
    let at: Vec<f64> = grid
        .iter()
        .map(|&t| running_integral(time, value, t))
        .collect();
    let h = |d: f64, rise: f64| {
        if d > 0.0 && rise > 0.0 {
            d * (rise / d).powf(2.5)
        } else {
            0.0
        }
    };
    let mut best: f64 = 0.0;
    for i in 0..=cells {
        for j in i + 1..=cells {
            let d = grid[j] - grid[i];
            if d > limit {
                break;
            }
            best = best.max(h(d, at[j] - at[i]));
        }
        // Windows of exactly the limit.
        if grid[i] + limit <= end {
            let rise = running_integral(time, value, grid[i] + limit) - at[i];
            best = best.max(h(limit, rise));
        }
    }
    (best, delta)
}

#[test]
fn random_pulses_match_a_brute_force_search() {
    let mut random = Rng::new(0x9e37_79b9_7f4a_7c15);
    for case in 0..24 {
        let n = 3 + (random.open01() * 30.0) as usize;
        let span = 4e-3 + random.open01() * 60e-3;
        let mut steps: Vec<f64> = (0..n - 1).map(|_| 0.1 + random.open01()).collect();
        let total: f64 = steps.iter().sum();
        steps.iter_mut().for_each(|s| *s *= span / total);
        let mut time = vec![0.0];
        for s in &steps {
            time.push(time.last().unwrap() + s);
        }
        let value: Vec<f64> = (0..n).map(|_| -30.0 + 150.0 * random.open01()).collect();
        let p = pulse(time.clone(), value.clone());
        let amax = value.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for limit in [HIC15_LIMIT, HIC36_LIMIT] {
            let exact = hic(&p, limit);
            let (brute, delta) = brute_force(&time, &value, limit, 1500);
            // The exact window is a real window: its H, recomputed independently, is the value.
            let d = exact.t2 - exact.t1;
            assert!(d <= limit * (1.0 + 1e-12), "case {case}: {exact:?}");
            if exact.value > 0.0 {
                let rise = running_integral(&time, &value, exact.t2)
                    - running_integral(&time, &value, exact.t1);
                let recomputed = d * (rise / d).powf(2.5);
                assert!(relative(recomputed, exact.value) < 1e-9, "case {case}");
            }
            // Never below a feasible grid window, and within the grid's reach of the best one:
            // |dH/dt| <= m^1.5 (1.5 |m| + 2.5 |a|) <= 4 amax^2.5 in each end.
            assert!(
                exact.value >= brute * (1.0 - 1e-12),
                "case {case}, L {limit}: exact {exact:?} < brute force {brute}"
            );
            let reach = 8.0 * amax.powf(2.5) * delta;
            assert!(
                exact.value - brute <= reach,
                "case {case}, L {limit}: exact {} brute {brute} reach {reach}",
                exact.value
            );
        }
    }
}

#[test]
fn a_long_dense_record_matches_the_row_search() {
    // 65536 samples at 100 kHz (0.66 s) of a noisy double bump: the branch and bound against
    // the previous row-by-row search (its cost is in benches/severity.rs, not asserted here).
    let mut random = Rng::new(42);
    let n = 65_536;
    let p = sampled(n, (n - 1) as f64 * 1e-5, |t| {
        let bump = |c: f64, w: f64, a: f64| a * (-((t - c) / w).powi(2)).exp();
        bump(0.2, 0.004, 90.0) + bump(0.45, 0.01, 60.0) + 5.0 * (random.open01() - 0.5)
    });
    for limit in [HIC15_LIMIT, HIC36_LIMIT] {
        let fast = hic(&p, limit);
        let rows = exact_hic_by_rows(p.time(), p.acceleration(), limit);
        assert!(
            relative(fast.value, rows.value) < 1e-12,
            "{fast:?} vs {rows:?}"
        );
        assert_is_a_maximizer(p.time(), p.acceleration(), limit, fast, rows.value, "dense");
    }
}

/// `window` is a feasible window whose H, recomputed independently, is `best`.
fn assert_is_a_maximizer(
    time: &[f64],
    value: &[f64],
    limit: f64,
    window: head_impact::severity::HicWindow,
    best: f64,
    case: &str,
) {
    let d = window.t2 - window.t1;
    if best == 0.0 {
        assert_eq!(window.value, 0.0, "{case}: {window:?}");
        return;
    }
    assert!(d > 0.0 && d <= limit * (1.0 + 1e-12), "{case}: {window:?}");
    assert!(
        time[0] <= window.t1 && window.t2 <= time[time.len() - 1],
        "{case}: {window:?}"
    );
    let rise = running_integral(time, value, window.t2) - running_integral(time, value, window.t1);
    let recomputed = d * (rise / d).powf(2.5);
    assert!(
        relative(recomputed, best) < 1e-9,
        "{case}: H of {window:?} is {recomputed}, best {best}"
    );
}

/// A random piecewise-linear pulse of one of several shapes (index `shape % 7`).
fn random_pulse(random: &mut Rng, shape: usize) -> (Vec<f64>, Vec<f64>) {
    let n = if random.open01() < 0.8 {
        2 + (random.open01() * 400.0) as usize
    } else {
        400 + (random.open01() * 2600.0) as usize
    };
    let span = [2e-3, 10e-3, 30e-3, 80e-3, 200e-3][(random.open01() * 5.0) as usize];
    let uniform = random.open01() < 0.5;
    let mut time = vec![0.0];
    for _ in 1..n {
        let step = if uniform {
            1.0
        } else if random.open01() < 0.1 {
            // Occasional very short or long steps.
            [1e-4, 30.0][(random.open01() * 2.0) as usize]
        } else {
            0.05 + random.open01()
        };
        time.push(time.last().unwrap() + step);
    }
    let last = *time.last().unwrap();
    time.iter_mut().for_each(|t| *t *= span / last);
    let s: Vec<f64> = time.iter().map(|t| t / span).collect();
    let humps: Vec<(f64, f64, f64)> = (0..1 + (random.open01() * 4.0) as usize)
        .map(|_| {
            (
                random.open01(),
                0.01 + 0.3 * random.open01(),
                -20.0 + 140.0 * random.open01(),
            )
        })
        .collect();
    let offset = -20.0 + 30.0 * random.open01();
    let value: Vec<f64> = (0..n)
        .map(|k| {
            let x = s[k];
            match shape % 7 {
                // Noise, partly negative.
                0 => -30.0 + 150.0 * random.open01(),
                // Several humps on an offset, with noise.
                1 => {
                    offset
                        + humps
                            .iter()
                            .map(|&(c, w, a)| a * (-((x - c) / w).powi(2)).exp())
                            .sum::<f64>()
                        + 5.0 * (random.open01() - 0.5)
                }
                // Plateaus: levels held over runs of samples (exact ties), steep steps.
                2 => (80.0 * (x * 7.0).floor().sin().abs()).round() - 10.0,
                // Spikes on a negative or zero baseline.
                3 => {
                    if random.open01() < 0.02 {
                        200.0 * random.open01()
                    } else {
                        offset.min(0.0)
                    }
                }
                // Many equal local maxima: a periodic pulse.
                4 => 60.0 * (PI * x * (1.0 + 10.0 * humps[0].0).floor()).sin().powi(2) - 5.0,
                // Quantized noise: many equal values and windows.
                5 => (random.open01() * 4.0).floor() * 20.0 - 20.0,
                // A single smooth hump, possibly longer than the limits.
                _ => humps[0].2.abs() * (PI * x).sin() + offset.min(0.0),
            }
        })
        .collect();
    (time, value)
}

#[test]
fn random_pulses_match_the_row_search() {
    let mut random = Rng::new(0x2545_f491_4f6c_dd1d);
    for case in 0..350 {
        let (time, value) = random_pulse(&mut random, case);
        let p = pulse(time.clone(), value.clone());
        for limit in [HIC15_LIMIT, HIC36_LIMIT] {
            let fast = hic(&p, limit);
            let rows = exact_hic_by_rows(&time, &value, limit);
            let name = format!(
                "case {case} (shape {}, n {}), L {limit}",
                case % 7,
                time.len()
            );
            assert!(
                relative(fast.value, rows.value) < 1e-12,
                "{name}: {fast:?} vs rows {rows:?}"
            );
            assert_is_a_maximizer(&time, &value, limit, fast, rows.value, &name);
        }
    }
}

// ---------------------------------------------------------------- smooth refinement

struct HalfSine {
    level: f64,
    duration: f64,
}

impl SmoothPulse for HalfSine {
    fn span(&self) -> (f64, f64) {
        (0.0, self.duration)
    }
    fn acceleration(&self, t: f64) -> f64 {
        self.level * (PI * t / self.duration).sin()
    }
    fn acceleration_rate(&self, t: f64) -> f64 {
        self.level * PI / self.duration * (PI * t / self.duration).cos()
    }
    fn integral(&self, t1: f64, t2: f64) -> f64 {
        let w = PI / self.duration;
        self.level / w * ((w * t1).cos() - (w * t2).cos())
    }
}

#[test]
fn refinement_finds_the_half_sine_optimum_to_rounding() {
    let u = half_sine_optimum();
    for (duration, limit) in [(10e-3, HIC15_LIMIT), (100e-3, HIC36_LIMIT)] {
        let sine = HalfSine {
            level: 80.0,
            duration,
        };
        let n = 257;
        let p = sampled(n, duration, |t| sine.acceleration(t));
        let guess = hic(&p, limit);
        let refined = refine_hic(&sine, guess, limit, duration / (n - 1) as f64);
        let u = if 1.0 - 2.0 * u > limit / duration {
            (duration - limit) / (2.0 * duration)
        } else {
            u
        };
        let want = half_sine_hic(80.0, duration, u);
        assert!(
            relative(refined.value, want) < 1e-12,
            "{refined:?} vs {want}"
        );
        assert!(
            (refined.t1 - u * duration).abs() < 1e-12 * duration,
            "{refined:?}"
        );
        assert!(refined.value >= hic_of_window(&sine, guess.t1, guess.t2));
    }
}

// ---------------------------------------------------------------- J211 filter

fn decibels(gain: f64) -> f64 {
    20.0 * gain.log10()
}

#[test]
fn j211_filter_is_3_db_down_near_1_667_cfc_and_flat_below_cfc() {
    for class in ChannelFrequencyClass::ALL {
        let cfc = class.number() as f64;
        let step = 1.0 / (100.0 * cfc); // 100 samples per CFC period: far above Nyquist needs
        let c = Coefficients::j211(class, step).unwrap();
        let both = |f: f64| c.gain(f, step).powi(2); // forward and backward
                                                     // The -3 dB point of the two passes, found by bisection on the response.
        let f3 = bisect(
            |f| decibels(both(f)) + 10.0 * 2f64.log10(),
            0.5 * cfc,
            3.0 * cfc,
        );
        assert!(
            (f3 / cfc - 1.667).abs() < 0.002,
            "CFC {cfc}: -3 dB at {}",
            f3 / cfc
        );
        // J211 channel corridor from 0.1 Hz to CFC: +0.5 / -1 dB.
        for k in 0..=50 {
            let f = 0.1 * (cfc / 0.1f64).powf(k as f64 / 50.0);
            let db = decibels(both(f));
            assert!((-1.0..=0.5).contains(&db), "CFC {cfc}: {db} dB at {f} Hz");
        }
        // At CFC itself: 1 / (1 + (1 / 2.0775)^4) = 0.9491, -0.454 dB.
        let at_cfc = decibels(both(cfc));
        assert!(
            (at_cfc + 0.454).abs() < 0.005,
            "CFC {cfc}: {at_cfc} dB at CFC"
        );
        // Well beyond: at 10 CFC the 4-pole roll-off gives about -40 dB per decade.
        assert!(decibels(both(10.0 * cfc)) < -25.0);
    }
}

#[test]
fn j211_filter_applied_to_sines_has_the_designed_gain_and_no_phase_shift() {
    let class = ChannelFrequencyClass::Cfc1000;
    let step = 1e-5; // 100 kHz
    let c = Coefficients::j211(class, step).unwrap();
    for f in [200.0, 1000.0, 1667.0, 4000.0] {
        let n = 20_000;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * step).collect();
        let x: Vec<f64> = time.iter().map(|t| (2.0 * PI * f * t).sin()).collect();
        let y = cfc_filter(&time, &x, class).unwrap();
        let want = c.gain(f, step).powi(2);
        // Away from the ends, y = want * x (zero phase).
        for k in (n / 4..3 * n / 4).step_by(37) {
            assert!(
                (y[k] - want * x[k]).abs() < 1e-6,
                "f {f}: y {} vs {}",
                y[k],
                want * x[k]
            );
        }
    }
    // A constant passes unchanged (steady-state start-up).
    let time: Vec<f64> = (0..100).map(|k| k as f64 * step).collect();
    let y = cfc_filter(&time, &[3.5; 100], class).unwrap();
    assert!(y.iter().all(|v| (v - 3.5).abs() < 1e-12), "{y:?}");
}

#[test]
fn j211_filter_refuses_non_uniform_or_too_sparse_samples() {
    let mut time: Vec<f64> = (0..10).map(|k| k as f64 * 1e-4).collect();
    time[5] += 1e-4 * 10.0 * UNIFORM_TOLERANCE;
    let e = cfc_filter(&time, &[0.0; 10], ChannelFrequencyClass::Cfc60).unwrap_err();
    assert!(matches!(e, FilterError::NonUniform { index: 4, .. }), "{e}");
    // 10 kHz is below 2 x 2.0775 x 1000 x ... no: 10 kHz > 4155 Hz is fine for CFC 1000,
    // but 4 kHz is not.
    let time: Vec<f64> = (0..10).map(|k| k as f64 * 2.5e-4).collect();
    let e = cfc_filter(&time, &[0.0; 10], ChannelFrequencyClass::Cfc1000).unwrap_err();
    assert!(matches!(e, FilterError::TooSlow { .. }), "{e}");
    assert!(cfc_filter(&time, &[0.0; 10], ChannelFrequencyClass::Cfc600).is_ok());
}

// ---------------------------------------------------------------- risk curves

fn level(curve: &head_impact::severity::RiskCurve, hic: f64, n: u8) -> f64 {
    curve
        .probabilities(hic)
        .into_iter()
        .find(|&(m, _)| m == n)
        .unwrap()
        .1
}

#[test]
fn risk_at_hic_700_matches_the_published_percentages() {
    // HIC15 = 700: 25.5 % AIS3+ (Prasad-Mertz), 11.2 % AIS3+ (NHTSA lognormal), as published.
    let logistic = level(&PRASAD_MERTZ, 700.0, 3);
    let lognormal = level(&NHTSA_LOGNORMAL, 700.0, 3);
    assert_eq!(format!("{:.1}", 100.0 * logistic), "25.5", "{logistic}");
    assert_eq!(format!("{:.1}", 100.0 * lognormal), "11.2", "{lognormal}");
    // The formulas themselves, written out here.
    let direct = 1.0 / (1.0 + (3.39 + 200.0 / 700.0 - 0.00372 * 700.0f64).exp());
    assert!(relative(logistic, direct) < 1e-15);
    let direct = normal_cdf((700f64.ln() - 7.45231) / 0.73998);
    assert!(relative(lognormal, direct) < 1e-15);
}

#[test]
fn risk_grows_with_hic_and_falls_with_the_ais_level() {
    for curve in [PRASAD_MERTZ, NHTSA_LOGNORMAL] {
        assert!(curve.probabilities(0.0).iter().all(|&(_, p)| p == 0.0));
        let mut previous = vec![0.0; curve.probabilities(1.0).len()];
        // Up to 2000; beyond it the published AIS4+ and AIS5+ logistic curves cross
        // (at HIC 4000: 0.99989 < 0.99991), a property of the coefficients.
        for hic in [50.0, 200.0, 700.0, 1000.0, 1500.0, 2000.0] {
            let now: Vec<f64> = curve.probabilities(hic).into_iter().map(|x| x.1).collect();
            for (k, (&p, &q)) in now.iter().zip(&previous).enumerate() {
                assert!(
                    p >= q && (0.0..=1.0).contains(&p),
                    "{} {hic} level {k}",
                    curve.name
                );
            }
            for pair in now.windows(2) {
                assert!(pair[0] >= pair[1], "{} at {hic}: {now:?}", curve.name);
            }
            previous = now;
        }
        assert_eq!(curve.hic_window, "HIC15");
    }
}

#[test]
fn the_rigid_head_hic_is_refined_beyond_its_resampling() {
    // Reference case 0: the refined HIC must agree with the chords of a 20001-sample
    // resampling (chord error ~5e-9) far better than the chords of 1025 samples do (~2e-6).
    let body = case_body(0);
    let request = head_impact::contract::ImpactRequest::from_json_slice(
        body.as_bytes(),
        crate::common::validator(),
    )
    .unwrap();
    let solution = head_impact::solver::Solution::new(request.scenario()).unwrap();
    let summary = solution.summary().unwrap();
    let refined =
        head_impact::service::contact_pulse::rigid_head_criteria(&solution, &summary, 4.5, None)
            .unwrap();
    let end = summary.contact_duration.unwrap();
    let chords = |n: usize| {
        let step = end / (n - 1) as f64;
        let force = solution.force_on_grid(step, n, summary.contact_duration);
        let time: Vec<f64> = (0..n).map(|k| (k as f64 * step).min(end)).collect();
        let a = force.iter().map(|f| f / (4.5 * 9.80665)).collect();
        hic(&pulse(time, a), HIC15_LIMIT)
    };
    let (coarse, fine) = (chords(1025), chords(20_001));
    let (e_coarse, e_fine) = (
        relative(coarse.value, refined.hic15.value),
        relative(fine.value, refined.hic15.value),
    );
    eprintln!(
        "refined {:?}; 1025 chords {e_coarse:e}; 20001 chords {e_fine:e}",
        refined.hic15
    );
    assert!(e_fine < 2e-8, "{e_fine:e}");
    assert!(e_fine < e_coarse / 50.0, "{e_fine:e} vs {e_coarse:e}");
}
