//! One validated impact computation: the scenario, the output times and the head mass. Its
//! equality and hash are the canonical cache key of a request.

use super::error::{FieldError, Num};
use super::fields::Model;
use super::scenario::{Bodies, Scenario};
use std::hash::{Hash, Hasher};

/// Which times the force history is reported at.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputSpec {
    /// `samples` equally spaced times on [0, t_end], both ends included; `t_end = None` means
    /// the contact duration (or the search horizon if the contact does not end).
    Grid { samples: usize, t_end: Option<f64> },
    /// Exactly these times (s), in the order given.
    Times(Vec<f64>),
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec::Grid {
            samples: OutputSpec::DEFAULT_SAMPLES,
            t_end: None,
        }
    }
}

impl OutputSpec {
    /// Number of samples when the request does not say.
    pub const DEFAULT_SAMPLES: usize = 256;

    /// How many times the history is reported at.
    pub fn times_count(&self) -> usize {
        match self {
            OutputSpec::Grid { samples, .. } => *samples,
            OutputSpec::Times(times) => times.len(),
        }
    }
}

/// The key word of a request that asks for the sensitivities block.
const SENSITIVITIES_TAG: u64 = 0x5e45_1717_0000_0001;
/// The key word of a request whose answer leaves out the history (a summary answer).
const SUMMARY_TAG: u64 = 0x5e45_1717_0000_0003;

/// A validated `POST /impact` computation: the scenario, the output options and the head mass.
///
/// Equality and hashing compare floats by value (`1`, `1.0` and `1e0` are equal, and so are
/// `0` and `-0`), which makes this type the canonical cache key of a request.
#[derive(Debug, Clone)]
pub struct ImpactCase {
    pub(crate) scenario: Scenario,
    pub(crate) output: OutputSpec,
    pub(crate) head_mass: HeadMass,
    /// Whether the answer carries the sensitivities block.
    pub(crate) sensitivities: bool,
    /// Whether the answer carries the force history (false: a summary answer).
    pub(crate) history: bool,
}

/// The mass of the head as a rigid body (kg), for the severity figures of `POST /impact`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadMass(f64);

impl HeadMass {
    /// 4.5 kg, the 50th-percentile adult head.
    pub const DEFAULT: HeadMass = HeadMass(4.5);

    /// A head mass in kilograms.
    ///
    /// # Errors
    /// A [`FieldError`] on `head_mass` unless the mass is finite and > 0.
    pub fn new(kilograms: f64) -> Result<Self, FieldError> {
        if kilograms.is_finite() && kilograms > 0.0 {
            Ok(Self(kilograms))
        } else {
            Err(FieldError::new(
                "head_mass",
                format!(
                    "must be a finite number greater than 0 (kg), got {}",
                    Num(kilograms)
                ),
            ))
        }
    }

    /// The mass (kg).
    pub fn kilograms(self) -> f64 {
        self.0
    }
}

impl Default for HeadMass {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ImpactCase {
    /// Joins a scenario and output options, with the default head mass (the shells) or the
    /// head's own mass (the rigid model).
    pub fn new(scenario: Scenario, output: OutputSpec) -> Self {
        let head_mass = match scenario.bodies() {
            Bodies::Rigid { head, .. } => HeadMass(head.mass()),
            Bodies::Shells { .. } => HeadMass::DEFAULT,
        };
        Self {
            scenario,
            output,
            head_mass,
            sensitivities: false,
            history: true,
        }
    }
    /// The same request with the history in the answer (or left out: a summary answer).
    pub fn with_history(self, history: bool) -> Self {
        Self { history, ..self }
    }
    /// Whether the answer carries the force history.
    pub fn history(&self) -> bool {
        self.history
    }
    /// The same request with the sensitivities block asked for (or not).
    pub fn with_sensitivities(self, sensitivities: bool) -> Self {
        Self {
            sensitivities,
            ..self
        }
    }
    /// Whether the answer carries the sensitivities block.
    pub fn sensitivities(&self) -> bool {
        self.sensitivities
    }
    /// The same request with another head mass for the severity figures of the shells; a
    /// rigid scenario's head mass is its head's own, and stays.
    pub fn with_head_mass(self, head_mass: HeadMass) -> Self {
        match self.scenario.model() {
            Model::Shells => Self { head_mass, ..self },
            Model::Rigid => self,
        }
    }
    /// The head mass of the severity figures.
    pub fn head_mass(&self) -> HeadMass {
        self.head_mass
    }
    /// The same computation (output, head mass, blocks asked for) of another scenario of the
    /// same model; a rigid scenario's head mass is again its head's own.
    pub fn with_scenario(&self, scenario: Scenario) -> Self {
        ImpactCase::new(scenario, self.output.clone())
            .with_head_mass(self.head_mass)
            .with_sensitivities(self.sensitivities)
            .with_history(self.history)
    }
    /// The impact scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The output options.
    pub fn output(&self) -> &OutputSpec {
        &self.output
    }
    /// The canonical key as a stream of words, without allocating: the scenario's numbers (one
    /// per field of its model, behind a tag for the rigid model), the head mass, then the output options behind a tag (0: grid, 1: times). The same
    /// parameter set gives the same words in every process, which is what a cache shared by
    /// several processes (Redis) hashes.
    pub fn key_words(&self) -> impl Iterator<Item = u64> + '_ {
        let (tag, grid, times): (u64, [u64; 2], &[f64]) = match &self.output {
            OutputSpec::Grid { samples, t_end } => (
                0,
                [*samples as u64, t_end.map_or(u64::MAX, canonical_bits)],
                &[],
            ),
            OutputSpec::Times(times) => (1, [times.len() as u64, 0], times),
        };
        scenario_bits(&self.scenario)
            .chain([canonical_bits(self.head_mass.0), tag])
            .chain(grid)
            .chain(times.iter().map(|&t| canonical_bits(t)))
            // A word only when asked for: the keys without it stay those of the answers
            // already cached (in Redis too).
            .chain(self.sensitivities.then_some(SENSITIVITIES_TAG))
            .chain((!self.history).then_some(SUMMARY_TAG))
    }
}

impl PartialEq for ImpactCase {
    fn eq(&self, other: &Self) -> bool {
        self.key_words().eq(other.key_words())
    }
}
impl Eq for ImpactCase {}
impl Hash for ImpactCase {
    fn hash<H: Hasher>(&self, state: &mut H) {
        for part in self.key_words() {
            state.write_u64(part);
        }
    }
}

fn canonical_bits(x: f64) -> u64 {
    // -0.0 and 0.0 are the same parameter value.
    if x == 0.0 {
        0
    } else {
        x.to_bits()
    }
}

/// The first key word of a rigid-body scenario (a shells key has none: its keys stay those of
/// the answers already cached).
const RIGID_TAG: u64 = 0x5e45_1717_0000_0002;

/// The scenario's numbers as canonical bits, one per field of its model, behind the model's
/// tag.
fn scenario_bits(scenario: &Scenario) -> impl Iterator<Item = u64> + '_ {
    let model = scenario.model();
    (model == Model::Rigid)
        .then_some(RIGID_TAG)
        .into_iter()
        .chain(
            model
                .fields()
                .iter()
                .map(|&field| canonical_bits(scenario.get(field).unwrap_or(f64::NAN))),
        )
}
