use head_impact::contract::{Contract, ImpactRequest, Limits};
use head_impact::solver::Solution;
use std::time::Instant;
fn main() {
    let c = Contract::new(Limits::default());
    let text = std::fs::read_to_string("tests/data/impact_cases.json").unwrap();
    let root: serde_json::Value = serde_json::from_str(&text).unwrap();
    let shells = root["cases"][0]["request"].clone();
    let rigid = serde_json::json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 4e5, "e_inf": 8e5, "gamma": 0.5, "tau_eps": 1e-3}});
    for body in [shells, rigid] {
        let case = ImpactRequest::validate(&body, &c.validator).unwrap();
        let s = Solution::new(case.scenario()).unwrap();
        let summary = s.summary().unwrap();
        let n = 2000;
        let t = Instant::now();
        for _ in 0..n {
            std::hint::black_box(Solution::new(case.scenario()).unwrap());
        }
        let new = t.elapsed().as_secs_f64() / n as f64 * 1e6;
        let t = Instant::now();
        for _ in 0..n {
            std::hint::black_box(s.summary().unwrap());
        }
        let sum = t.elapsed().as_secs_f64() / n as f64 * 1e6;
        let t = Instant::now();
        for _ in 0..n {
            std::hint::black_box(head_impact::service::impact(&case).unwrap());
        }
        let all = t.elapsed().as_secs_f64() / n as f64 * 1e6;
        println!("nodes {} poles {} new {new:.1} us summary {sum:.1} us impact {all:.1} us omega*T {:.2}", s.cut_nodes(), s.poles().len(), summary.contact_duration.unwrap() / summary.horizon * 200.0);
    }
}
