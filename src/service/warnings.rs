//! The `warnings` of an `/impact` answer: what the answer's figures describe, and inputs that
//! look like unit mistakes. None of them refuses the request: a warning is a remark beside a
//! full answer, and its code is part of the contract ([`WarningCode`]).
//!
//! ```text
//! shock_stage_only      every shells answer: its pulse is the contact domains' shock stage
//! contact_not_ended     contact_duration is null: the figures are over [0, horizon]
//! velocity_units        |V02 - V01| > 30 m/s (a crash at 108 km/h; 30 "m/s" is often km/h)
//! youngs_modulus_units  a shell's E < 1e6 Pa (softer than foam: GPa or MPa given as Pa?)
//! thick_shell           a shell's h > R / 2 (the thin-shell theory assumes h << R)
//! head_mass_units       a rigid head.mass outside 1 to 20 kg (an adult head is 3.5 to 5.5 kg)
//! ```

use crate::contract::answer::{Warning, WarningCode};
use crate::domain::{Bodies, Num, Scenario};
use crate::solver::Summary;

/// Closing speeds above this (m/s) are flagged: 30 m/s is 108 km/h.
const FAST_CLOSING: f64 = 30.0;
/// Young's moduli below this (Pa) are flagged.
const SOFT_MODULUS: f64 = 1e6;
/// Rigid head masses outside this range (kg) are flagged.
const HEAD_MASSES: (f64, f64) = (1.0, 20.0);

fn warning(code: WarningCode, field: Option<&str>, message: String) -> Warning {
    Warning {
        code,
        field: field.map(str::to_owned),
        message,
    }
}

/// The warnings of a solved scenario, in a fixed order: the model's, the contact's, then the
/// fields' in the order of the request.
pub fn warnings(scenario: &Scenario, summary: &Summary) -> Vec<Warning> {
    let mut out = Vec::new();
    if let Bodies::Shells { .. } = scenario.bodies() {
        out.push(warning(
            WarningCode::ShockStageOnly,
            None,
            "the shells model answers the shock stage: the contact domains (grams) over \
             microseconds, which carry a small part of the impact's momentum, so the severity \
             figures are not those of a whole impact; \"model\": \"rigid\" answers the whole \
             impact"
                .to_owned(),
        ));
    }
    if summary.contact_duration.is_none() {
        out.push(warning(
            WarningCode::ContactNotEnded,
            None,
            format!(
                "the contact does not end within the horizon {} s: the figures are over \
                 [0, horizon]",
                Num(summary.horizon)
            ),
        ));
    }
    let (head_velocity, impactor_velocity) = scenario.velocities();
    let closing = impactor_velocity - head_velocity;
    if closing > FAST_CLOSING {
        out.push(warning(
            WarningCode::VelocityUnits,
            Some("impactor.velocity"),
            format!(
                "the closing speed is {} m/s ({} km/h); was a speed in km/h given as m/s?",
                Num(closing),
                Num(closing * 3.6)
            ),
        ));
    }
    match scenario.bodies() {
        Bodies::Shells { head, impactor } => {
            for (name, shell) in [("head", head), ("impactor", impactor)] {
                if shell.youngs_modulus() < SOFT_MODULUS {
                    out.push(warning(
                        WarningCode::YoungsModulusUnits,
                        Some(&format!("{name}.youngs_modulus")),
                        format!(
                            "{} Pa is softer than foam; was a modulus in GPa or MPa given as Pa?",
                            Num(shell.youngs_modulus())
                        ),
                    ));
                }
                if shell.thickness() > 0.5 * shell.radius() {
                    out.push(warning(
                        WarningCode::ThickShell,
                        Some(&format!("{name}.thickness")),
                        format!(
                            "{} m is more than half the radius {} m: the model's thin-shell \
                             theory assumes a thickness much smaller than the radius",
                            Num(shell.thickness()),
                            Num(shell.radius())
                        ),
                    ));
                }
            }
        }
        Bodies::Rigid { head, .. } => {
            let mass = head.mass();
            if !(HEAD_MASSES.0..=HEAD_MASSES.1).contains(&mass) {
                out.push(warning(
                    WarningCode::HeadMassUnits,
                    Some("head.mass"),
                    format!(
                        "{} kg is outside 1 to 20 kg (an adult head is 3.5 to 5.5 kg); was a \
                         mass in grams, or of the whole body, given?",
                        Num(mass)
                    ),
                ));
            }
        }
    }
    out
}
