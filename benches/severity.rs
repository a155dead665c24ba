//! `hic15`: the exact HIC15 search on (a) a 65536-sample half-sine of 10 ms (every sample in
//! one window), (b) a 4000-sample 200 ms crash-like record (humps, a negative dip, noise),
//! (c) adversarial 65536-sample records: within one window uniform noise, quantized noise with
//! negative parts, an 8 ms plateau; over 100 ms (longer than the window) a constant level
//! (every window of exactly 15 ms ties), the same with 1e-7 g of noise, a comb of spikes
//! every 50 samples (near-ties everywhere), 40 equal humps over 200 ms (equal local maxima),
//! 0.66 s of noise between -50 and 50 g; and the README's 65536-sample double bump at 100 kHz
//! (also under `hic36`). `hic15_rows` runs the previous row-by-row search on
//! the 4000-sample record for comparison.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use head_impact::severity::hic::exact_hic_by_rows;
use head_impact::severity::{hic, Pulse, HIC15_LIMIT, HIC36_LIMIT};
use std::f64::consts::PI;
use std::hint::black_box;

/// xorshift64*: a fixed, dependency-free sequence in [0, 1).
struct Random(u64);
impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn sampled(n: usize, duration: f64, mut a: impl FnMut(f64) -> f64) -> Pulse {
    let time: Vec<f64> = (0..n)
        .map(|k| duration * k as f64 / (n - 1) as f64)
        .collect();
    let acceleration = time.iter().map(|&t| a(t)).collect();
    Pulse::new(time, acceleration).expect("a valid pulse")
}

fn pulses() -> Vec<(&'static str, Pulse)> {
    let mut random = Random(42);
    let half_sine = sampled(65_536, 10e-3, |t| 80.0 * (PI * t / 10e-3).sin());
    let crash = sampled(4000, 200e-3, |t| {
        let bump = |c: f64, w: f64, a: f64| a * (-((t - c) / w).powi(2)).exp();
        bump(0.06, 0.008, 70.0) + bump(0.09, 0.004, 55.0) + bump(0.14, 0.012, 30.0)
            - bump(0.11, 0.005, 15.0)
            + 4.0 * (random.next() - 0.5)
    });
    let noise = sampled(65_536, 10e-3, |_| 100.0 * random.next());
    let plateau = sampled(65_536, 10e-3, |t| {
        if (1e-3..9e-3).contains(&t) {
            50.0
        } else {
            0.0
        }
    });
    let quantized = sampled(65_536, 14e-3, |_| {
        (random.next() * 4.0).floor() * 20.0 - 20.0
    });
    let humps = sampled(65_536, 200e-3, |t| {
        60.0 * (PI * t / 5e-3).sin().powi(2) - 5.0
    });
    let noise_long = sampled(65_536, 0.65535, |_| 100.0 * random.next() - 50.0);
    let mut k = 0usize;
    let comb = sampled(65_536, 100e-3, |_| {
        k += 1;
        if k.is_multiple_of(50) {
            400.0
        } else {
            40.0
        }
    });
    let plateau_long = sampled(65_536, 100e-3, |_| 50.0);
    let near_plateau = sampled(65_536, 100e-3, |_| 50.0 + 1e-7 * random.next());
    // The README's record: 65536 samples at 100 kHz (0.66 s) of a noisy double bump.
    let double_bump = sampled(65_536, 0.65535, |t| {
        let bump = |c: f64, w: f64, a: f64| a * (-((t - c) / w).powi(2)).exp();
        bump(0.2, 0.004, 90.0) + bump(0.45, 0.01, 60.0) + 5.0 * (random.next() - 0.5)
    });
    vec![
        ("half_sine_65536", half_sine),
        ("crash_4000", crash),
        ("noise_65536", noise),
        ("quantized_65536", quantized),
        ("plateau_65536", plateau),
        ("plateau_long_65536", plateau_long),
        ("near_plateau_65536", near_plateau),
        ("comb_65536", comb),
        ("humps_65536", humps),
        ("noise_long_65536", noise_long),
        ("double_bump_65536", double_bump),
    ]
}

fn bench(c: &mut Criterion) {
    let pulses = pulses();
    let mut group = c.benchmark_group("hic15");
    group.sample_size(20);
    for (name, pulse) in &pulses {
        group.bench_with_input(BenchmarkId::from_parameter(name), pulse, |b, p| {
            b.iter(|| hic(black_box(p), HIC15_LIMIT))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("hic36");
    group.sample_size(20);
    let double_bump = &pulses.last().expect("pulses").1;
    group.bench_function("double_bump_65536", |b| {
        b.iter(|| hic(black_box(double_bump), HIC36_LIMIT))
    });
    group.finish();
    let mut group = c.benchmark_group("hic15_rows");
    group.sample_size(10);
    let crash = &pulses[1].1;
    group.bench_function("crash_4000", |b| {
        b.iter(|| exact_hic_by_rows(black_box(crash.time()), crash.acceleration(), HIC15_LIMIT))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
