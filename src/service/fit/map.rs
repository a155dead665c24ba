//! The fitted contact fields and their coordinates: [`Values`] holds the five fields,
//! [`Map`] maps the search coordinates z to them and back, and [`to_u`] / [`from_u`] give the
//! per-field scale u of the uncertainty. The formulas are in the module's notes.

use crate::contract::fit::FitField;
use crate::domain::Contact;

/// The fitted contact fields as values, in a fixed order: radius, e0, e_inf, gamma, tau_eps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Values {
    pub(super) radius: f64,
    pub(super) e0: f64,
    pub(super) e_inf: f64,
    pub(super) gamma: f64,
    pub(super) tau_eps: f64,
}

impl Values {
    pub(super) fn of(contact: &Contact) -> Self {
        Self {
            radius: contact.radius(),
            e0: contact.e0(),
            e_inf: contact.e_inf(),
            gamma: contact.gamma(),
            tau_eps: contact.tau_eps(),
        }
    }
    pub(super) fn get(&self, field: FitField) -> f64 {
        match field {
            FitField::Radius => self.radius,
            FitField::E0 => self.e0,
            FitField::EInf => self.e_inf,
            FitField::Gamma => self.gamma,
            FitField::TauEps => self.tau_eps,
        }
    }
    pub(super) fn set(&mut self, field: FitField, value: f64) {
        match field {
            FitField::Radius => self.radius = value,
            FitField::E0 => self.e0 = value,
            FitField::EInf => self.e_inf = value,
            FitField::Gamma => self.gamma = value,
            FitField::TauEps => self.tau_eps = value,
        }
    }
}

pub(super) fn logistic(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

pub(super) fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// The map between the search coordinates z (one per fitted field, in `fit` order) and the
/// contact values.
pub(super) struct Map {
    pub(super) fit: Vec<FitField>,
    pub(super) fixed: Values,
    /// The smaller shell radius.
    pub(super) r_max: f64,
}

impl Map {
    pub(super) fn has(&self, field: FitField) -> bool {
        self.fit.contains(&field)
    }

    /// Values and dvalue_f/dz_j (rows in the order of `fit`, columns of z).
    pub(super) fn values(&self, z: &[f64]) -> (Values, Vec<Vec<f64>>) {
        let p = self.fit.len();
        let index = |f: FitField| self.fit.iter().position(|&g| g == f);
        let mut v = self.fixed;
        let mut d = vec![vec![0.0; p]; p];
        if let Some(i) = index(FitField::Radius) {
            let l = logistic(z[i]);
            v.radius = self.r_max * l;
            d[i][i] = v.radius * (1.0 - l);
        }
        if let Some(i) = index(FitField::Gamma) {
            let l = logistic(z[i]);
            v.gamma = l;
            d[i][i] = l * (1.0 - l);
        }
        if let Some(i) = index(FitField::TauEps) {
            v.tau_eps = z[i].exp();
            d[i][i] = v.tau_eps;
        }
        match (index(FitField::E0), index(FitField::EInf)) {
            (Some(i), Some(j)) => {
                v.e_inf = z[j].exp();
                d[j][j] = v.e_inf;
                let l = logistic(z[i]);
                v.e0 = v.e_inf * l;
                d[i][i] = v.e0 * (1.0 - l);
                d[i][j] = v.e0;
            }
            (Some(i), None) => {
                let l = logistic(z[i]);
                v.e0 = v.e_inf * l;
                d[i][i] = v.e0 * (1.0 - l);
            }
            (None, Some(j)) => {
                let l = logistic(z[j]);
                v.e_inf = v.e0 / l;
                d[j][j] = -v.e_inf * (1.0 - l);
            }
            (None, None) => {}
        }
        (v, d)
    }

    /// Whether `field`'s coordinate is logistic (bounded both ways), not a logarithm: e_inf's
    /// is logistic only with e0 fixed (e_inf = e0 / logistic(z)).
    pub(super) fn is_logistic(&self, field: FitField) -> bool {
        match field {
            FitField::Radius | FitField::Gamma | FitField::E0 => true,
            FitField::TauEps => false,
            FitField::EInf => !self.has(FitField::E0),
        }
    }

    /// z of values (the inverse of [`Map::values`]).
    pub(super) fn coordinates(&self, v: &Values) -> Vec<f64> {
        self.fit
            .iter()
            .map(|&f| match f {
                FitField::Radius => logit(v.radius / self.r_max),
                FitField::Gamma => logit(v.gamma),
                FitField::TauEps => v.tau_eps.ln(),
                FitField::EInf if self.has(FitField::E0) => v.e_inf.ln(),
                FitField::EInf => logit(v.e0 / v.e_inf),
                FitField::E0 => logit(v.e0 / v.e_inf),
            })
            .collect()
    }
}

/// The per-field scale u of the uncertainty: ln of e0, e_inf, tau_eps; logit of gamma and of
/// radius / R_min.
pub(super) fn to_u(f: FitField, v: f64, r_max: f64) -> f64 {
    match f {
        FitField::Gamma => logit(v),
        FitField::Radius => logit(v / r_max),
        _ => v.ln(),
    }
}

pub(super) fn from_u(f: FitField, u: f64, r_max: f64) -> f64 {
    match f {
        FitField::Gamma => logistic(u),
        FitField::Radius => r_max * logistic(u),
        _ => u.exp(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_inverts_and_keeps_bounds() {
        let map = Map {
            fit: vec![
                FitField::E0,
                FitField::EInf,
                FitField::Gamma,
                FitField::TauEps,
            ],
            fixed: Values {
                radius: 0.01,
                e0: 5e9,
                e_inf: 6e9,
                gamma: 0.6,
                tau_eps: 1e-6,
            },
            r_max: 0.08,
        };
        let z = map.coordinates(&map.fixed);
        let (v, _) = map.values(&z);
        for f in &map.fit {
            assert!((v.get(*f) / map.fixed.get(*f) - 1.0).abs() < 1e-12);
        }
        let (far, _) = map.values(&[40.0, 3.0, 40.0, -50.0]);
        assert!(far.e0 <= far.e_inf && far.gamma <= 1.0 && far.tau_eps > 0.0);
    }
}
