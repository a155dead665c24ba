//! The parameter fit (`POST /fit`'s service) on pulses the solver computes: recovery from
//! noise-free data, the coverage of the 95 % intervals under noise, and the exact Jacobian
//! against central differences of the solver.

use head_impact::contract::{Contract, Limits};
use serde_json::{json, Value};

/// xorshift64 (Marsaglia's 13, 7, 17), the stream these tests' scenarios and noise are drawn
/// from (fixed seeds: the figures in docs/fit.md are of these draws).
struct Rng(u64);

impl Rng {
    fn new(state: u64) -> Self {
        Rng(state)
    }

    /// A number in [0, 1) with 53 random bits.
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn contract() -> &'static Contract {
    static CONTRACT: std::sync::OnceLock<Contract> = std::sync::OnceLock::new();
    CONTRACT.get_or_init(|| Contract::new(Limits::default()))
}

/// A random scenario over the solver's range (skull-like shells, a contact disk of 5 to 20
/// mm, e_inf over a decade, xi from 0.2 to 0.9, gamma from 0.3 to 0.9, tau_eps Omega from
/// 0.1 to 10).
fn random_scenario(rng: &mut Rng) -> Value {
    let uniform = |rng: &mut Rng, a: f64, b: f64| a + (b - a) * rng.unit();
    let head = json!({"radius": 0.08, "thickness": 0.007, "density": 1900.0,
        "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 0.0});
    let impactor_radius = uniform(rng, 0.05, 0.12);
    let impactor = json!({"radius": impactor_radius,
        "thickness": uniform(rng, 0.003, 0.01),
        "density": uniform(rng, 1000.0, 3000.0), "youngs_modulus": 10f64.powf(uniform(rng, 9.0, 10.5)),
        "poisson_ratio": uniform(rng, 0.2, 0.35), "velocity": uniform(rng, 1.0, 8.0)});
    let radius = uniform(rng, 0.005, 0.02);
    let e_inf = 10f64.powf(uniform(rng, 9.0, 10.0));
    let e0 = e_inf * uniform(rng, 0.2, 0.9);
    let gamma = uniform(rng, 0.3, 0.9);
    // Omega = sqrt(e_inf / m1 + e_inf / m2), m = rho pi r0^2 h.
    let mass = |rho: f64, h: f64| rho * std::f64::consts::PI * radius * radius * h;
    let m1 = mass(1900.0, 0.007);
    let m2 = mass(
        impactor["density"].as_f64().unwrap(),
        impactor["thickness"].as_f64().unwrap(),
    );
    let omega = (e_inf / m1 + e_inf / m2).sqrt();
    let tau_eps = 10f64.powf(uniform(rng, -1.0, 1.0)) / omega;
    json!({"head": head, "impactor": impactor,
        "contact": {"radius": radius, "e0": e0, "e_inf": e_inf, "gamma": gamma, "tau_eps": tau_eps}})
}

/// The solver's pulse of `scenario` at 200 times over 1.2 contact durations, or `None` if
/// the solver declines it.
fn pulse(scenario: &Value) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let body = scenario.to_string();
    let first: Value = serde_json::from_slice(
        &head_impact::service::impact::solve_body(body.as_bytes(), contract()).ok()?,
    )
    .ok()?;
    let end = first["contact_duration"].as_f64()?;
    let times: Vec<f64> = (0..200).map(|k| 1.2 * end * k as f64 / 199.0).collect();
    let mut request = scenario.clone();
    request["output"] = json!({ "times": times });
    let answer: Value = serde_json::from_slice(
        &head_impact::service::impact::solve_body(request.to_string().as_bytes(), contract())
            .ok()?,
    )
    .ok()?;
    let force: Vec<f64> = answer["history"]["force"]
        .as_array()?
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    Some((times, force, answer["peak_force"].as_f64()?))
}

const FIELDS: [&str; 4] = ["e0", "e_inf", "gamma", "tau_eps"];

/// The fit request of `scenario` from the start off by a factor 2 (gamma by 0.2).
fn fit_request(scenario: &Value, time: &[f64], force: &[f64], sigma: f64) -> Value {
    fit_request_of(scenario, time, force, sigma, &FIELDS)
}

/// The fit request of `fields` of `scenario`, each started off by a factor 2 (gamma by 0.2),
/// the others fixed at their true values.
fn fit_request_of(
    scenario: &Value,
    time: &[f64],
    force: &[f64],
    sigma: f64,
    fields: &[&str],
) -> Value {
    let mut request = scenario.clone();
    let c = &mut request["contact"];
    for &name in fields {
        let value = c[name].as_f64().unwrap();
        c[name] = json!(match name {
            "e0" => value / 2.0,
            "gamma" if value > 0.7 => value - 0.2,
            "gamma" => value + 0.2,
            _ => value * 2.0,
        });
    }
    request["fit"] = json!(fields);
    request["measured"] = json!({"time": time, "force": force, "sigma": sigma});
    request
}

fn fit(request: &Value) -> Value {
    let answer = head_impact::service::fit::fit_body(request.to_string().as_bytes(), contract())
        .unwrap_or_else(|p| panic!("fit refused: {}", String::from_utf8_lossy(&p.to_json())));
    serde_json::from_slice(&answer).unwrap()
}

/// What every answer's parameters promise: `reason` is null exactly where `identifiable` is
/// true; an interval holds its estimate and spans at most a factor 1000 either way (in the
/// fit's scale), else it is null and `reason` says so.
fn assert_parameters_read_as_promised(answer: &Value) {
    for p in answer["parameters"].as_array().unwrap() {
        assert_eq!(p["identifiable"] == true, p["reason"].is_null(), "{p}");
        if let Some(interval) = p["interval_95"].as_array() {
            let value = p["value"].as_f64().unwrap();
            let (low, high) = (interval[0].as_f64().unwrap(), interval[1].as_f64().unwrap());
            assert!(low <= value && value <= high, "{p}");
            // No interval of a field on a log scale spans more than a factor 1000 either way.
            if p["name"] != "gamma" && p["name"] != "radius" {
                assert!(high / low <= 1e6 * (1.0 + 1e-9), "{p}");
            }
        } else if p["standard_error"].is_number() {
            let reason = p["reason"].as_str().unwrap_or_default();
            assert!(reason.contains("factor 1000"), "{p}");
        }
    }
}

/// Scenarios the solver answers, and their pulses.
fn scenarios(count: usize, seed: u64) -> Vec<(Value, Vec<f64>, Vec<f64>, f64)> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let scenario = random_scenario(&mut rng);
        if let Some((time, force, peak)) = pulse(&scenario) {
            out.push((scenario, time, force, peak));
        }
    }
    out
}

