//! The crate's numerical building blocks, below every other layer: it imports nothing else of
//! the crate, so that the solver, the severity criteria and the services share one copy.
//!
//! - [`normal`]: the complementary error function, the standard normal distribution function
//!   and its inverse,
//!
//!   ```text
//!   erfc x   = 2/sqrt(pi) int_x^inf exp(-t^2) dt
//!   Phi(x)   = erfc(-x / sqrt 2) / 2
//!   Phi^-1   : Phi(Phi^-1(p)) = p
//!   ```
//!
//! - [`quantiles`]: exact quantiles of Student's t and of the chi-square distribution
//!   (statrs), for confidence intervals and goodness-of-fit tests;
//! - [`sobol`]: Sobol' first-order and total indices of a Saltelli design (the estimators of
//!   SALib's `sobol.analyze`), with bootstrap intervals;
//! - [`rng`]: the seeded random generator (xoshiro256** seeded by splitmix64), whose stream is
//!   fixed by this crate rather than by a dependency.

pub mod normal;
pub mod quantiles;
pub mod rng;
pub mod sobol;

pub use normal::{erfc, inverse_normal_cdf, normal_cdf};
pub use quantiles::{chi_square_quantile, students_t_quantile};
pub use rng::Rng;
