//! The request's numeric fields that the contact force depends on, by name and request path.

use crate::domain::Scenario;

/// A numeric field of the request that the contact force depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parameter {
    HeadRadius,
    HeadThickness,
    HeadDensity,
    HeadYoungsModulus,
    HeadPoissonRatio,
    HeadVelocity,
    ImpactorRadius,
    ImpactorThickness,
    ImpactorDensity,
    ImpactorYoungsModulus,
    ImpactorPoissonRatio,
    ImpactorVelocity,
    ContactRadius,
    ContactE0,
    ContactEInf,
    ContactGamma,
    ContactTauEps,
}

impl Parameter {
    /// Every parameter, in the order of the request.
    pub const ALL: [Parameter; 17] = [
        Parameter::HeadRadius,
        Parameter::HeadThickness,
        Parameter::HeadDensity,
        Parameter::HeadYoungsModulus,
        Parameter::HeadPoissonRatio,
        Parameter::HeadVelocity,
        Parameter::ImpactorRadius,
        Parameter::ImpactorThickness,
        Parameter::ImpactorDensity,
        Parameter::ImpactorYoungsModulus,
        Parameter::ImpactorPoissonRatio,
        Parameter::ImpactorVelocity,
        Parameter::ContactRadius,
        Parameter::ContactE0,
        Parameter::ContactEInf,
        Parameter::ContactGamma,
        Parameter::ContactTauEps,
    ];

    /// The request path of the field, e.g. `contact.gamma`.
    pub fn path(self) -> &'static str {
        match self {
            Parameter::HeadRadius => "head.radius",
            Parameter::HeadThickness => "head.thickness",
            Parameter::HeadDensity => "head.density",
            Parameter::HeadYoungsModulus => "head.youngs_modulus",
            Parameter::HeadPoissonRatio => "head.poisson_ratio",
            Parameter::HeadVelocity => "head.velocity",
            Parameter::ImpactorRadius => "impactor.radius",
            Parameter::ImpactorThickness => "impactor.thickness",
            Parameter::ImpactorDensity => "impactor.density",
            Parameter::ImpactorYoungsModulus => "impactor.youngs_modulus",
            Parameter::ImpactorPoissonRatio => "impactor.poisson_ratio",
            Parameter::ImpactorVelocity => "impactor.velocity",
            Parameter::ContactRadius => "contact.radius",
            Parameter::ContactE0 => "contact.e0",
            Parameter::ContactEInf => "contact.e_inf",
            Parameter::ContactGamma => "contact.gamma",
            Parameter::ContactTauEps => "contact.tau_eps",
        }
    }

    /// The field's value in `scenario`.
    pub fn value(self, scenario: &Scenario) -> f64 {
        let (h, i, c) = (scenario.head(), scenario.impactor(), scenario.contact());
        match self {
            Parameter::HeadRadius => h.radius(),
            Parameter::HeadThickness => h.thickness(),
            Parameter::HeadDensity => h.density(),
            Parameter::HeadYoungsModulus => h.youngs_modulus(),
            Parameter::HeadPoissonRatio => h.poisson_ratio(),
            Parameter::HeadVelocity => h.velocity(),
            Parameter::ImpactorRadius => i.radius(),
            Parameter::ImpactorThickness => i.thickness(),
            Parameter::ImpactorDensity => i.density(),
            Parameter::ImpactorYoungsModulus => i.youngs_modulus(),
            Parameter::ImpactorPoissonRatio => i.poisson_ratio(),
            Parameter::ImpactorVelocity => i.velocity(),
            Parameter::ContactRadius => c.radius(),
            Parameter::ContactE0 => c.e0(),
            Parameter::ContactEInf => c.e_inf(),
            Parameter::ContactGamma => c.gamma(),
            Parameter::ContactTauEps => c.tau_eps(),
        }
    }
}
