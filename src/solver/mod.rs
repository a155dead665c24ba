//! Contact force of two colliding fractionally damped spherical shells (skeleton, in progress).

use crate::model::Scenario;
use num_complex::Complex64;

/// Why the solver declined to answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A computed quantity was not finite.
    #[error("the solver produced a non-finite {0} for these parameters")]
    NonFinite(&'static str),
}

/// Summary figures of the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub peak_force: f64,
    pub time_of_peak: f64,
    pub contact_duration: Option<f64>,
    pub impulse: f64,
    pub horizon: f64,
}

/// The solved scenario.
#[derive(Debug, Clone)]
pub struct Solution {
    poles: Vec<Complex64>,
}

impl Solution {
    pub fn new(_scenario: &Scenario) -> Result<Self, SolveError> {
        unimplemented!("solver in progress")
    }
    pub fn summary(&self) -> Result<Summary, SolveError> {
        unimplemented!("solver in progress")
    }
    pub fn force_on_grid(&self, _step: f64, _samples: usize, _end: Option<f64>) -> Vec<f64> {
        unimplemented!("solver in progress")
    }
    pub fn contact_force(&self, _t: f64, _end: Option<f64>) -> f64 {
        unimplemented!("solver in progress")
    }
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }
}
