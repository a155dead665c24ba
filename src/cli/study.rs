//! `head-impact study TABLE.csv [--base BASE.json] [-o RESULTS.csv]`: the CSV study of
//! `POST /impact/study` without a server.
//!
//! The same pipeline as the HTTP route ([`head_impact::engine::study`]): the same cache, every
//! core, the rows answered in the order they came in. Reading, solving and writing overlap,
//! and memory stays bounded whatever the table's length. A progress bar goes to standard error
//! when it is a terminal, as `batch` has.

use super::progress::{read_chunks, Progress, READ_BYTES};
use bytes::Bytes;
use head_impact::config::Settings;
use head_impact::contract::study::StudyBase;
use head_impact::contract::Problem;
use head_impact::engine::streamed::{StreamBounds, StreamEnd, ANSWERS_QUEUED};
use head_impact::engine::{study, Engine};
use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;
use tokio::sync::mpsc;

/// Runs the study; the process's exit status: 0 when every row was answered (rows with a
/// problem included), 1 on an I/O error, 2 when a file cannot be opened or the table or the
/// base is refused (the problem JSON on standard error).
pub fn run(
    settings: &Settings,
    table: &Path,
    base: Option<&Path>,
    output: Option<&Path>,
) -> ExitCode {
    let base = match base.map(std::fs::read).transpose() {
        Ok(bytes) => bytes.unwrap_or_default(),
        Err(e) => {
            eprintln!("head-impact: cannot read the base: {e}");
            return ExitCode::from(2);
        }
    };
    let base = match StudyBase::from_json_slice(&base) {
        Ok(base) => base,
        Err(problem) => return refused(&problem),
    };
    let (input, size): (Box<dyn Read + Send>, Option<u64>) = if table == Path::new("-") {
        (Box::new(std::io::stdin()), None)
    } else {
        match std::fs::File::open(table) {
            Ok(f) => {
                let size = f.metadata().ok().map(|m| m.len());
                (Box::new(f), size)
            }
            Err(e) => {
                eprintln!("head-impact: cannot open {}: {e}", table.display());
                return ExitCode::from(2);
            }
        }
    };
    let sink: Box<dyn Write + Send> = match output {
        None => Box::new(std::io::stdout()),
        Some(path) => match std::fs::File::create(path) {
            Ok(f) => Box::new(f),
            Err(e) => {
                eprintln!("head-impact: cannot create {}: {e}", path.display());
                return ExitCode::from(2);
            }
        },
    };
    let runtime = match super::runtime(settings.blocking_threads()) {
        Ok(rt) => rt,
        Err(code) => return code,
    };
    let progress = Progress::new(size, "rows");
    let read_bytes = progress.read_bytes.clone();
    let bar = progress.bar.clone();
    let outcome = runtime.block_on(async {
        let engine = Engine::new(settings);
        let (chunks_in, chunks) = mpsc::channel::<std::io::Result<Bytes>>(4);
        let reader = std::thread::spawn(move || read_chunks(input, &chunks_in, &read_bytes));
        let chunks = Box::pin(futures_util::stream::unfold(
            chunks,
            |mut chunks| async move { chunks.recv().await.map(|chunk| (chunk, chunks)) },
        ));
        // No bounds on the command line: the run ends with its input.
        let watch = StreamBounds::none().start();
        let opened = study::open(chunks, base, engine.line_limit(), &watch).await;
        let opened = match opened {
            Ok(opened) => opened,
            Err(problem) => return Err(problem),
        };
        let (answers, mut lines) = mpsc::channel(ANSWERS_QUEUED);
        // The cache of a finished study is not taken apart answer by answer (20,000 of them
        // take a core some 50 ms): the process is about to end and its memory goes with it.
        std::mem::forget(engine.clone());
        let solving = tokio::spawn(opened.run(engine, watch, answers));
        let writer = tokio::task::spawn_blocking(move || -> std::io::Result<()> {
            let mut out = std::io::BufWriter::with_capacity(READ_BYTES, sink);
            let mut header = true;
            while let Some(line) = lines.blocking_recv() {
                out.write_all(&line.bytes)?;
                if let Some(bar) = &bar {
                    // Rows answered, by their line endings (a quoted line break in a cell
                    // counts once more: the bar is a guide, the table is exact).
                    let ends = line.bytes.iter().filter(|&&b| b == b'\n').count() as u64;
                    bar.inc(ends.saturating_sub(u64::from(header)));
                }
                header = false;
                if lines.is_empty() {
                    out.flush()?;
                }
            }
            out.flush()
        });
        let written = writer.await;
        let end = solving.await;
        Ok((end, written, reader))
    });
    progress.finish();
    match outcome {
        Err(problem) => refused(&problem),
        Ok((end, written, reader)) => {
            let read = reader.join();
            match (end, written, read) {
                (Ok(StreamEnd { cut: None, .. }), Ok(Ok(())), Ok(Ok(()))) => ExitCode::SUCCESS,
                (end, written, read) => {
                    if let Ok(Err(e)) = &read {
                        eprintln!("head-impact: cannot read {}: {e}", table.display());
                    }
                    if let Ok(Err(e)) = &written {
                        eprintln!("head-impact: cannot write the results: {e}");
                    }
                    if let Ok(StreamEnd {
                        cut: Some(why),
                        lines,
                    }) = &end
                    {
                        eprintln!("head-impact: the study stopped after {lines} rows: {why:?}");
                    }
                    ExitCode::FAILURE
                }
            }
        }
    }
}

/// The problem JSON on standard error; exit status 2.
fn refused(problem: &Problem) -> ExitCode {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(&problem.to_json()).and_then(|()| err.flush());
    ExitCode::from(2)
}
