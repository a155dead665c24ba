//! Where the time of one `POST /impact` computation goes, part by part (issue 13).
//!
//! `cargo run --release --example solve_parts [ROUNDS]`
//!
//! For the first reference case (256 samples), times each part of the computation in turn, many
//! times, and prints the median of each part per round: `Solution::new` (the zeros counted by
//! the argument principle and located by Newton, the residues, the cut rule), `summary` (the
//! scan for the contact's end, the Newton refinements of the peak and the end, the impulse),
//! the grid of 256 and of 4096 forces over the contact (`force_on_grid`), and the whole
//! `service::impact` (the above and the severity block, serialization excluded). The criterion
//! benchmarks (`cargo bench --bench solve`) time the totals; this splits them. To compare two
//! commits, build this example at each and run the binaries alternately.

use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::solver::Solution;
use std::hint::black_box;
use std::time::Instant;

const CASE: &str = include_str!("../tests/data/impact_cases.json");
/// Timed repetitions per round.
const REPETITIONS: usize = 2000;

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .map_or(5, |arg| arg.parse().expect("ROUNDS: a whole number"));
    let reference: serde_json::Value = serde_json::from_str(CASE).expect("reference file");
    let contract = Contract::new(Limits::default());
    let mut body = reference["cases"][0]["request"].clone();
    body["output"] = serde_json::json!({ "samples": 256 });
    let case = ImpactRequest::validate(&body, &contract.validator).expect("valid request");
    let solution = Solution::new(case.scenario()).expect("solves");
    println!(
        "first reference case: {} poles, {} cut nodes",
        solution.poles().len(),
        solution.cut_nodes()
    );
    println!("median per part (us): new, summary, grid of 256, grid of 4096, impact (256)");
    for _ in 0..rounds {
        let mut parts: Vec<Vec<f64>> = (0..5).map(|_| Vec::with_capacity(REPETITIONS)).collect();
        for _ in 0..REPETITIONS {
            let start = Instant::now();
            let solution = black_box(Solution::new(black_box(case.scenario())).expect("solves"));
            let solved = Instant::now();
            let summary = black_box(solution.summary().expect("summary"));
            let summarised = Instant::now();
            let end = summary.contact_duration.unwrap_or(summary.horizon);
            let mut times = vec![start, solved, summarised];
            for samples in [256, 4096] {
                black_box(solution.force_on_grid(
                    end / (samples - 1) as f64,
                    samples,
                    summary.contact_duration,
                ));
                times.push(Instant::now());
            }
            black_box(head_impact::service::impact(black_box(&case)).expect("solves"));
            times.push(Instant::now());
            for (part, pair) in parts.iter_mut().zip(times.windows(2)) {
                part.push((pair[1] - pair[0]).as_secs_f64() * 1e6);
            }
        }
        let medians: Vec<String> = parts
            .iter_mut()
            .map(|part| format!("{:.1}", median(part)))
            .collect();
        println!("{}", medians.join(" "));
    }
}