#[test]
fn noise_free_pulses_are_reproduced_and_identifiable_parameters_recovered() {
    let mut identified = 0;
    for (k, (scenario, time, force, peak)) in scenarios(20, 0x05ee_df17).into_iter().enumerate() {
        // A precise measurement (sigma 1e-4 of the peak) for the identifiability verdicts.
        let answer = fit(&fit_request(&scenario, &time, &force, 1e-4 * peak));
        assert_eq!(answer["converged"], true, "scenario {k}: {answer:#}");
        assert_parameters_read_as_promised(&answer);
        let fitted = answer["fitted"]["history"]["force"].as_array().unwrap();
        for (i, (f, y)) in fitted.iter().zip(&force).enumerate() {
            let f = f.as_f64().unwrap();
            assert!(
                (f - y).abs() <= 1e-8 * peak,
                "scenario {k}, sample {i}: fitted {f}, data {y}, peak {peak}"
            );
        }
        for p in answer["parameters"].as_array().unwrap() {
            let name = p["name"].as_str().unwrap();
            let truth = scenario["contact"][name].as_f64().unwrap();
            let value = p["value"].as_f64().unwrap();
            if p["identifiable"] == true {
                identified += 1;
                assert!(
                    ((value - truth) / truth).abs() <= 1e-5,
                    "scenario {k}: {name} fitted {value}, true {truth}: {answer:#}"
                );
            }
        }
    }
    eprintln!("noise-free: {identified} of 80 parameters identifiable, each recovered");
    // Most of these parameters are identifiable (65 of 80 at sigma 1e-4 of the peak with
    // profile intervals, 20 of 80 with the linearity check before them): the test must test
    // something.
    assert!(
        identified >= 60,
        "only {identified} identifiable parameters"
    );
}

