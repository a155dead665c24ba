//! The uncertainty at a fit's end point: covariance, standard errors, correlations, the 95 %
//! intervals and identifiability (see the module's notes).

use super::map::{from_u, to_u};
use super::profile::{profile_interval, ProfileFailure, PROFILE_BUDGET};
use super::search::{Evaluation, Search};
use crate::contract::fit::FitField;
use crate::math::students_t_quantile;
use nalgebra::DMatrix;
use std::f64::consts::LN_10;

/// Where the covariance interval's half-width in u is below this, it is the interval: the
/// cost is quadratic over it to rounding level, and a profile cannot resolve a rise of the
/// cost that small (noise-free data fitted without sigma have residuals at rounding level).
const QUADRATIC_HALF_WIDTH: f64 = 1e-6;

/// Beyond this half-width in u (a factor 1000 either way) no interval is given: it would span
/// many decades and mean nothing.
const UNBOUNDED_HALF_WIDTH: f64 = 3.0 * LN_10;

pub(super) struct Uncertainty {
    pub(super) standard_error: Vec<Option<f64>>,
    pub(super) interval: Vec<Option<[f64; 2]>>,
    pub(super) identifiable: Vec<bool>,
    /// Why each parameter that is not identifiable is not, in words.
    pub(super) reason: Vec<Option<String>>,
    pub(super) correlation: Vec<Vec<Option<f64>>>,
}

