//! The project's side of the peer benchmark (`benches/peer/run.sh`).
//!
//! `cargo run --release --example peer_cases -- COUNT CASES_JSON BATCH_NDJSON [MODEL]`
//!
//! Builds COUNT distinct scenarios (MODEL `shells`, the default: the first reference case;
//! `rigid`: README's whole-impact example; with impactor velocities spread over 2..6 m/s, 256
//! samples each) and writes them twice: as CASES_JSON for the numpy peer
//! (the physical parameters of eq. (37), the sample times over the contact and the solver's
//! forces there, to check the peer's accuracy) and as BATCH_NDJSON, one `POST /impact` body a
//! line, for `head-impact batch`. Then times the solver alone on them (poles, cut rule,
//! summary, the 256 forces: the `solve` benchmark's work) and prints one line:
//! `solver_us_per_history <median over rounds of the per-scenario mean>`. Run it pinned to one
//! core (`taskset -c 0`), as the script does.

use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::domain::ImpactCase;
use head_impact::solver::Solution;
use std::io::Write;
use std::time::Instant;

const CASE: &str = include_str!("../tests/data/impact_cases.json");
const SAMPLES: usize = 256;

fn forces(case: &ImpactCase) -> (Vec<f64>, Vec<f64>) {
    let solution = Solution::new(case.scenario()).expect("solves");
    let summary = solution.summary().expect("summary");
    let end = summary.contact_duration.unwrap_or(summary.horizon);
    let step = end / (SAMPLES - 1) as f64;
    let force = solution.force_on_grid(step, SAMPLES, summary.contact_duration);
    let time = (0..SAMPLES).map(|k| k as f64 * step).collect();
    (time, force)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if !(4..=5).contains(&args.len()) {
        eprintln!("usage: peer_cases COUNT CASES_JSON BATCH_NDJSON [shells|rigid]");
        std::process::exit(2);
    }
    let rigid = match args.get(4).map(String::as_str) {
        None | Some("shells") => false,
        Some("rigid") => true,
        Some(other) => {
            eprintln!("MODEL is shells or rigid, got {other}");
            std::process::exit(2);
        }
    };
    let count: usize = args[1].parse().expect("COUNT");
    let reference: serde_json::Value = serde_json::from_str(CASE).expect("reference file");
    let contract = Contract::new(Limits::default());
    let mut cases = Vec::new();
    let mut peer = Vec::new();
    let mut batch = std::fs::File::create(&args[3]).expect("BATCH_NDJSON");
    for k in 0..count {
        let mut body = if rigid {
            serde_json::json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
                "impactor": {"mass": 5.0, "velocity": 5.0},
                "contact": {"radius": 0.03, "e0": 4e5, "e_inf": 8e5, "gamma": 0.5,
                    "tau_eps": 1e-3}})
        } else {
            reference["cases"][0]["request"].clone()
        };
        body["impactor"]["velocity"] = serde_json::json!(2.0 + 4.0 * k as f64 / count as f64);
        body["output"] = serde_json::json!({ "samples": SAMPLES });
        writeln!(batch, "{body}").expect("write");
        let case = ImpactRequest::validate(&body, &contract.validator).expect("valid");
        let scenario = case.scenario();
        let derived = scenario.dynamics();
        let contact = scenario.contact();
        let (v1, v2) = scenario.velocities();
        let (time, force) = forces(&case);
        peer.push(serde_json::json!({
            "b1": derived.head.damping_rate, "b2": derived.impactor.damping_rate,
            "w1": derived.head.omega0_squared, "w2": derived.impactor.omega0_squared,
            "v1": v1, "v2": v2,
            "e0": contact.e0(), "gamma": contact.gamma(), "tau_eps": contact.tau_eps(),
            "tau_sigma": derived.tau_sigma, "time": time, "force": force,
        }));
        cases.push(case);
    }
    std::fs::write(&args[2], serde_json::to_vec(&peer).expect("JSON")).expect("CASES_JSON");
    let mut rounds = Vec::new();
    for _ in 0..7 {
        let start = Instant::now();
        for case in &cases {
            std::hint::black_box(forces(std::hint::black_box(case)));
        }
        rounds.push(start.elapsed().as_secs_f64() * 1e6 / count as f64);
    }
    rounds.sort_by(f64::total_cmp);
    println!("solver_us_per_history {:.2}", rounds[rounds.len() / 2]);
}