/// Standard normal draws by Box-Muller.
fn normal(rng: &mut Rng) -> f64 {
    let u = rng.unit().max(1e-300);
    let v = rng.unit();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// Scenarios of the default run's coverage test (the full one is
/// [`the_95_percent_intervals_hold_the_truth_at_their_nominal_rate`]).
const COVERAGE_SCENARIOS: usize = 100;

/// The 99 % binomial band of 95 % for `pairs` intervals: where the count of intervals that
/// hold the truth lies 99 times in 100 when they hold it at their nominal rate.
fn nominal_band(pairs: u64) -> (u64, u64) {
    use statrs::distribution::{Binomial, DiscreteCDF};
    let band = Binomial::new(0.95, pairs).unwrap();
    (band.inverse_cdf(0.005), band.inverse_cdf(0.995))
}

#[test]
fn the_95_percent_intervals_cover_the_truth_under_one_percent_noise() {
    let mut rng = Rng::new(0x00dd_ba11);
    let (mut pairs, mut covered) = (0u64, 0u64);
    for (k, (scenario, time, force, peak)) in scenarios(COVERAGE_SCENARIOS, 0xc0ffee)
        .into_iter()
        .enumerate()
    {
        let sigma = 0.01 * peak;
        let noisy: Vec<f64> = force.iter().map(|f| f + sigma * normal(&mut rng)).collect();
        let answer = fit(&fit_request(&scenario, &time, &noisy, sigma));
        assert_parameters_read_as_promised(&answer);
        for p in answer["parameters"].as_array().unwrap() {
            if p["identifiable"] != true {
                continue;
            }
            let name = p["name"].as_str().unwrap();
            let truth = scenario["contact"][name].as_f64().unwrap();
            let interval = &p["interval_95"];
            let (low, high) = (interval[0].as_f64().unwrap(), interval[1].as_f64().unwrap());
            pairs += 1;
            if low <= truth && truth <= high {
                covered += 1;
            } else {
                eprintln!("scenario {k}: {name} = {truth} outside [{low}, {high}]");
            }
        }
    }
    let (low, high) = nominal_band(pairs);
    eprintln!(
        "1 % noise: {covered} of {pairs} identifiable parameters' intervals cover the truth \
         (band {low} to {high})"
    );
    assert!(pairs >= 60, "only {pairs} identifiable parameters");
    assert!(
        (low..=high).contains(&covered),
        "{covered} of {pairs} intervals cover the truth, outside {low} to {high}"
    );
}

/// A user's first test: the README scenario's own noise-free pulse (100 samples of its
/// history), no `sigma`, `e0` and `gamma` fitted from e0 = 3e9 and gamma 0.4, and again
/// from the truth. The residuals are at rounding level; both parameters are found, the data
/// fix them (`identifiable`), and each interval holds its estimate.
#[test]
fn a_noise_free_pulse_without_sigma_fixes_its_parameters() {
    let mut scenario = crate::common::cases()[0]["request"].clone();
    scenario["output"] = json!({"samples": 100});
    let answer: Value = serde_json::from_slice(
        &head_impact::service::impact::solve_body(scenario.to_string().as_bytes(), contract())
            .unwrap(),
    )
    .unwrap();
    let truth = scenario["contact"].clone();
    scenario.as_object_mut().unwrap().remove("output");
    for (e0, gamma) in [(3e9, 0.4), (truth["e0"].as_f64().unwrap(), 0.6)] {
        let mut request = scenario.clone();
        request["contact"]["e0"] = json!(e0);
        request["contact"]["gamma"] = json!(gamma);
        request["fit"] = json!(["e0", "gamma"]);
        request["measured"] =
            json!({"time": answer["history"]["time"], "force": answer["history"]["force"]});
        let fitted = fit(&request);
        assert_parameters_read_as_promised(&fitted);
        for p in fitted["parameters"].as_array().unwrap() {
            let name = p["name"].as_str().unwrap();
            let (value, want) = (p["value"].as_f64().unwrap(), truth[name].as_f64().unwrap());
            assert!(
                ((value - want) / want).abs() < 1e-9,
                "from {e0}, {gamma}: {p}"
            );
            assert_eq!(p["identifiable"], true, "from {e0}, {gamma}: {p}");
        }
    }
}

/// Scenarios of the full coverage test: about 0.8 identifiable pairs each at 1 % noise
/// (four fields fitted; a fit whose fields the data do not all fix has none), so that both
/// counts exceed the 300 pairs asked.
const FULL_COVERAGE_SCENARIOS: usize = 450;

/// The noise of scenario `k`: its own xorshift stream, seeded by splitmix64 of the test's seed
/// and `k`, so that the scenarios can be fitted on several threads in any order.
fn noise_stream(seed: u64, k: usize) -> Rng {
    let mut z = seed.wrapping_add((k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    Rng::new((z ^ (z >> 31)).max(1))
}

/// (identifiable pairs, those whose interval holds the truth) over `pulses` at 1 % noise,
/// with `sigma` given or not, on every core.
fn coverage_counts(
    pulses: &[(Value, Vec<f64>, Vec<f64>, f64)],
    noise_seed: u64,
    with_sigma: bool,
    fields_of: &(dyn Fn(usize) -> Vec<&'static str> + Sync),
) -> (u64, u64) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|first| {
                scope.spawn(move || {
                    let (mut pairs, mut covered) = (0u64, 0u64);
                    for k in (first..pulses.len()).step_by(threads) {
                        let (scenario, time, force, peak) = &pulses[k];
                        let mut rng = noise_stream(noise_seed, k);
                        let sigma = 0.01 * peak;
                        let noisy: Vec<f64> =
                            force.iter().map(|f| f + sigma * normal(&mut rng)).collect();
                        let mut request =
                            fit_request_of(scenario, time, &noisy, sigma, &fields_of(k));
                        if !with_sigma {
                            request["measured"].as_object_mut().unwrap().remove("sigma");
                        }
                        let answer = fit(&request);
                        assert_parameters_read_as_promised(&answer);
                        for p in answer["parameters"].as_array().unwrap() {
                            if p["identifiable"] != true {
                                continue;
                            }
                            let truth = scenario["contact"][p["name"].as_str().unwrap()]
                                .as_f64()
                                .unwrap();
                            let interval = &p["interval_95"];
                            let (low, high) =
                                (interval[0].as_f64().unwrap(), interval[1].as_f64().unwrap());
                            pairs += 1;
                            covered += u64::from(low <= truth && truth <= high);
                        }
                    }
                    (pairs, covered)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().unwrap())
            .fold((0, 0), |(a, b), (c, d)| (a + c, b + d))
    })
}

/// The coverage promise at its full size (issue 33): 450 random scenarios at 1 % noise, the
/// four contact-law fields fitted from starts off by a factor 2, with `sigma` given and with
/// it estimated from the residuals. At least 300 identifiable (scenario, parameter) pairs
/// each, and the share whose interval holds the truth inside the 99 % binomial band of 95 %.
/// Minutes long, so ignored by default; `.ci/run` runs it:
/// `cargo test --release --test it -- --ignored --nocapture the_95_percent_intervals_hold`;
/// `COVERAGE_SEEDS=scenarios,noise` (hex or decimal) draws another set (docs/fit.md).
#[test]
#[ignore = "minutes long: .ci/run runs it"]
fn the_95_percent_intervals_hold_the_truth_at_their_nominal_rate() {
    assert_nominal_coverage("four fields", FULL_COVERAGE_SCENARIOS, &|_| FIELDS.to_vec());
}

/// The same promise for fits of one, two or three of the four fields (the others fixed at the
/// truth): scenario k fits the (k mod 14)-th of the 14 such subsets. About a minute; `.ci/run`
/// runs it.
#[test]
#[ignore = "a minute long: .ci/run runs it"]
fn the_95_percent_intervals_hold_for_one_to_three_fields() {
    let subsets: Vec<Vec<&'static str>> = (1u32..15)
        .filter(|m| m.count_ones() < 4)
        .map(|m| {
            (0..4)
                .filter(|i| m & (1 << i) != 0)
                .map(|i| FIELDS[i])
                .collect()
        })
        .collect();
    assert_eq!(subsets.len(), 14);
    assert_nominal_coverage("one to three fields", 250, &|k| subsets[k % 14].clone());
}

/// At least 300 identifiable pairs over `count` scenarios, with and without `sigma`, and the
/// count of intervals holding the truth inside the 99 % binomial band of 95 %.
fn assert_nominal_coverage(
    what: &str,
    count: usize,
    fields_of: &(dyn Fn(usize) -> Vec<&'static str> + Sync),
) {
    let parse = |s: &str| {
        s.strip_prefix("0x")
            .map_or_else(|| s.parse().ok(), |h| u64::from_str_radix(h, 16).ok())
            .expect("a seed")
    };
    let (scenario_seed, noise_seed) =
        std::env::var("COVERAGE_SEEDS").map_or((0x5eed_c0de, 0x000b_015e), |v| {
            let (a, b) = v.split_once(',').expect("COVERAGE_SEEDS=a,b");
            (parse(a), parse(b))
        });
    let pulses = scenarios(count, scenario_seed);
    let mut failures = Vec::new();
    for with_sigma in [true, false] {
        let (pairs, covered) = coverage_counts(&pulses, noise_seed, with_sigma, fields_of);
        let (low, high) = nominal_band(pairs);
        eprintln!(
            "{what}, seeds {scenario_seed:#x},{noise_seed:#x}, sigma given {with_sigma}: \
             {covered} of {pairs} identifiable intervals hold the truth (band {low} to {high})"
        );
        if pairs < 300 || covered < low || covered > high {
            failures.push(format!(
                "sigma given {with_sigma}: {covered} of {pairs} (at least 300 pairs, inside \
                 {low} to {high})"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The largest |fitted - measured| force of a fit's answer (N).
fn worst_deviation(answer: &Value, force: &[f64]) -> f64 {
    answer["fitted"]["history"]["force"]
        .as_array()
        .unwrap()
        .iter()
        .zip(force)
        .map(|(f, y)| (f.as_f64().unwrap() - y).abs())
        .fold(0.0f64, f64::max)
}

/// The hard corner: skull-like shells, gamma 0.05, e0 / e_inf = 1/8, tau_eps 1e-3 s
/// (a thousand contact durations), noise-free, the four fields fitted from each of the 16
/// starts off by a factor 2 either way. Every fitted pulse is within
/// 1e-7 of the peak, converged, with its parameters to 1e-6 and identifiable.
#[test]
fn the_hard_corner_is_fitted_from_starts_off_by_a_factor_2() {
    let shell = |velocity: f64| {
        json!({"radius": 0.08, "thickness": 0.007, "density": 1900.0,
            "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": velocity})
    };
    let scenario = json!({"head": shell(0.0), "impactor": shell(5.0), "contact":
        {"radius": 0.012, "e0": 6e9 / 8.0, "e_inf": 6e9, "gamma": 0.05, "tau_eps": 1e-3}});
    let (time, force, peak) = pulse(&scenario).expect("the solver answers the corner");
    for mask in 0..16u32 {
        let mut request = fit_request_of(&scenario, &time, &force, 1e-4 * peak, &FIELDS);
        request["measured"].as_object_mut().unwrap().remove("sigma");
        for (i, name) in FIELDS.iter().enumerate() {
            let truth = scenario["contact"][name].as_f64().unwrap();
            request["contact"][name] = json!(truth * if mask & (1 << i) != 0 { 2.0 } else { 0.5 });
        }
        let answer = fit(&request);
        assert_parameters_read_as_promised(&answer);
        let worst = worst_deviation(&answer, &force);
        assert!(
            worst <= 1e-7 * peak,
            "start {mask:04b}: worst {worst}, peak {peak}"
        );
        assert_eq!(
            answer["converged"], true,
            "start {mask:04b}: {}",
            answer["termination"]
        );
        for p in answer["parameters"].as_array().unwrap() {
            let truth = scenario["contact"][p["name"].as_str().unwrap()]
                .as_f64()
                .unwrap();
            let value = p["value"].as_f64().unwrap();
            assert!(
                ((value - truth) / truth).abs() <= 1e-6,
                "start {mask:04b}: {p}"
            );
            assert_eq!(p["identifiable"], true, "start {mask:04b}: {p}");
        }
    }
}

#[test]
fn an_omitted_start_is_found_from_the_grid() {
    let (scenario, time, force, peak) = scenarios(1, 77).remove(0);
    let mut request = fit_request(&scenario, &time, &force, 0.01 * peak);
    let contact = request["contact"].as_object_mut().unwrap();
    contact.remove("gamma");
    contact.remove("tau_eps");
    let answer = fit(&request);
    assert_eq!(answer["converged"], true, "{answer:#}");
    let worst = worst_deviation(&answer, &force);
    assert!(
        worst <= 1e-8 * peak,
        "worst residual {worst} of peak {peak}"
    );
}

/// Each end of a profile interval, checked by a second fit through the public route: the
/// parameter fixed at that end (not fitted) and the others fitted from the first fit's
/// values. That fit's chi-square must exceed the first one's by t^2 (the 95 % rise), within
/// the 2 % the profile's search allows and a little for the two searches' ends.
#[test]
fn each_profile_end_is_where_a_refit_rises_by_t_squared() {
    // Student's t, 0.975, 196 degrees of freedom (200 samples, four parameters).
    let t = 1.972141;
    let mut rng = Rng::new(0x0e2d);
    let (mut checked, mut moved) = (0, 0);
    for (k, (scenario, time, force, peak)) in scenarios(8, 0x9a55).into_iter().enumerate() {
        let sigma = 0.01 * peak;
        let noisy: Vec<f64> = force.iter().map(|f| f + sigma * normal(&mut rng)).collect();
        let answer = fit(&fit_request(&scenario, &time, &noisy, sigma));
        let chi_square = |answer: &Value| {
            time.len() as f64 * (answer["residual_rms"].as_f64().unwrap() / sigma).powi(2)
        };
        let best = chi_square(&answer);
        for p in answer["parameters"].as_array().unwrap() {
            if p["identifiable"] != true {
                continue;
            }
            let name = p["name"].as_str().unwrap();
            let value = p["value"].as_f64().unwrap();
            let se = p["standard_error"].as_f64().unwrap();
            let u = |x: f64| {
                if name == "gamma" {
                    (x / (1.0 - x)).ln()
                } else {
                    x.ln()
                }
            };
            let slope = if name == "gamma" {
                value * (1.0 - value)
            } else {
                value
            };
            for (side, sign) in [(0, -1.0), (1, 1.0)] {
                let end = p["interval_95"][side].as_f64().unwrap();
                // How far the profile's end is from the covariance one, in u.
                if ((u(end) - u(value)) * sign - t * se / slope).abs() > 0.05 * t * se / slope {
                    moved += 1;
                }
                let mut request = fit_request(&scenario, &time, &noisy, sigma);
                request["contact"] = answer["contact"].clone();
                request["contact"][name] = json!(end);
                let others: Vec<&str> = FIELDS.iter().copied().filter(|f| *f != name).collect();
                request["fit"] = json!(others);
                let held = fit(&request);
                assert_eq!(
                    held["converged"], true,
                    "scenario {k}, {name} at {end}: {held:#}"
                );
                let rise = chi_square(&held) - best;
                assert!(
                    (rise - t * t).abs() <= 0.05 * t * t,
                    "scenario {k}: {name} held at {end} raises the chi-square by {rise}, not {}",
                    t * t
                );
                checked += 1;
            }
        }
    }
    eprintln!("{checked} profile ends checked by a re-fit, {moved} of them more than 5 % from the covariance end");
    assert!(
        checked >= 10 && moved >= 2,
        "{checked} ends checked, {moved} moved"
    );
}

/// A rigid-body impact of the fit tests' range: a head of 3 to 6 kg, an impactor of 1 to 10
/// kg, e_inf 1e5 to 1e7 N/m, e0 / e_inf 0.2 to 0.9, gamma 0.2 to 0.95, tau_eps 0.1 to 10 over
/// sqrt(e_inf / m_r).
fn random_rigid_scenario(rng: &mut Rng) -> Value {
    let mut between = |lo: f64, hi: f64| lo + (hi - lo) * rng.unit();
    let (m1, m2) = (between(3.0, 6.0), between(1.0, 10.0));
    let e_inf = 10f64.powf(between(5.0, 7.0));
    let mr = m1 * m2 / (m1 + m2);
    json!({"model": "rigid", "head": {"mass": m1, "velocity": 0.0},
        "impactor": {"mass": m2, "velocity": between(2.0, 8.0)},
        "contact": {"radius": 0.03, "e0": e_inf * between(0.2, 0.9), "e_inf": e_inf,
            "gamma": between(0.2, 0.95),
            "tau_eps": 10f64.powf(between(-1.0, 1.0)) / (e_inf / mr).sqrt()}})
}

/// The rigid head's acceleration (g) of `scenario`'s pulse, and its peak.
fn acceleration_pulse(scenario: &Value) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let (time, force, peak) = pulse(scenario)?;
    let per_newton = 1.0 / (scenario["head"]["mass"].as_f64()? * 9.80665);
    let g = force.iter().map(|f| f * per_newton).collect();
    Some((time, g, peak * per_newton))
}

/// The fit request of a rigid scenario's measured acceleration (g), from the start of
/// [`fit_request`].
fn acceleration_fit_request(scenario: &Value, time: &[f64], g: &[f64], sigma: f64) -> Value {
    let mut request = fit_request(scenario, time, g, sigma);
    request["measured"] = json!({"time": time, "acceleration": g, "unit": "g", "sigma": sigma});
    request
}

/// A drop-test record: the rigid model's contact law recovered from the head's acceleration in
/// g, noise-free (every identifiable field to 1e-5, the pulse to 1e-8 of its peak) and under
/// 1 % noise (the residuals at the noise's level: rms / sigma within the 99.9 % band of
/// sqrt(chi^2_(n-4) / n)).
#[test]
fn a_rigid_contact_law_is_recovered_from_its_acceleration_pulse() {
    let mut rng = Rng::new(0x0031_d00d);
    let mut noise = Rng::new(0x0031_5eed);
    let (mut identified, mut solved) = (0, 0);
    while solved < 12 {
        let scenario = random_rigid_scenario(&mut rng);
        let Some((time, g, peak)) = acceleration_pulse(&scenario) else {
            continue;
        };
        solved += 1;
        let answer = fit(&acceleration_fit_request(&scenario, &time, &g, 1e-4 * peak));
        assert_eq!(answer["converged"], true, "{scenario}: {answer:#}");
        // The fitted answer is a force: M1 g0 times the acceleration.
        let per_g = scenario["head"]["mass"].as_f64().unwrap() * 9.80665;
        let fitted = answer["fitted"]["history"]["force"].as_array().unwrap();
        for (i, (f, a)) in fitted.iter().zip(&g).enumerate() {
            let f = f.as_f64().unwrap() / per_g;
            assert!(
                (f - a).abs() <= 1e-8 * peak,
                "{scenario}, sample {i}: fitted {f} g, data {a} g"
            );
        }
        for p in answer["parameters"].as_array().unwrap() {
            let name = p["name"].as_str().unwrap();
            let truth = scenario["contact"][name].as_f64().unwrap();
            let value = p["value"].as_f64().unwrap();
            if p["identifiable"] == true {
                identified += 1;
                assert!(
                    ((value - truth) / truth).abs() <= 1e-5,
                    "{scenario}: {name} fitted {value}, true {truth}"
                );
            }
        }
        let sigma = 0.01 * peak;
        let noisy: Vec<f64> = g.iter().map(|a| a + sigma * normal(&mut noise)).collect();
        let answer = fit(&acceleration_fit_request(&scenario, &time, &noisy, sigma));
        let ratio = answer["residual_rms"].as_f64().unwrap() / (sigma * per_g);
        // chi^2 of n - 4 = 196 degrees of freedom over n = 200: mean 0.98, sd 0.099.
        assert!(
            (0.67f64.sqrt()..1.30f64.sqrt()).contains(&ratio),
            "{scenario}: residual rms {ratio} sigma"
        );
    }
    eprintln!("rigid, noise-free: {identified} of 48 parameters identifiable, each recovered");
    assert!(
        identified >= 30,
        "only {identified} identifiable parameters"
    );
}
