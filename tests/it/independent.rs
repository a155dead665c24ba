//! The solver against methods that share none of its code: a fixed-Talbot inversion of
//! F_bar(p) as written in the paper's eq. (37), and Runge-Kutta integration of the equations of
//! motion where they are ordinary differential equations (gamma = 1, and the spring E0 = E_inf).

use head_impact::domain::{Contact, Scenario, Shell};
use head_impact::solver::{CountMethod, Solution};
use num_complex::Complex64;
use proptest::prelude::*;

/// F_bar(p) straight from (37), in physical units.
fn force_transform(scenario: &Scenario, p: Complex64) -> Complex64 {
    let d = scenario.shells_derived().unwrap();
    let c = scenario.contact();
    let g = c.gamma();
    let power = |z: Complex64| (z.ln() * g).exp();
    let (b1, b2) = (d.head.wave_damping_rate, d.impactor.wave_damping_rate);
    let (w1, w2) = (d.head.omega0_squared, d.impactor.omega0_squared);
    let (v1, v2) = (scenario.velocities().0, scenario.velocities().1);
    let retard = 1.0 + power(p * d.tau_sigma);
    let relax = 1.0 + power(p * c.tau_eps());
    let f_hat = p * (p + b1) * (p + b2) * relax + retard * ((p + b1) * w2 + (p + b2) * w1);
    let numerator = retard * ((p + b1) * v2 - (p + b2) * v1) * c.e0();
    numerator / f_hat
}

/// Fixed Talbot inversion (Abate and Valko 2004) with `m` nodes. The contour
/// s = r theta (cot theta + i), r = 2m / (5t), passes to the left of a pole only if
/// Re p < r theta cot theta at r theta = |Im p|, and raising r to get there costs accuracy
/// (rounding grows like e^{rt}): the terms of the poles it leaves out are taken out of F_bar
/// and added back exactly. Those poles come from the solver but are polished here by Newton's
/// method on this file's own 1 / F_bar, and their residues are this file's own (a central
/// difference of 1 / F_bar).
fn talbot(scenario: &Scenario, t: f64, m: usize, poles: &[Complex64]) -> f64 {
    let inverse = |p: Complex64| 1.0 / force_transform(scenario, p);
    let derivative = |p: Complex64| {
        let h = 1e-6 * p.norm();
        (inverse(p + h) - inverse(p - h)) / (2.0 * h)
    };
    let r = 2.0 * m as f64 / (5.0 * t);
    let enclosed = |p: &Complex64| {
        let theta = p.im.abs() / r;
        theta < std::f64::consts::PI
            && (theta == 0.0 && p.re < r || p.re < r * theta * theta.cos() / theta.sin())
    };
    let terms: Vec<(Complex64, Complex64)> = poles
        .iter()
        .filter(|p| !enclosed(p))
        .filter_map(|&start| {
            let mut p = start;
            for _ in 0..4 {
                let next = p - inverse(p) / derivative(p);
                if !(next.re.is_finite() && next.im.is_finite()) {
                    break;
                }
                p = next;
            }
            let residue = 1.0 / derivative(p);
            // A pole this file cannot resolve stays in the transform, for Talbot to handle.
            (residue.re.is_finite() && residue.im.is_finite()).then_some((p, residue))
        })
        .collect();
    let reduced = |s: Complex64| {
        terms
            .iter()
            .fold(force_transform(scenario, s), |f, &(p, residue)| {
                f - residue / (s - p)
            })
    };
    let mut sum = 0.5 * (reduced(Complex64::new(r, 0.0)) * (r * t).exp()).re;
    for k in 1..m {
        let theta = k as f64 * std::f64::consts::PI / m as f64;
        let cot = theta.cos() / theta.sin();
        let s = Complex64::new(r * theta * cot, r * theta);
        let sigma = theta + (theta * cot - 1.0) * cot;
        let term = (s * t).exp() * reduced(s) * Complex64::new(1.0, sigma);
        sum += term.re;
    }
    let pole_part: Complex64 = terms
        .iter()
        .map(|&(p, residue)| residue * (p * t).exp())
        .sum();
    r / m as f64 * sum + pole_part.re
}

