//! The SAE J211-1 channel frequency class (CFC) filter, Appendix C: a 2nd-order Butterworth
//! low-pass run forward and then backward (4 poles, no phase shift).
//!
//! ```text
//! wd = 2 pi CFC 2.0775          T = sampling interval (s)
//! wa = sin(wd T / 2) / cos(wd T / 2)
//! a0 = wa^2 / (1 + sqrt2 wa + wa^2),   a1 = 2 a0,   a2 = a0
//! b1 = -2 (wa^2 - 1) / (1 + sqrt2 wa + wa^2)
//! b2 = (-1 + sqrt2 wa - wa^2) / (1 + sqrt2 wa + wa^2)
//! Y[t] = a0 X[t] + a1 X[t-1] + a2 X[t-2] + b1 Y[t-1] + b2 Y[t-2]
//! ```
//!
//! One pass has |H| = 1/sqrt(1 + (f / 2.0775 CFC)^4) at the digital frequency f (the
//! bilinear transform is pre-warped by wa), so the two passes give 1/(1 + (f / 2.0775 CFC)^4):
//! -0.45 dB at f = CFC and -3 dB at f = 0.8022 x 2.0775 CFC = 1.667 CFC.
//!
//! Start-up: each pass starts in the steady state of its first input value (X and Y before the
//! record equal to that value), so a constant record passes unchanged. The coefficients need
//! wd T < pi, i.e. a sampling rate above 2 x 2.0775 CFC; J211 recommends far more (at least
//! about 10 x CFC).
//!
//! Sources: SAE J211-1 (MAR95) Instrumentation for Impact Test, Part 1, Appendix C; ISO 6487
//! (same filter); the difference equation and forward-backward use are also documented by
//! FlexPro ("CFC filter calculation") and MATLAB File Exchange 61852 ("J211 Compliant filter").

/// What [`cfc_filter`] does, in one line (reported with every filtered answer).
pub const METHOD: &str = "SAE J211-1 Appendix C: 2nd-order Butterworth, forward then backward \
(4 poles, no phase shift); each pass starts in the steady state of its first sample";

/// The channel frequency classes accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChannelFrequencyClass {
    /// CFC 60 (e.g. vehicle structure displacement).
    Cfc60,
    /// CFC 180 (e.g. vehicle structure acceleration for integration).
    Cfc180,
    /// CFC 600 (e.g. thorax, pelvis acceleration).
    Cfc600,
    /// CFC 1000 (head acceleration).
    Cfc1000,
}

impl ChannelFrequencyClass {
    /// Every accepted class, smallest first.
    pub const ALL: [ChannelFrequencyClass; 4] = [
        ChannelFrequencyClass::Cfc60,
        ChannelFrequencyClass::Cfc180,
        ChannelFrequencyClass::Cfc600,
        ChannelFrequencyClass::Cfc1000,
    ];

    /// The class with this number (60, 180, 600 or 1000).
    pub fn from_number(number: u64) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.number() == number)
    }

    /// The class number (Hz), e.g. 1000.
    pub fn number(self) -> u64 {
        match self {
            ChannelFrequencyClass::Cfc60 => 60,
            ChannelFrequencyClass::Cfc180 => 180,
            ChannelFrequencyClass::Cfc600 => 600,
            ChannelFrequencyClass::Cfc1000 => 1000,
        }
    }
}

/// Why a record cannot be filtered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// The filter needs equally spaced samples.
    #[error(
        "the CFC filter needs uniformly sampled data: time step {index} is {step} s but the \
         mean step is {mean} s (allowed relative deviation {tolerance})"
    )]
    NonUniform {
        /// Index k of the step `time[k+1] - time[k]`.
        index: usize,
        /// That step (s).
        step: f64,
        /// Mean step (s).
        mean: f64,
        /// Allowed relative deviation.
        tolerance: f64,
    },
    /// The sampling rate is too low for the class.
    #[error(
        "the sampling rate {rate} Hz is too low for CFC {class}: the J211 coefficients need \
         more than 2 x 2.0775 x CFC = {required} Hz"
    )]
    TooSlow {
        /// Sampling rate 1 / mean step (Hz).
        rate: f64,
        /// The class.
        class: u64,
        /// The bound the rate must exceed (Hz).
        required: f64,
    },
}

