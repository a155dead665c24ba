//! Published injury-risk curves of HIC15.
//!
//! ```text
//! Prasad-Mertz logistic:  P(AIS >= n) = 1 / (1 + exp(a_n + 200 / HIC - b_n HIC)),  n = 1..6
//! NHTSA lognormal:        P(AIS >= n) = Phi((ln HIC - mu_n) / sigma_n),            n = 2, 3, 4
//! Phi(x) = erfc(-x / sqrt 2) / 2
//! ```
//!
//! Both curves are fitted to HIC15 (windows of at most 15 ms); P = 0 for HIC <= 0. Phi is
//! [`crate::math::normal_cdf`].

use crate::math::normal_cdf;

/// One risk curve: name, source and the AIS levels it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskCurve {
    /// Short name.
    pub name: &'static str,
    /// Identifier in column names (`prasad_mertz`): lower case, underscores.
    pub id: &'static str,
    /// Where the curve and its coefficients are published.
    pub citation: &'static str,
    /// The HIC variant the curve is fitted to.
    pub hic_window: &'static str,
    /// The curve's form.
    pub form: CurveForm,
}

/// The form and coefficients of a curve, one entry per AIS level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurveForm {
    /// (minimum AIS level n, a_n, b_n) of 1 / (1 + exp(a_n + 200 / HIC - b_n HIC)).
    Logistic(&'static [(u8, f64, f64)]),
    /// (minimum AIS level n, mu_n, sigma_n) of Phi((ln HIC - mu_n) / sigma_n).
    Lognormal(&'static [(u8, f64, f64)]),
}

/// The Prasad-Mertz curves.
pub const PRASAD_MERTZ: RiskCurve = RiskCurve {
    name: "Prasad-Mertz logistic",
    id: "prasad_mertz",
    citation: "Prasad P., Mertz H. J., The position of the United States delegation to the ISO \
               Working Group 6 on the use of HIC in the automotive environment, SAE Technical \
               Paper 851246 (1985); the form with the 200/HIC term, as used by NHTSA",
    hic_window: "HIC15",
    form: CurveForm::Logistic(&[
        (1, 1.54, 0.00650),
        (2, 2.49, 0.00483),
        (3, 3.39, 0.00372),
        (4, 4.90, 0.00351),
        (5, 7.82, 0.00429),
        (6, 12.24, 0.00565),
    ]),
};

/// The NHTSA lognormal curves of the 2008 US NCAP.
pub const NHTSA_LOGNORMAL: RiskCurve = RiskCurve {
    name: "NHTSA lognormal (2008 NCAP)",
    id: "nhtsa_lognormal",
    citation: "NHTSA, Consumer Information; New Car Assessment Program (the 2008 upgrade of \
               the US NCAP), Federal Register, July 2008: head injury risk from HIC15",
    hic_window: "HIC15",
    form: CurveForm::Lognormal(&[
        (2, 6.96352, 0.84664),
        (3, 7.45231, 0.73998),
        (4, 7.65605, 0.60580),
    ]),
};

/// Every curve the service reports.
pub const CURVES: [RiskCurve; 2] = [PRASAD_MERTZ, NHTSA_LOGNORMAL];

impl RiskCurve {
    /// (minimum AIS level, probability) for each level of the curve at this HIC.
    pub fn probabilities(&self, hic: f64) -> Vec<(u8, f64)> {
        match self.form {
            CurveForm::Logistic(levels) => levels
                .iter()
                .map(|&(n, a, b)| {
                    let p = if hic > 0.0 {
                        1.0 / (1.0 + (a + 200.0 / hic - b * hic).exp())
                    } else {
                        0.0
                    };
                    (n, p)
                })
                .collect(),
            CurveForm::Lognormal(levels) => levels
                .iter()
                .map(|&(n, mu, sigma)| {
                    let p = if hic > 0.0 {
                        normal_cdf((hic.ln() - mu) / sigma)
                    } else {
                        0.0
                    };
                    (n, p)
                })
                .collect(),
        }
    }
}
