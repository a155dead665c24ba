//! The solver on the near-lip cases of `tests/data/near_lip_cases.json`: the cut rule's node
//! count and the time of `service::impact` per case (median of 15 rounds over the 24 cases).
//!
//! `cargo run --release --example near_lip_speed` (in a worktree of an older commit, with the
//! file copied in, for a comparison in one run).

use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::domain::ImpactCase;
use head_impact::solver::Solution;

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/near_lip_cases.json"
    );
    let data: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("reference file"))
            .expect("JSON");
    let contract = Contract::new(Limits::default());
    let cases: Vec<ImpactCase> = data["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| ImpactRequest::validate(&c["request"], &contract.validator).expect("valid"))
        .collect();
    let mut nodes: Vec<usize> = cases
        .iter()
        .map(|c| Solution::new(c.scenario()).expect("solves").cut_nodes())
        .collect();
    let mut rounds: Vec<f64> = (0..15)
        .map(|_| {
            let start = std::time::Instant::now();
            for case in &cases {
                std::hint::black_box(head_impact::service::impact(case).expect("answers"));
            }
            start.elapsed().as_secs_f64() * 1e6 / cases.len() as f64
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    let total: usize = nodes.iter().sum();
    nodes.sort_unstable();
    println!(
        "cut nodes: total {total}, median {}, largest {}; impact per case: {:.1} us",
        nodes[nodes.len() / 2],
        nodes[nodes.len() - 1],
        rounds[rounds.len() / 2]
    );
}