/// Largest relative deviation of one time step from the mean step.
pub const UNIFORM_TOLERANCE: f64 = 1e-6;

/// The five coefficients of one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// a0 = a2.
    pub a0: f64,
    /// a1 = 2 a0.
    pub a1: f64,
    /// a2.
    pub a2: f64,
    /// b1.
    pub b1: f64,
    /// b2.
    pub b2: f64,
}

impl Coefficients {
    /// The J211 coefficients for `class` at sampling interval `step` (s).
    ///
    /// # Errors
    /// [`FilterError::TooSlow`] when the sampling rate is not above 2 x 2.0775 x CFC.
    pub fn j211(class: ChannelFrequencyClass, step: f64) -> Result<Self, FilterError> {
        let cfc = class.number() as f64;
        let wd = 2.0 * std::f64::consts::PI * cfc * 2.0775;
        let required = 2.0 * 2.0775 * cfc;
        if !(step > 0.0 && 1.0 / step > required) {
            return Err(FilterError::TooSlow {
                rate: 1.0 / step,
                class: class.number(),
                required,
            });
        }
        let wa = (wd * step / 2.0).sin() / (wd * step / 2.0).cos();
        let sqrt2 = std::f64::consts::SQRT_2;
        let denominator = 1.0 + sqrt2 * wa + wa * wa;
        let a0 = wa * wa / denominator;
        Ok(Self {
            a0,
            a1: 2.0 * a0,
            a2: a0,
            b1: -2.0 * (wa * wa - 1.0) / denominator,
            b2: (-1.0 + sqrt2 * wa - wa * wa) / denominator,
        })
    }

    /// |H| of one pass at frequency `frequency` (Hz) for sampling interval `step` (s).
    pub fn gain(&self, frequency: f64, step: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * frequency * step;
        let z1 = num_complex::Complex64::from_polar(1.0, -w);
        let z2 = z1 * z1;
        let numerator = self.a0 + self.a1 * z1 + self.a2 * z2;
        let denominator = 1.0 - self.b1 * z1 - self.b2 * z2;
        (numerator / denominator).norm()
    }

    /// One pass over `x`, starting in the steady state of x[0].
    fn pass(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else {
            return;
        };
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for sample in x.iter_mut() {
            let x0 = *sample;
            let y0 = self.a0 * x0 + self.a1 * x1 + self.a2 * x2 + self.b1 * y1 + self.b2 * y2;
            (x2, x1) = (x1, x0);
            (y2, y1) = (y1, y0);
            *sample = y0;
        }
    }
}

/// The mean time step, after checking that every step is within [`UNIFORM_TOLERANCE`] of it.
///
/// # Errors
/// [`FilterError::NonUniform`] naming the first step that deviates.
pub fn uniform_step(time: &[f64]) -> Result<f64, FilterError> {
    let n = time.len();
    let mean = (time[n - 1] - time[0]) / (n - 1) as f64;
    for k in 0..n - 1 {
        let step = time[k + 1] - time[k];
        if (step - mean).abs() > UNIFORM_TOLERANCE * mean {
            return Err(FilterError::NonUniform {
                index: k,
                step,
                mean,
                tolerance: UNIFORM_TOLERANCE,
            });
        }
    }
    Ok(mean)
}

/// Filters uniformly sampled `values` (at `time`) with the J211 filter of `class`, forward then
/// backward.
///
/// # Errors
/// [`FilterError`] for non-uniform sampling or a sampling rate too low for the class.
pub fn cfc_filter(
    time: &[f64],
    values: &[f64],
    class: ChannelFrequencyClass,
) -> Result<Vec<f64>, FilterError> {
    let step = uniform_step(time)?;
    let coefficients = Coefficients::j211(class, step)?;
    let mut out = values.to_vec();
    coefficients.pass(&mut out);
    out.reverse();
    coefficients.pass(&mut out);
    out.reverse();
    Ok(out)
}
