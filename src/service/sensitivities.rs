//! The `sensitivities` block of `POST /impact` (`"sensitivities": true`): the exact derivative
//! of each summary figure and of HIC15 with respect to every numeric request field, and the
//! elasticity d ln y / d ln x (see [`crate::solver::derivative`]).
//!
//! ```text
//! d peak_force       = dF(t_peak)                      (F' = 0 there)
//! d time_of_peak     = -dF'(t_peak) / F''(t_peak)
//! d contact_duration = -dF(T) / F'(T)
//! d impulse          = int_0^T dF dt                   (F(T) = 0)
//! d hic15            = 2.5 HIC15 dJ / J,  J = int_{t1}^{t2} F dt   (the best window fixed:
//!                      an interior maximum over t1, t2); d hic15 / d head_mass = -2.5 HIC15 / m
//! ```
//!
//! The fields are those of the scenario's model. In the rigid model `head.mass` moves the
//! force and divides it, so its HIC15 derivative is the sum of both terms; `head_mass` is the
//! shells model's only.

use crate::contract::answer::{HicResponse, Sensitivities, Sensitivity};
use crate::domain::{Model, Scenario};
use crate::solver::derivative::Parameter;
use crate::solver::{Solution, Summary};

/// The path of the head mass among the fields.
const HEAD_MASS: &str = "head_mass";

fn entry(derivative: Option<f64>, x: f64, y: f64) -> Option<Sensitivity> {
    let derivative = derivative.filter(|d| d.is_finite())?;
    let elasticity = (x != 0.0 && y != 0.0)
        .then(|| derivative * x / y)
        .filter(|e| e.is_finite());
    Some(Sensitivity {
        derivative,
        elasticity,
    })
}

/// The sensitivities of a solved scenario; `hic15` is the severity block's window.
pub fn sensitivities(
    scenario: &Scenario,
    solution: &Solution,
    summary: &Summary,
    hic15: &HicResponse,
    head_mass: f64,
) -> Sensitivities {
    let derivatives = solution.derivatives(scenario);
    let mut out = Sensitivities::default();
    let window = solution.force_integral(hic15.t1, hic15.t2, summary.contact_duration);
    let fields = scenario.model().fields();
    let figures = derivatives.summaries(fields, summary);
    let integrals = derivatives.integrals(fields, hic15.t1, hic15.t2);
    for ((&parameter, d), dj) in fields.iter().zip(figures).zip(integrals) {
        let path = parameter.path().to_owned();
        let x = scenario.get(parameter).unwrap_or(f64::NAN);
        out.peak_force.insert(
            path.clone(),
            entry(d.map(|d| d.peak_force), x, summary.peak_force),
        );
        out.time_of_peak.insert(
            path.clone(),
            entry(d.map(|d| d.time_of_peak), x, summary.time_of_peak),
        );
        out.contact_duration.insert(
            path.clone(),
            summary
                .contact_duration
                .and_then(|y| entry(d.and_then(|d| d.contact_duration), x, y)),
        );
        out.impulse.insert(
            path.clone(),
            entry(d.map(|d| d.impulse), x, summary.impulse),
        );
        // a = F / M1: the rigid head's mass also divides the force.
        let divides = if parameter == Parameter::HeadMass {
            -2.5 * hic15.value / head_mass
        } else {
            0.0
        };
        let hic = dj
            .filter(|_| hic15.value > 0.0 && window > 0.0)
            .map(|dj| 2.5 * hic15.value * dj / window + divides);
        out.hic15.insert(path, entry(hic, x, hic15.value));
    }
    if scenario.model() == Model::Rigid {
        return out;
    }
    // The head mass enters the severity block only.
    let unmoved = Some(Sensitivity {
        derivative: 0.0,
        elasticity: Some(0.0),
    });
    for figure in [&mut out.peak_force, &mut out.time_of_peak, &mut out.impulse] {
        figure.insert(HEAD_MASS.to_owned(), unmoved);
    }
    out.contact_duration
        .insert(HEAD_MASS.to_owned(), summary.contact_duration.and(unmoved));
    out.hic15.insert(
        HEAD_MASS.to_owned(),
        entry(
            (hic15.value > 0.0).then(|| -2.5 * hic15.value / head_mass),
            head_mass,
            hic15.value,
        ),
    );
    out
}
