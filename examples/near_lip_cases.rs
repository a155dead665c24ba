//! The scenarios of `tests/data/near_lip_cases.json`: unequal pairs at gamma 0.95..0.999 with a
//! pole within 1e-6 rad of the lip of the cut, where the solver's near-lip windows are used.
//!
//! `cargo run --release --example near_lip_cases > /tmp/near-lip-scenarios.json`, then
//! `scripts/near-lip-reference.py /tmp/near-lip-scenarios.json > tests/data/near_lip_cases.json`
//! computes their 30-digit references (mpmath). Draws random scenarios over the sweep's range
//! (bone- or steel-like shells, r0 1 mm .. R, e_inf/e0 1..10, tau_eps 1e-9..1 s) with a fixed
//! seed and keeps, per decade of the pole's distance from the lip (1e-12 .. 1e-6 rad), the first
//! four whose contact ends. Each is written with its request, the transform's parameters, the
//! solver's poles (the reference polishes them) and the solver's figures (the reference's
//! starting points, never its answers).

use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::solver::Solution;
use serde_json::{json, Value};

/// xorshift64: a fixed, dependency-free stream (the cases must be reproducible).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        self.range(lo.ln(), hi.ln()).exp()
    }
    fn shell(&mut self, velocity: f64) -> Value {
        let radius = self.range(0.03, 0.12);
        let thickness = radius * self.range(0.02, 0.15);
        let (density, youngs_modulus, poisson_ratio) = if self.next() < 0.5 {
            (7800.0, 200e9, 0.3)
        } else {
            (
                self.range(1500.0, 2200.0),
                self.log(2e9, 20e9),
                self.range(0.18, 0.32),
            )
        };
        json!({"radius": radius, "thickness": thickness, "density": density,
               "youngs_modulus": youngs_modulus, "poisson_ratio": poisson_ratio,
               "velocity": velocity})
    }
}

const PER_DECADE: usize = 4;

fn main() {
    let contract = Contract::new(Limits::default());
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut kept: Vec<Vec<Value>> = vec![Vec::new(); 6];
    while kept.iter().any(|k| k.len() < PER_DECADE) {
        let v1 = rng.range(-5.0, 5.0);
        let dv = rng.range(0.3, 10.0);
        let head = rng.shell(v1);
        let impactor = rng.shell(v1 + dv);
        let largest = head["radius"]
            .as_f64()
            .unwrap()
            .min(impactor["radius"].as_f64().unwrap());
        let r0 = rng.log(1e-3, largest);
        let e0 = rng.log(1e8, 2e10);
        let e_inf = e0 * rng.range(1.0, 10.0);
        let gamma = rng.range(0.95, 0.999);
        let tau_eps = rng.log(1e-9, 1.0);
        let body = json!({"head": head, "impactor": impactor, "contact":
            {"radius": r0, "e0": e0, "e_inf": e_inf, "gamma": gamma, "tau_eps": tau_eps}});
        let Ok(request) = ImpactRequest::validate(&body, &contract.validator) else {
            continue;
        };
        let scenario = request.scenario();
        let Ok(solution) = Solution::new(scenario) else {
            continue;
        };
        let Ok(summary) = solution.summary() else {
            continue;
        };
        let Some(contact_duration) = summary.contact_duration else {
            continue;
        };
        let distance = solution
            .poles()
            .iter()
            .map(|p| std::f64::consts::PI - p.arg().abs())
            .fold(f64::INFINITY, f64::min);
        let decade = (-distance.log10()).floor() as i64 - 6;
        let Some(bin) = usize::try_from(decade).ok().and_then(|d| kept.get_mut(d)) else {
            continue;
        };
        if bin.len() >= PER_DECADE {
            continue;
        }
        let derived = scenario.dynamics();
        let contact = scenario.contact();
        let (v1, v2) = scenario.velocities();
        let times: Vec<f64> = (0..10)
            .map(|k| contact_duration * (0.05 + 0.1 * k as f64))
            .collect();
        bin.push(json!({
            "request": body,
            "lip_distance": distance,
            "transform": {
                "b1": derived.head.damping_rate, "b2": derived.impactor.damping_rate,
                "w1": derived.head.omega0_squared, "w2": derived.impactor.omega0_squared,
                "v1": v1, "v2": v2,
                "e0": contact.e0(), "gamma": contact.gamma(), "tau_eps": contact.tau_eps(),
                "tau_sigma": derived.tau_sigma,
            },
            "poles": solution.poles().iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
            "start": {"time_of_peak": summary.time_of_peak, "contact_duration": contact_duration},
            "times": times,
        }));
    }
    let cases: Vec<Value> = kept.into_iter().rev().flatten().collect();
    println!("{}", serde_json::to_string_pretty(&cases).expect("JSON"));
}
