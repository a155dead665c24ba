//! Head injury criteria of an acceleration pulse: HIC15, HIC36, the Gadd Severity Index, the
//! 3 ms clip, the peak, and AIS risk curves. Pure mathematics; no HTTP.
//!
//! A [`Pulse`] is a validated record of samples (t_k, a_k), a in g (g0 = 9.80665 m/s^2),
//! read as its piecewise-linear interpolant. [`Criteria::of`] computes, exactly on that
//! interpolant:
//!
//! ```text
//! HIC_L  = max over t1 < t2 <= t1 + L of (t2 - t1) [ 1/(t2 - t1) int_t1^t2 a dt ]^2.5
//!          L = 15 ms (HIC15), 36 ms (HIC36); windows of exactly L included; a window whose
//!          mean is <= 0 counts as 0 (the power of a negative mean is not defined)
//! GSI    = int max(a, 0)^2.5 dt          negative accelerations contribute nothing
//! clip   = continuous: max L with a >= L throughout some 3 ms interval
//!          cumulative: max L with a >= L for 3 ms in total;  None if the record < 3 ms
//! peak   = max a_k and its time (the interpolant's maximum is at a sample)
//! ```
//!
//! [`smooth`] refines HIC windows on a differentiable pulse (the optimality condition
//! a(t1) = a(t2) = 0.6 mean), [`filter`] is the SAE J211 CFC filter, [`risk`] the curves.

pub mod clip;
pub mod filter;
pub mod hic;
pub(crate) mod quadrature;
pub mod risk;
pub mod smooth;

pub use clip::CLIP_DURATION;
pub use filter::{cfc_filter, ChannelFrequencyClass, FilterError};
pub use hic::HicWindow;
pub use risk::{RiskCurve, CURVES};

/// Standard gravity g0 (m/s^2): accelerations in g are a / g0.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Window limit of HIC15 (s).
pub const HIC15_LIMIT: f64 = 15e-3;
/// Window limit of HIC36 (s).
pub const HIC36_LIMIT: f64 = 36e-3;

/// Which input array a [`PulseError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PulseArray {
    /// The sample times.
    Time,
    /// The sample values (acceleration or force).
    Values,
}

/// Why samples do not make a pulse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PulseError {
    /// Fewer than two samples.
    #[error("must hold at least 2 samples, got {0}")]
    TooFewSamples(usize),
    /// Times and values differ in length.
    #[error("holds {values} values but time holds {time}; they must have the same length")]
    LengthMismatch {
        /// Number of times.
        time: usize,
        /// Number of values.
        values: usize,
    },
    /// A sample is NaN or infinite.
    #[error("entry {index} is not a finite number")]
    NonFinite {
        /// Which array.
        array: PulseArray,
        /// Index of the entry.
        index: usize,
    },
    /// `time[index] <= time[index - 1]`.
    #[error("must be strictly increasing: entry {index} ({value} s) is not greater than the one before ({previous} s)")]
    NotIncreasing {
        /// Index of the offending entry.
        index: usize,
        /// Its value (s).
        value: f64,
        /// The entry before it (s).
        previous: f64,
    },
}

impl PulseError {
    /// The array the error is about.
    pub fn array(&self) -> PulseArray {
        match self {
            PulseError::TooFewSamples(_) | PulseError::NotIncreasing { .. } => PulseArray::Time,
            PulseError::LengthMismatch { .. } => PulseArray::Values,
            PulseError::NonFinite { array, .. } => *array,
        }
    }
}

/// A record of accelerations (g) at strictly increasing times (s), at least 2 samples, all
/// finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulse {
    time: Vec<f64>,
    acceleration: Vec<f64>,
}

