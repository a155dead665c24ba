//! `study`: a 20,000-row parameter study of the rigid model (README's base; impactor velocity
//! and mass, e0, e_inf and gamma drawn per row from a fixed seed, every row distinct and valid).
//!
//! - `study/reference`: the summary-only computation of every row in process, on every core
//!   (the rows validated beforehand; `service::impact` with `"history": false` on as many
//!   threads as `solver.max_concurrent`): the reference rate of issue 32.
//! - `study/engine`: the whole table through [`head_impact::engine::study`] (CSV parsing,
//!   validation, the cache, the permits and the CSV writing), a fresh engine each iteration.
//!
//! The table is written to `target/study-20000.csv` (and its base to `target/study-base.json`)
//! for `benches/study/run.sh`, which times `head-impact study`, the Python module and Dask on
//! the same rows against these.
//!
//! `cargo bench --bench study`

use bytes::Bytes;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use head_impact::config::Settings;
use head_impact::contract::study::{RowCells, StudyBase, StudyTable};
use head_impact::contract::{Contract, Limits};
use head_impact::domain::ImpactCase;
use head_impact::engine::streamed::{StreamBounds, ANSWERS_QUEUED};
use head_impact::engine::{study, Engine};
use serde_json::json;
use std::convert::Infallible;

/// Rows of the table.
const ROWS: usize = 20_000;
/// Where the table and its base are written for `benches/study/run.sh`.
const TABLE_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/target/study-20000.csv");
const BASE_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/target/study-base.json");

fn base() -> serde_json::Value {
    json!({"model": "rigid", "head": {"mass": 4.5, "velocity": 0.0},
        "impactor": {"mass": 5.0, "velocity": 5.0},
        "contact": {"radius": 0.03, "e0": 4e5, "e_inf": 8e5, "gamma": 0.5, "tau_eps": 1e-3}})
}

/// The table: a header and `ROWS` rows from a fixed-seed generator (SplitMix64).
fn table() -> String {
    let mut state: u64 = 2026;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let mut text =
        String::from("impactor.velocity,impactor.mass,contact.e0,contact.e_inf,contact.gamma\n");
    for _ in 0..ROWS {
        let velocity = 1.0 + 9.0 * uniform();
        let mass = 0.5 + 9.5 * uniform();
        let e0 = 10f64.powf(4.5 + 1.5 * uniform());
        let e_inf = e0 * (1.0 + 3.0 * uniform());
        let gamma = 0.2 + 0.8 * uniform();
        text.push_str(&format!("{velocity},{mass},{e0},{e_inf},{gamma}\n"));
    }
    text
}

/// The validated computations of every row.
fn cases(text: &str, contract: &Contract) -> Vec<ImpactCase> {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let table = StudyTable::new(StudyBase::from_value(base()).unwrap(), &header).unwrap();
    lines
        .map(|line| {
            let row = RowCells::Cells(line.split(',').map(str::to_owned).collect());
            table.row(&row, &contract.validator).expect("a valid row")
        })
        .collect()
}

/// The summary answers of `cases` on `threads` threads, each taking 64 cases at a time (as
/// `engine::local_study` does: a static split leaves a core idle whenever the VM slows one
/// thread down); how many were solved.
fn reference(cases: &[ImpactCase], threads: usize) -> usize {
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                let next = &next;
                scope.spawn(move || {
                    let mut solved = 0;
                    loop {
                        let start = next.fetch_add(64, std::sync::atomic::Ordering::Relaxed);
                        if start >= cases.len() {
                            return solved;
                        }
                        solved += cases[start..(start + 64).min(cases.len())]
                            .iter()
                            .filter(|case| head_impact::service::impact(case).is_ok())
                            .count();
                    }
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).sum()
    })
}

/// The whole table through the engine's study; the bytes of its answer.
async fn engine_study(engine: &Engine, table: &Bytes) -> usize {
    let chunks: Vec<Result<Bytes, Infallible>> = (0..table.len())
        .step_by(256 * 1024)
        .map(|at| Ok(table.slice(at..(at + 256 * 1024).min(table.len()))))
        .collect();
    let watch = StreamBounds::none().start();
    let opened = study::open(
        futures_util::stream::iter(chunks),
        StudyBase::from_value(base()).unwrap(),
        engine.line_limit(),
        &watch,
    )
    .await
    .expect("a valid table");
    let (answers, mut lines) = tokio::sync::mpsc::channel(ANSWERS_QUEUED);
    let running = tokio::spawn(opened.run(engine.clone(), watch, answers));
    let mut bytes = 0;
    while let Some(line) = lines.recv().await {
        bytes += line.bytes.len();
    }
    running.await.expect("the study ends");
    bytes
}

fn bench(c: &mut Criterion) {
    let text = table();
    std::fs::write(TABLE_FILE, &text).expect("the table is written");
    std::fs::write(BASE_FILE, base().to_string()).expect("the base is written");
    let settings = Settings::default();
    let threads = settings.solver_concurrency();
    let contract = Contract::new(Limits::default());
    let cases = cases(&text, &contract);
    assert_eq!(reference(&cases, threads), ROWS, "every row solves");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let table = Bytes::from(text);

    let mut group = c.benchmark_group("study");
    group.sample_size(10);
    group.throughput(Throughput::Elements(ROWS as u64));
    group.bench_function("reference", |b| b.iter(|| reference(&cases, threads)));
    group.bench_function("engine", |b| {
        b.iter(|| runtime.block_on(engine_study(&Engine::new(&settings), &table)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
