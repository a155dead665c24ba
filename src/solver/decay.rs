//! e^{-x} for x >= 0, written so that loops over the cut nodes vectorise.
//!
//! ```text
//! x = k ln 2 + r,  |r| <= ln 2 / 2        (Cody-Waite, ln 2 split in two parts)
//! e^{-x} = 2^{-k} e^{-r},  e^{-r} by its Taylor polynomial of degree 13 (error < 1e-17)
//! ```
//!
//! Branch-free apart from clamping x to 700 (e^{-700} ~ 1e-304): callers only need e^{-x}
//! down to the level where a term is negligible, so that is exact enough everywhere.

/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
#[allow(clippy::excessive_precision)]
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
#[allow(clippy::excessive_precision)]
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// Taylor coefficients 1/n!, n = 0..13.
const TAYLOR: [f64; 14] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// e^{-x} for x >= 0 (x above 700 is treated as 700), to within 2 ulp.
#[inline(always)]
pub(crate) fn decay(x: f64) -> f64 {
    let x = x.min(700.0);
    // ROUNDER's last mantissa bit is worth 1, so the sum's bits are ROUNDER's plus k.
    let shifted = x * std::f64::consts::LOG2_E + ROUNDER;
    let k = shifted - ROUNDER;
    // e^{-x} = 2^-k e^{-r} with r = x - k ln 2, |r| <= 0.35.
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let m = -r;
    let mut p = TAYLOR[13];
    for &c in TAYLOR[..13].iter().rev() {
        p = p * m + c;
    }
    // k is an integer in [0, 1010]: 2^-k as an exponent field, by integer arithmetic on the
    // bits (a float-to-integer conversion would keep the loops that call this from vectorising).
    let k_bits = shifted.to_bits().wrapping_sub(ROUNDER.to_bits());
    let scale = f64::from_bits(1023u64.wrapping_sub(k_bits) << 52);
    p * scale
}

/// e^x for any x (clamped to [-708, 709], where e^x stays a normal number), to within 2 ulp:
/// the same reduction as [`decay`] with a signed k, branch-free so that loops vectorise.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    let shifted = x * std::f64::consts::LOG2_E + ROUNDER;
    let k = shifted - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = TAYLOR[13];
    for &c in TAYLOR[..13].iter().rev() {
        p = p * r + c;
    }
    // k in [-1022, 1023]: 2^k as an exponent field (two's complement wraps onto 1023 + k).
    let k_bits = shifted.to_bits().wrapping_sub(ROUNDER.to_bits());
    p * f64::from_bits(1023u64.wrapping_add(k_bits) << 52)
}

#[cfg(test)]
mod tests {
    use super::{decay, exp};

    #[test]
    fn exp_matches_libm_to_2_ulp() {
        let mut worst = 0.0f64;
        let mut x = -707.9f64;
        while x < 708.9 {
            for dx in [0.0, 1e-12, 0.3465735902799726, -0.34657359027997264] {
                let y = (x + dx).clamp(-708.0, 709.0);
                let expected = y.exp();
                worst = worst.max((exp(y) - expected).abs() / expected);
            }
            x += 0.0113;
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(-1e300) > 0.0 && exp(1e300).is_finite());
    }

    #[test]
    fn decay_matches_libm_to_2_ulp() {
        let mut worst = 0.0f64;
        let mut x = 0.0f64;
        // Up to the clamp at 700.
        while x < 699.6 {
            for dx in [0.0, 1e-12, 0.3465735902799726, 0.34657359027997264] {
                let y = x + dx;
                let expected = (-y).exp();
                let error = (decay(y) - expected).abs() / expected;
                worst = worst.max(error);
            }
            x += 0.0137;
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(decay(0.0), 1.0);
        assert!(decay(1e300) > 0.0 && decay(1e300) < 1e-303);
    }
}
