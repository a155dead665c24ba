//! The uncertainty at a fit's end point: covariance, standard errors, correlations, the 95 %
//! intervals and identifiability (see the module's notes).

use super::map::{from_u, to_u};
use super::profile::profile_interval;
use super::search::{Evaluation, Search};
use crate::contract::fit::FitField;
use crate::math::students_t_quantile;
use nalgebra::DMatrix;

pub(super) struct Uncertainty {
    pub(super) standard_error: Vec<Option<f64>>,
    pub(super) interval: Vec<Option<[f64; 2]>>,
    pub(super) identifiable: Vec<bool>,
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
    if let Some(vt) = &svd.v_t {
        let largest = svd.singular_values.max();
        for (k, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma.is_nan() || sigma <= 1e-9 * largest {
                for (j, flag) in rank_deficient.iter_mut().enumerate() {
                    if vt[(k, j)].abs() > 0.1 {
                        *flag = true;
                    }
                }
            }
        }
    }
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
        correlation: vec![vec![None; p]; p],
    };
    let Some(c) = covariance else {
        return out;
    };
    for (i, &f) in fit.iter().enumerate() {
        let singular = rank_deficient[i] || singular_of[i];
        let se_u = c[(i, i)].sqrt();
        if singular || !se_u.is_finite() {
            continue;
        }
        let u = to_u(f, value(f), r_max);
        out.standard_error[i] = Some(slope(f).abs() * se_u);
        let (low, high) = (back(f, u - t * se_u), back(f, u + t * se_u));
        if low.is_finite() && high.is_finite() {
            out.interval[i] = Some([low.min(high), low.max(high)]);
            let profile = (t * se_u < std::f64::consts::LN_10)
                .then(|| profile_interval(problem, at, i, t * se_u, &c, 0.5 * t * t * s2))
                .flatten();
            if let Some([below, above]) = profile {
                let (low, high) = (back(f, u + below), back(f, u + above));
                out.interval[i] = Some([low.min(high), low.max(high)]);
                out.identifiable[i] = true;
            }
        }
        for j in 0..p {
            let r = c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt();
            out.correlation[i][j] =
                (r.is_finite() && !rank_deficient[j]).then_some(r.clamp(-1.0, 1.0));
        }
    }
    out
}