impl Pulse {
    /// Builds a pulse from times (s) and accelerations (g).
    ///
    /// # Errors
    /// Every [`PulseError`] found: fewer than 2 samples, a length mismatch, non-finite
    /// entries, times not strictly increasing.
    pub fn new(time: Vec<f64>, acceleration: Vec<f64>) -> Result<Self, Vec<PulseError>> {
        let mut errors = Vec::new();
        if time.len() < 2 {
            errors.push(PulseError::TooFewSamples(time.len()));
        }
        if acceleration.len() != time.len() {
            errors.push(PulseError::LengthMismatch {
                time: time.len(),
                values: acceleration.len(),
            });
        }
        for (array, list) in [
            (PulseArray::Time, &time),
            (PulseArray::Values, &acceleration),
        ] {
            if let Some(index) = list.iter().position(|v| !v.is_finite()) {
                errors.push(PulseError::NonFinite { array, index });
            }
        }
        if let Some(index) = (1..time.len())
            .find(|&k| time[k].partial_cmp(&time[k - 1]) != Some(std::cmp::Ordering::Greater))
        {
            if time[index].is_finite() && time[index - 1].is_finite() {
                errors.push(PulseError::NotIncreasing {
                    index,
                    value: time[index],
                    previous: time[index - 1],
                });
            }
        }
        if errors.is_empty() {
            Ok(Self { time, acceleration })
        } else {
            Err(errors)
        }
    }

    /// Sample times (s).
    pub fn time(&self) -> &[f64] {
        &self.time
    }
    /// Accelerations (g).
    pub fn acceleration(&self) -> &[f64] {
        &self.acceleration
    }
    /// t_last - t_first (s).
    pub fn duration(&self) -> f64 {
        self.time[self.time.len() - 1] - self.time[0]
    }

    /// The pulse after the SAE J211 filter of `class`.
    ///
    /// # Errors
    /// [`FilterError`] when the samples are not uniformly spaced or too sparse for the class.
    pub fn filtered(&self, class: ChannelFrequencyClass) -> Result<Self, FilterError> {
        let acceleration = cfc_filter(&self.time, &self.acceleration, class)?;
        Ok(Self {
            time: self.time.clone(),
            acceleration,
        })
    }
}

/// The 3 ms clip levels (g).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clip {
    /// Largest level held throughout some 3 ms interval (g).
    pub continuous: f64,
    /// Largest level exceeded for 3 ms in total (g).
    pub cumulative: f64,
}

/// The peak acceleration and its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Largest acceleration (g).
    pub value: f64,
    /// Its time (s), the first if it repeats.
    pub time: f64,
}

/// Every criterion of one pulse.
#[derive(Debug, Clone, PartialEq)]
pub struct Criteria {
    /// HIC over windows of at most 15 ms.
    pub hic15: HicWindow,
    /// HIC over windows of at most 36 ms.
    pub hic36: HicWindow,
    /// Gadd Severity Index (g^2.5 s).
    pub gsi: f64,
    /// The 3 ms clip; None when the record is shorter than 3 ms.
    pub clip_3ms: Option<Clip>,
    /// Peak acceleration.
    pub peak: Peak,
}

impl Criteria {
    /// Whether every figure is a finite number. A record of finite samples can still give an
    /// infinite HIC or GSI: a^2.5 overflows beyond about 1e123 g.
    pub fn is_finite(&self) -> bool {
        let clip = self
            .clip_3ms
            .is_none_or(|c| c.continuous.is_finite() && c.cumulative.is_finite());
        [
            self.hic15.value,
            self.hic36.value,
            self.gsi,
            self.peak.value,
        ]
        .iter()
        .all(|x| x.is_finite())
            && clip
    }

    /// Every criterion, exactly, on the piecewise-linear interpolant of `pulse`.
    pub fn of(pulse: &Pulse) -> Self {
        let (t, a) = (pulse.time(), pulse.acceleration());
        let hic15 = hic::exact_hic(t, a, HIC15_LIMIT);
        let hic36 = hic::exact_hic(t, a, HIC36_LIMIT);
        let (k, &value) = a
            .iter()
            .enumerate()
            .fold((0, &a[0]), |b, c| if c.1 > b.1 { c } else { b });
        Self {
            hic15,
            hic36,
            gsi: hic::gadd(t, a),
            clip_3ms: clip::clip(t, a, CLIP_DURATION).map(|(continuous, cumulative)| Clip {
                continuous,
                cumulative,
            }),
            peak: Peak { value, time: t[k] },
        }
    }
}

/// The exact HIC over windows of at most `limit` (s) of the piecewise-linear interpolant of
/// (`time`, `acceleration` in g). `time` must be strictly increasing with at least 2 samples
/// (as in a [`Pulse`]).
pub fn hic(pulse: &Pulse, limit: f64) -> HicWindow {
    hic::exact_hic(pulse.time(), pulse.acceleration(), limit)
}