fn shell(prefix: &str, r: f64, h: f64, rho: f64, e: f64, nu: f64, v: f64) -> Shell {
    Shell::new(prefix, r, h, rho, e, nu, v).expect("valid shell")
}

fn skull(v: f64) -> Shell {
    shell("head", 0.08, 0.007, 1900.0, 6.5e9, 0.22, v)
}

/// Classical RK4 on y' = f(y), returning the force history at `times` (ascending).
fn rk4<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    force: impl Fn(&[f64; N]) -> f64,
    y0: [f64; N],
    times: &[f64],
    steps_per_unit: f64,
) -> Vec<f64> {
    let mut y = y0;
    let mut t = 0.0;
    let mut out = Vec::new();
    for &target in times {
        let n = ((target - t) * steps_per_unit).ceil().max(1.0) as usize;
        let h = (target - t) / n as f64;
        for _ in 0..n {
            let add = |a: &[f64; N], b: &[f64; N], s: f64| {
                let mut o = *a;
                for i in 0..N {
                    o[i] += s * b[i];
                }
                o
            };
            let k1 = f(&y);
            let k2 = f(&add(&y, &k1, h / 2.0));
            let k3 = f(&add(&y, &k2, h / 2.0));
            let k4 = f(&add(&y, &k3, h));
            for i in 0..N {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        t = target;
        out.push(force(&y));
    }
    out
}

/// gamma = 1: F + tau_eps F' = E0 (du + tau_sig du'), five first-order ODEs.
fn standard_linear_solid_by_rk4(scenario: &Scenario, times: &[f64]) -> Vec<f64> {
    let d = scenario.shells_derived().unwrap();
    let c = scenario.contact();
    let (b1, b2) = (d.head.wave_damping_rate, d.impactor.wave_damping_rate);
    let (m1, m2) = (d.head.contact_mass, d.impactor.contact_mass);
    let (te, ts, e0) = (c.tau_eps(), d.tau_sigma, c.e0());
    // y = [u1, v1, u2, v2, F]
    let rhs = move |y: &[f64; 5]| {
        let (du, dv) = (y[2] - y[0], y[3] - y[1]);
        [
            y[1],
            -b1 * y[1] + y[4] / m1,
            y[3],
            -b2 * y[3] - y[4] / m2,
            (e0 * (du + ts * dv) - y[4]) / te,
        ]
    };
    let y0 = [
        0.0,
        scenario.velocities().0,
        0.0,
        scenario.velocities().1,
        0.0,
    ];
    let omega = (d.head.omega_inf_squared + d.impactor.omega_inf_squared).sqrt();
    let fastest = omega.max(1.0 / te).max(b1).max(b2);
    rk4(rhs, |y| y[4], y0, times, 400.0 * fastest)
}

#[test]
fn gamma_one_matches_runge_kutta() {
    let scenario = Scenario::new(
        skull(0.0),
        shell("impactor", 0.05, 0.003, 7800.0, 200e9, 0.3, 4.0),
        Contact::new(0.01, 5.025e9, 5.69e9, 1.0, 1e-6).unwrap(),
    )
    .unwrap();
    let solution = Solution::new(&scenario).unwrap();
    let end = solution.summary().unwrap().contact_duration.unwrap();
    let times: Vec<f64> = (1..=8).map(|k| end * k as f64 / 8.0).collect();
    let reference = standard_linear_solid_by_rk4(&scenario, &times);
    let peak = solution.summary().unwrap().peak_force;
    for (t, want) in times.iter().zip(reference) {
        let got = solution.model_force(*t);
        assert!(
            (got - want).abs() < 1e-9 * peak,
            "t = {t}: {got} vs RK4 {want}"
        );
    }
    // F'(0+) = E_inf (V02 - V01): exact for a sum of exponentials.
    let slope = solution.model_force_rate(0.0);
    let expected = 5.69e9 * 4.0;
    assert!(
        (slope - expected).abs() < 1e-11 * expected,
        "F'(0+) = {slope}, want {expected}"
    );
}

#[test]
fn spring_limit_matches_runge_kutta_for_any_gamma() {
    for gamma in [0.3, 0.75, 1.0] {
        let scenario = Scenario::new(
            skull(-0.5),
            shell("impactor", 0.06, 0.004, 2500.0, 20e9, 0.25, 2.0),
            Contact::new(0.008, 5.0e9, 5.0e9, gamma, 3e-6).unwrap(),
        )
        .unwrap();
        let d = scenario.shells_derived().unwrap();
        let (b1, b2) = (d.head.wave_damping_rate, d.impactor.wave_damping_rate);
        let (m1, m2) = (d.head.contact_mass, d.impactor.contact_mass);
        let k = 5.0e9;
        let rhs = move |y: &[f64; 4]| {
            let f = k * (y[2] - y[0]);
            [y[1], -b1 * y[1] + f / m1, y[3], -b2 * y[3] - f / m2]
        };
        let solution = Solution::new(&scenario).unwrap();
        let summary = solution.summary().unwrap();
        let end = summary.contact_duration.unwrap();
        let times: Vec<f64> = (1..=6).map(|j| end * j as f64 / 6.0).collect();
        let omega = (d.head.omega_inf_squared + d.impactor.omega_inf_squared).sqrt();
        let reference = rk4(
            rhs,
            |y| k * (y[2] - y[0]),
            [0.0, -0.5, 0.0, 2.0],
            &times,
            400.0 * omega.max(b1).max(b2),
        );
        for (t, want) in times.iter().zip(reference) {
            let got = solution.model_force(*t);
            assert!(
                (got - want).abs() < 1e-9 * summary.peak_force,
                "gamma {gamma}, t = {t}: {got} vs RK4 {want}"
            );
        }
        // The spring's transform is rational: no branch cut.
        assert_eq!(solution.cut_nodes(), 0, "gamma {gamma}");
    }
}

/// Lanczos approximation of the gamma function (g = 7, n = 9), good to ~1e-15 for x > 0.5.
fn gamma_function(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let t = x + 7.5;
    let series: f64 = C[0] + (1..9).map(|i| C[i] / (x + i as f64)).sum::<f64>();
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * series
}

#[test]
fn force_starts_at_zero_with_slope_e_inf_times_closing_speed() {
    // Small-t expansion of F_bar at large p:
    // F(t) = E_inf dV t [1 - kappa (Omega t)^g / Gamma(2 + g) + ...],
    // kappa = (1 - xi) / (xi (tau_sig Omega)^g), xi = E0 / E_inf.
    for (gamma, tau_eps) in [(0.6, 1e-6), (0.35, 5e-6), (0.9, 2e-7)] {
        let scenario = Scenario::new(
            skull(0.0),
            skull(3.0).clone_as_impactor(),
            Contact::new(0.012, 5.025e9, 5.69e9, gamma, tau_eps).unwrap(),
        )
        .unwrap();
        let solution = Solution::new(&scenario).unwrap();
        let d = scenario.shells_derived().unwrap();
        let omega = (d.head.omega_inf_squared + d.impactor.omega_inf_squared).sqrt();
        let xi = 5.025 / 5.69;
        let kappa = (1.0 - xi) / (xi * (d.tau_sigma * omega).powf(gamma));
        for tau in [1e-4, 1e-5, 1e-6] {
            let t = tau / omega;
            let ratio = solution.model_force(t) / (5.69e9 * 3.0 * t);
            let first_order = kappa * tau.powf(gamma) / gamma_function(2.0 + gamma);
            let next = 3.0 * first_order * first_order + 3.0 * tau;
            assert!(
                (ratio - (1.0 - first_order)).abs() < next,
                "gamma {gamma}, tau {tau}: F/(E_inf dV t) = {ratio}, expansion {}",
                1.0 - first_order
            );
        }
    }
}

trait AsImpactor {
    fn clone_as_impactor(&self) -> Shell;
}
impl AsImpactor for Shell {
    fn clone_as_impactor(&self) -> Shell {
        Shell::new(
            "impactor",
            self.radius(),
            self.thickness(),
            self.density(),
            self.youngs_modulus(),
            self.poisson_ratio(),
            self.velocity(),
        )
        .unwrap()
    }
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A bone-like or a steel-like shell.
fn any_shell(prefix: &'static str) -> impl Strategy<Value = (f64, f64, f64, f64, f64)> {
    (any::<bool>(), 0.03f64..0.12, 0.02f64..0.15).prop_flat_map(move |(steel, radius, thin)| {
        let thickness = radius * thin;
        let _ = prefix;
        if steel {
            Just((radius, thickness, 7800.0, 200e9, 0.3)).boxed()
        } else {
            (1500.0f64..2200.0, log_uniform(2e9, 20e9), 0.18f64..0.32)
                .prop_map(move |(rho, e, nu)| (radius, thickness, rho, e, nu))
                .boxed()
        }
    })
}

/// The full range the issue asks for: gamma 0.02..1, tau_eps 1e-9..1 s.
fn any_scenario() -> impl Strategy<Value = Scenario> {
    scenario_in(0.02..1.0, 1e-9, 1.0)
}

fn scenario_in(
    gamma: std::ops::Range<f64>,
    tau_min: f64,
    tau_max: f64,
) -> impl Strategy<Value = Scenario> {
    (
        any_shell("head"),
        any_shell("impactor"),
        -5.0f64..5.0,
        0.3f64..10.0,
        0.0f64..1.0,
        log_uniform(1e8, 2e10),
        1.0f64..10.0,
        prop_oneof![4 => gamma, 1 => Just(1.0)],
        log_uniform(tau_min, tau_max),
    )
        .prop_map(|(h, i, v1, dv, r0_fraction, e0, ratio, gamma, tau_eps)| {
            let head = Shell::new("head", h.0, h.1, h.2, h.3, h.4, v1).unwrap();
            let impactor = Shell::new("impactor", i.0, i.1, i.2, i.3, i.4, v1 + dv).unwrap();
            // r0 log-uniform from 1 mm to the smaller radius.
            let largest = h.0.min(i.0);
            let r0 = (1e-3f64.ln() + r0_fraction * (largest.ln() - 1e-3f64.ln()))
                .exp()
                .min(largest);
            let contact = Contact::new(r0, e0, e0 * ratio, gamma, tau_eps).unwrap();
            Scenario::new(head, impactor, contact).unwrap()
        })
}

proptest! {
    // A fixed seed keeps CI reproducible; HEAD_IMPACT_RANDOM_SWEEP=1 draws fresh scenarios.
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        rng_seed: if std::env::var_os("HEAD_IMPACT_RANDOM_SWEEP").is_some() {
            proptest::test_runner::RngSeed::Random
        } else {
            proptest::test_runner::RngSeed::Fixed(1)
        },
        .. ProptestConfig::default()
    })]

    /// Over the whole range of the issue (gamma 0.02..1, tau_eps 1e-9..1 s, contacts that end
    /// or not): no failure, finite figures, conjugate poles, and agreement with fixed Talbot to
    /// 1e-7 of the peak force at five times up to the contact end (or the horizon).
    #[test]
    fn solver_agrees_with_fixed_talbot(scenario in any_scenario()) {
        check_against_talbot(&scenario)?;
    }

    /// Issue 13's near-lip regime: gamma 0.95..0.999, where about half the scenarios have a
    /// pole within 1e-6 rad of the lip and the cut rule's windows are used (the 30-digit
    /// check of that regime is `reference::near_lip_cases_match_to_1e_13`).
    #[test]
    fn solver_agrees_with_fixed_talbot_near_the_lip(scenario in scenario_in(0.95..0.999, 1e-9, 1.0)) {
        check_against_talbot(&scenario)?;
    }
}