/// Covariance, intervals and identifiability at the end point (see the module's notes).
pub(super) fn uncertainty(problem: &Search<'_>, at: &Evaluation) -> Uncertainty {
    let fit = &problem.map.fit;
    let p = fit.len();
    let n = at.residuals.len();
    let r_max = problem.map.r_max;
    // dvalue/du per field; the map to u and back is `to_u` and `from_u`.
    let value = |f: FitField| at.values.get(f);
    let slope = |f: FitField| match f {
        FitField::Gamma => value(f) * (1.0 - value(f)),
        FitField::Radius => value(f) * (1.0 - value(f) / r_max),
        _ => value(f),
    };
    let back = |f: FitField, u: f64| from_u(f, u, r_max);
    let ju = DMatrix::from_fn(n, p, |i, j| at.jacobian[(i, j)] * slope(fit[j]));
    let dof = n - p;
    let s2 = if problem.case.sigma.is_some() {
        1.0
    } else {
        2.0 * at.cost / dof as f64
    };
    // Column scaling for the rank test.
    let norms: Vec<f64> = (0..p).map(|j| ju.column(j).norm()).collect();
    let singular_of: Vec<bool> = norms.iter().map(|v| v.is_nan() || *v <= 0.0).collect();
    let scaled = DMatrix::from_fn(n, p, |i, j| {
        if norms[j] > 0.0 {
            ju[(i, j)] / norms[j]
        } else {
            0.0
        }
    });
    let svd = scaled.svd(true, true);
    let mut rank_deficient = vec![false; p];
    // The fields of each near-null direction: only a combination of them is fixed.
    let mut together: Vec<Vec<usize>> = Vec::new();
    if let Some(vt) = &svd.v_t {
        let largest = svd.singular_values.max();
        for (k, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma.is_nan() || sigma <= 1e-9 * largest {
                let group: Vec<usize> = (0..p).filter(|&j| vt[(k, j)].abs() > 0.1).collect();
                for &j in &group {
                    rank_deficient[j] = true;
                }
                together.push(group);
            }
        }
    }
    let name = |j: usize| fit[j].name();
    // C_u = (J_u^T J_u)^-1 s^2 by the pseudo-inverse of the scaled SVD.
    let covariance = svd.pseudo_inverse(1e-12).ok().map(|pinv| {
        let scaled_cov = &pinv * pinv.transpose();
        DMatrix::from_fn(p, p, |i, j| {
            if norms[i] > 0.0 && norms[j] > 0.0 {
                scaled_cov[(i, j)] / (norms[i] * norms[j]) * s2
            } else {
                f64::NAN
            }
        })
    });
    let t = students_t_quantile(0.975, dof as f64);
    let mut out = Uncertainty {
        standard_error: vec![None; p],
        interval: vec![None; p],
        identifiable: vec![false; p],
        reason: vec![None; p],
        correlation: vec![vec![None; p]; p],
    };
    let Some(c) = covariance else {
        out.reason = vec![Some("the covariance of the fit cannot be computed".to_owned()); p];
        return out;
    };
    // A field's interval is a valid one only when every other fitted field is fixed by the
    // data too: the profile re-fits the others from the end point, and one the data do not
    // fix sits where the search left it (often a bound), so the interval would be conditional
    // on that value. The cheap tests first: if one fails, no profile is run.
    let loose = |i: usize| {
        let half = t * c[(i, i)].sqrt();
        singular_of[i] || rank_deficient[i] || !half.is_finite() || half >= LN_10
    };
    let any_loose = (0..p).any(loose);
    // The profiles' evaluations, all fields together, on top of what the fit spent.
    let limit = problem.evaluations.get() + PROFILE_BUDGET;
    let mut unbounded = vec![false; p];
    for (i, &f) in fit.iter().enumerate() {
        let se_u = c[(i, i)].sqrt();
        if singular_of[i] {
            out.reason[i] = Some(
                "the fitted pulse does not change with it at the fitted value (its column of \
                 the Jacobian is zero)"
                    .to_owned(),
            );
            continue;
        }
        if rank_deficient[i] {
            let mut others: Vec<&str> = together
                .iter()
                .filter(|group| group.contains(&i))
                .flatten()
                .filter(|&&j| j != i)
                .map(|&j| name(j))
                .collect();
            others.sort_unstable();
            others.dedup();
            out.reason[i] = Some(if others.is_empty() {
                "the data cannot fix it: the fitted pulse barely changes with it; hold it fixed"
                    .to_owned()
            } else {
                format!(
                    "the data cannot fix it apart from {}: only a combination of them is \
                     determined; hold all but one of {}, {} fixed",
                    others.join(", "),
                    name(i),
                    others.join(", ")
                )
            });
            continue;
        }
        if !se_u.is_finite() {
            out.reason[i] = Some("its variance is not finite".to_owned());
            continue;
        }
        let v = value(f);
        let u = to_u(f, v, r_max);
        out.standard_error[i] = Some(slope(f).abs() * se_u);
        let half = t * se_u;
        // Each interval holds the estimate, whatever the rounding of the map and back.
        let around = |low: f64, high: f64| [low.min(high).min(v), low.max(high).max(v)];
        let (low, high) = (back(f, u - half), back(f, u + half));
        if half > UNBOUNDED_HALF_WIDTH || !low.is_finite() || !high.is_finite() {
            out.reason[i] = Some(
                "its 95 % covariance interval spans more than a factor 1000 either way: the \
                 data do not bound it, and no interval is given"
                    .to_owned(),
            );
        } else if half >= LN_10 {
            out.interval[i] = Some(around(low, high));
            out.reason[i] = Some(
                "its 95 % covariance interval spans more than a factor 10 either way: the data \
                 bound it only loosely"
                    .to_owned(),
            );
        } else if half < QUADRATIC_HALF_WIDTH {
            out.interval[i] = Some(around(low, high));
            out.identifiable[i] = true;
        } else if any_loose {
            // The covariance interval, conditional on the loose fields (reason set below).
            out.interval[i] = Some(around(low, high));
        } else {
            out.interval[i] = Some(around(low, high));
            match profile_interval(problem, at, i, half, &c, 0.5 * t * t * s2, limit) {
                Ok([below, above]) => {
                    out.interval[i] = Some(around(back(f, u + below), back(f, u + above)));
                    out.identifiable[i] = true;
                }
                Err(failure) => {
                    out.reason[i] = Some(failure.words().to_owned());
                    // Only a profile that does not close says the data leave the field
                    // loose; one cut short or failed leaves the others' profiles as they are.
                    unbounded[i] = failure == ProfileFailure::Unbounded;
                }
            }
        }
        for j in 0..p {
            let r = c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt();
            out.correlation[i][j] =
                (r.is_finite() && !rank_deficient[j]).then_some(r.clamp(-1.0, 1.0));
        }
    }
    // Every field the data fix, when another is not: its interval holds those at their fitted
    // values.
    let unfixed: Vec<&str> = (0..p)
        .filter(|&i| loose(i) || unbounded[i])
        .map(name)
        .collect();
    if !unfixed.is_empty() {
        let (value, it) = if unfixed.len() == 1 {
            ("value", "it")
        } else {
            ("values", "them")
        };
        let conditional = format!(
            "its interval holds only with {} at the fitted {value}, which the data do not fix: \
             hold {it} fixed at known values, or fit fewer fields",
            unfixed.join(", "),
        );
        for i in 0..p {
            if out.identifiable[i] || out.reason[i].is_none() {
                out.identifiable[i] = false;
                out.reason[i] = Some(conditional.clone());
            }
        }
    }
    out
}
