//! Quantiles of Student's t and of the chi-square distribution, from statrs:
//!
//! ```text
//! students_t_quantile(p, nu) = t  with  F_nu(t) = p,
//!     F_nu(t) = 1 - I_{nu / (nu + t^2)}(nu / 2, 1 / 2) / 2  for t > 0   (symmetric about 0)
//! chi_square_quantile(p, k)  = x  with  P(k / 2, x / 2) = p
//! ```
//!
//! (I the regularized incomplete beta function, P the regularized lower incomplete gamma
//! function.) statrs inverts the incomplete beta function for t, and runs a bracketed Newton
//! iteration on P for chi-square, which two Newton steps here polish on the tail probability
//! (1 - P in the upper half); both agree with 50-digit values to 1e-12 relative or better
//! (see the tests).

use statrs::distribution::{ChiSquared, Continuous, ContinuousCDF, StudentsT};

/// The `p` quantile of Student's t distribution with `dof` degrees of freedom (`dof` > 0, not
/// necessarily an integer); NaN when `p` is outside [0, 1] or `dof` is not positive. 0 gives
/// -inf and 1 gives +inf.
pub fn students_t_quantile(p: f64, dof: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, dof).map_or(f64::NAN, |t| t.inverse_cdf(p))
}

/// The `p` quantile of the chi-square distribution with `dof` degrees of freedom (`dof` > 0,
/// not necessarily an integer); NaN when `p` is outside [0, 1] or `dof` is not positive. 0
/// gives 0 and 1 gives +inf.
pub fn chi_square_quantile(p: f64, dof: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let Ok(chi) = ChiSquared::new(dof) else {
        return f64::NAN;
    };
    let mut x = chi.inverse_cdf(p);
    // statrs's Newton iteration on the distribution function stops near 1e-11 relative in the
    // upper tail (p = 0.999); two Newton steps on the tail's own probability, which keeps its
    // precision there, bring the quantile to rounding.
    for _ in 0..2 {
        let step = if p > 0.5 {
            // 1 - p is exact for p in [0.5, 1].
            (chi.sf(x) - (1.0 - p)) / chi.pdf(x)
        } else {
            (p - chi.cdf(x)) / chi.pdf(x)
        };
        if !step.is_finite() || x <= 0.0 {
            break;
        }
        x += step;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |got - want| <= 1e-12 |want|.
    fn assert_close(what: &str, got: f64, want: f64) {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{what}: {got} vs {want} (relative {:e})",
            (got - want).abs() / want.abs()
        );
    }

    #[test]
    // The golden values keep the 20 digits their source printed.
    #[allow(clippy::excessive_precision)]
    fn the_t_quantiles_match_50_digit_values() {
        // mpmath 1.4.1 at 50 digits: findroot of 1 - betainc(nu/2, 1/2, 0, nu/(nu+t^2),
        // regularized) / 2 = p (the tail's mirror for t < 0), at the f64 value of p, started
        // from scipy 1.17's stats.t.ppf; printed to 20 digits.
        for (p, dof, want) in [
            (0.975, 1.0, 12.706_204_736_174_693_314),
            (0.975, 2.0, 4.302_652_729_749_461_789_4),
            (0.975, 3.0, 3.182_446_305_283_708_435_9),
            (0.975, 5.0, 2.570_581_835_636_314_782_8),
            (0.975, 8.0, 2.306_004_135_204_166_114_3),
            (0.975, 10.0, 2.228_138_851_986_274_224_5),
            (0.975, 30.0, 2.042_272_456_301_237_887_8),
            (0.975, 196.0, 1.972_141_221_662_041_583_9),
            (0.975, 252.0, 1.969_422_365_366_269_825_6),
            (0.975, 1000.0, 1.962_339_080_826_408_103_9),
            (0.995, 4.0, 4.604_094_871_349_992_045_9),
            (0.025, 10.0, -2.228_138_851_986_274_715_7),
        ] {
            assert_close(&format!("t({p}, {dof})"), students_t_quantile(p, dof), want);
        }
        assert_eq!(students_t_quantile(0.5, 7.0), 0.0);
        assert!(students_t_quantile(1.5, 7.0).is_nan());
        assert!(students_t_quantile(0.975, 0.0).is_nan());
    }

    #[test]
    #[allow(clippy::excessive_precision)]
    fn the_chi_square_quantiles_match_50_digit_values() {
        // mpmath 1.4.1 at 50 digits: findroot of gammainc(k/2, 0, x/2, regularized) = p, at the
        // f64 value of p, started from scipy 1.17's stats.chi2.ppf; printed to 20 digits
        // (k = 2, p = 0.5 is 2 ln 2).
        for (p, dof, want) in [
            (0.999, 1.0, 10.827_566_170_662_730_649),
            (0.999, 3.0, 16.266_236_196_238_129_033),
            (0.999, 8.0, 26.124_481_558_376_139_222),
            (0.999, 10.0, 29.588_298_445_074_416_426),
            (0.999, 30.0, 59.703_064_304_429_927_656),
            (0.999, 100.0, 149.449_252_779_038_706_37),
            (0.999, 252.0, 327.108_176_310_016_343_31),
            (0.05, 4.0, 0.710_723_021_397_324_126_73),
            (0.5, 2.0, 1.386_294_361_119_890_618_8),
        ] {
            assert_close(
                &format!("chi-square({p}, {dof})"),
                chi_square_quantile(p, dof),
                want,
            );
        }
        assert!(chi_square_quantile(-0.1, 3.0).is_nan());
        assert!(chi_square_quantile(0.999, -1.0).is_nan());
    }
}