fn check_against_talbot(scenario: &Scenario) -> Result<(), TestCaseError> {
    let scenario = *scenario;
    {
        let solution = Solution::new(&scenario)
            .map_err(|e| TestCaseError::fail(format!("{e}: {scenario:?}")))?;
        let summary = solution
            .summary()
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert!(summary.peak_force.is_finite() && summary.peak_force > 0.0);
        prop_assert!(summary.impulse.is_finite() && summary.impulse > 0.0);
        prop_assert!(summary.time_of_peak > 0.0);
        // The poles are the counted zeros: for gamma < 1 the argument principle's count, plus
        // the pairs found within rounding of the cut (stepped around by the contour); for a
        // polynomial f_hat at most its degree (common zeros with the numerator are removable).
        let census = solution.census();
        let poles = solution.poles();
        match census.method {
            CountMethod::ArgumentPrinciple => prop_assert!(
                census.counted <= poles.len()
                    && poles.len() <= census.counted + 2 * census.stepped_around,
                "census {census:?}, {} poles",
                poles.len()
            ),
            CountMethod::PolynomialDegree => prop_assert!(poles.len() <= census.counted),
        }
        // Poles come in conjugate pairs (plus real ones only when there is no cut).
        for p in poles {
            prop_assert!(p.re < 0.0 && p.im.is_finite());
            prop_assert!(poles.iter().any(|q| (q.re - p.re).abs() <= 1e-12 * p.norm()
                && (q.im + p.im).abs() <= 1e-9 * p.norm()));
        }
        let end = summary.contact_duration.unwrap_or(summary.horizon);
        if let Some(duration) = summary.contact_duration {
            prop_assert!(solution.model_force(duration).abs() <= 1e-9 * summary.peak_force);
            prop_assert!(summary.time_of_peak < duration);
        }
        for fraction in [0.05, 0.2, 0.45, 0.7, 0.95] {
            let t = end * fraction;
            let got = solution.model_force(t);
            // The median of three contours: one of them can pass close to a pole.
            let mut runs = [20, 26, 32].map(|m| talbot(&scenario, t, m, solution.poles()));
            runs.sort_by(f64::total_cmp);
            let want = runs[1];
            prop_assert!(
                (got - want).abs() <= 1e-7 * summary.peak_force,
                "t = {t:e}: solver {got}, Talbot {want}, peak {}, scenario {scenario:?}",
                summary.peak_force
            );
        }
    }
    Ok(())
}

/// Found by the random sweep: at gamma 0.993 a zero 0.004 inside the lip sits next to rho's
/// pole just beyond it, and the contour once missed it (F(0) was off by 2 % of the terms).
#[test]
fn zero_beside_rho_pole_near_the_lip_is_counted() {
    let head = shell(
        "head",
        0.037212852743030364,
        0.0029356069180286547,
        7800.0,
        200e9,
        0.3,
        -2.693115696433174,
    );
    let impactor = shell(
        "impactor",
        0.03,
        0.002839957416502389,
        1859.9520372722636,
        2e9,
        0.18,
        5.731405314941546,
    );
    let contact = Contact::new(
        0.023902466094782616,
        1319404015.2933173,
        7348626870.591821,
        0.9932914590173594,
        3.776644150235228e-7,
    )
    .unwrap();
    let scenario = Scenario::new(head, impactor, contact).unwrap();
    let solution = Solution::new(&scenario).expect("solves");
    assert_eq!(solution.poles().len(), 4, "poles {:?}", solution.poles());
    check_against_talbot(&scenario).unwrap();
}
