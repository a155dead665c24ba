//! `POST /fit` and `head-impact fit`: the contact law's parameters identified from a measured
//! force pulse by Levenberg-Marquardt, with their uncertainty (see [`crate::contract::fit`]).
//!
//! The files follow the method's steps: `map` (the fitted fields and their coordinates),
//! `search` (residuals and Jacobian at a point, the evaluation budget), `levenberg_marquardt`
//! (one refinement), `multistart` (the starts and the refinement of the cheapest), `profile`
//! and `uncertainty` (covariance, profile intervals, identifiability) and `run` (the entry
//! points and the answer). The t and chi-square quantiles are [`crate::math`]'s.
//!
//! # Method
//!
//! Residuals r_i = (F(t_i; theta) - y_i) / sigma_i (sigma_i = 1 when no sigma is given). The
//! search runs in unbounded coordinates z that keep the contract's bounds by construction:
//!
//! ```text
//! e_inf = e^z                 (e0 fixed: e_inf = e0 / logistic(z))
//! e0    = e_inf logistic(z)   (0 < e0 <= e_inf)
//! gamma = logistic(z)         (0 < gamma < 1)
//! tau_eps = e^z,  radius = R_min logistic(z)   (R_min: the smaller shell radius)
//! ```
//!
//! The Jacobian dF/dtheta is exact ([`crate::solver::derivative`]); dtheta/dz is analytic.
//! Steps solve (J^T J + lambda diag J^T J) dz = -J^T r (Cholesky, nalgebra), lambda by
//! Nielsen's rule. A field whose start is omitted is started from a small grid (gamma in
//! 0.3, 0.6, 0.9; tau_eps in decades around 1/Omega; e_inf from the initial slope
//! F'(0+) = e_inf (V02 - V01); e0 at 0.3 and 0.8 of e_inf; radius at 0.3, 0.6, 0.9 of R_min);
//! the three starts of lowest cost are refined and the best end point is kept. A refinement
//! from given starts that ends in a degenerate corner (a logistic coordinate beyond 15), a
//! poor fit (R^2 below 0.99, weighted) or does not converge is followed by one from the grid's
//! best start, unless a sigma was given and the end point's chi-square is below its 0.999
//! quantile: then the end point explains the data to within their noise, and is the answer (a
//! parameter the data cannot fix runs off to its bound, which `identifiable` reports). A fit
//! evaluates the residuals and Jacobian at most [`MAX_EVALUATIONS`] times over all its starts;
//! when that is spent, or the fit's deadline (its [`crate::service::cancel::Cancel`]'s, less
//! three of its slowest evaluations) is near, the best point so far is the answer with
//! `converged: false`.
//!
//! # Uncertainty
//!
//! At the end point, with u the per-field scale (ln of e0, e_inf, tau_eps; logit of gamma and
//! of radius / R_min) and J_u = dr/du: C_u = (J_u^T J_u)^-1 s^2, s^2 = 1 when sigma is given,
//! else sum r_i^2 / (n - p). standard_error = |dtheta/du| sqrt(C_u,ii) (the delta method);
//! the correlation is C_u's. The covariance interval u +- t_{0.975, n-p} sqrt(C_u,ii), mapped
//! back, is where the search for the profile-likelihood interval starts: at each end the field
//! is held and the other fitted fields re-fitted, until the cost has risen by t^2 s^2 / 2
//! (`profile_interval`; these re-fits come on top of the fit's evaluations, at most 600 for
//! all of one fit's profiles together). The profile interval follows a curved or skewed cost
//! valley that the covariance interval misses; docs/fit.md gives how often the intervals
//! cover the truth under 1 % noise.
//!
//! A parameter is identifiable, and its interval is the profile's, when J_u (columns scaled to
//! unit length) has no singular value below 1e-9 of the largest with a component of that
//! parameter above 0.1, the covariance interval's half-width in u is below ln 10 (within a
//! factor 10 either way), and the profile's ends are found, each within ln 10 in u, before the
//! evaluations run out. A half-width below 1e-6 in u is the interval itself: the cost is
//! quadratic over it, and its rise there is at rounding level for noise-free data fitted
//! without sigma. Otherwise the covariance interval is given (none beyond 3 ln 10, a factor
//! 1000), `identifiable` is false and `reason` names the test that failed. Every interval
//! holds its estimate.
//!
//! The tests on J_u come first, for every field, and a field is identifiable only when every
//! fitted field passes them and no profile runs past ln 10: a field the data do not fix stays
//! where the search left it (often at a bound), and the others' intervals would hold only with
//! it there. With `sigma` these tests read the model's Fisher information J^T J at the
//! estimate, not the residuals; the profile reads the data. A profile's re-fit stops once the
//! decrease the Gauss-Newton model still predicts is below 1e-3 of the rise it measures.

mod levenberg_marquardt;
mod map;
mod multistart;
mod profile;
mod run;
mod search;
mod uncertainty;

pub use run::{fit, fit_body};
pub use search::{MAX_EVALUATIONS, TIME_LIMIT};
