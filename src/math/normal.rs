//! The complementary error function and the standard normal distribution.
//!
//! ```text
//! erfc x   = 1 - erf x = 2/sqrt(pi) int_x^inf exp(-t^2) dt
//!            |x| < 2: 1 - 2/sqrt(pi) sum_n (-1)^n x^(2n+1) / (n! (2n+1))   (Maclaurin)
//!            x >= 2:  exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...))))
//!            x < 0:   2 - erfc(-x)
//! Phi(x)   = erfc(-x / sqrt 2) / 2
//! Phi^-1(p): Acklam's rational approximation, then one Halley step
//!            x <- x - u / (1 + x u / 2),  u = (Phi(x) - p) sqrt(2 pi) exp(x^2 / 2)
//! ```
//!
//! Phi goes through erfc so that it keeps its relative precision in the lower tail, and
//! Phi^-1 works in the lower half (p <= 1/2) and mirrors the upper one for the same reason.

/// The complementary error function, to about 1e-15 relative: the Maclaurin series of erf for
/// |x| < 2, the continued fraction of erfc (modified Lentz) beyond.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.0 {
        // erf x = 2/sqrt(pi) sum (-1)^n x^(2n+1) / (n! (2n+1))
        let (mut term, mut sum) = (x, x);
        let x2 = x * x;
        for n in 1..200 {
            term *= -x2 / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        return 1.0 - sum * std::f64::consts::FRAC_2_SQRT_PI;
    }
    // erfc x = exp(-x^2)/sqrt(pi) * 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + 2/(x + ...)))))
    // written as K(b0 + a1/(b1 + a2/(b2 + ...))) with b_k = x, a_k = k/2.
    let tiny = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for k in 1..500 {
        let a = k as f64 / 2.0;
        d = x + a * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = x + a / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / (f * std::f64::consts::PI.sqrt())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_and_phi_match_known_values() {
        // erfc(0.5), erfc(1), erfc(2.5), erfc(4) from tables (Abramowitz & Stegun 7.1).
        for (x, want) in [
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (2.5, 4.069_520_174_449_59e-4),
            (4.0, 1.541_725_790_028_002e-8),
        ] {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 1e-13,
                "erfc({x}) = {got}, want {want}"
            );
        }
        assert!((normal_cdf(1.959_963_984_540_054) - 0.975).abs() < 1e-15);
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-16);
    }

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
}
