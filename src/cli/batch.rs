//! `head-impact batch [FILE|-]`: the ndjson batch of `POST /impact/batch` without a server,
//! for pipelines on a cluster node.
//!
//! The same pipeline as a batch streamed in over HTTP ([`head_impact::engine::streamed`]): the
//! same cache, every core, the same answer lines, in order of completion, on standard output.
//! Reading, solving and writing overlap, and memory stays bounded whatever the input's length
//! (a slow reader of standard output slows the reading of the input). A progress bar (lines
//! answered, rate, and the share of the file read and an ETA when the input is a file) goes to
//! standard error when it is a terminal, nothing when it is not.

use super::progress::{read_chunks, Progress, READ_BYTES};
use bytes::Bytes;
use head_impact::config::Settings;
use head_impact::engine::streamed::{self, StreamEnd};
use head_impact::engine::Engine;
use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;
use tokio::sync::mpsc;

/// Runs the batch; the process's exit status.
pub fn run(settings: &Settings, file: &Path) -> ExitCode {
    let (input, size): (Box<dyn Read + Send>, Option<u64>) = if file == Path::new("-") {
        (Box::new(std::io::stdin()), None)
    } else {
        match std::fs::File::open(file) {
            Ok(f) => {
                let size = f.metadata().ok().map(|m| m.len());
                (Box::new(f), size)
            }
            Err(e) => {
                eprintln!("head-impact: cannot open {}: {e}", file.display());
                return ExitCode::from(2);
            }
        }
    };
    // The server's bound: the solves hold at most one thread per permit, the writer one more.
    let runtime = match super::runtime(settings.blocking_threads()) {
        Ok(rt) => rt,
        Err(code) => return code,
    };
    let progress = Progress::new(size, "lines");
    let read_bytes = progress.read_bytes.clone();
    let outcome = runtime.block_on(async {
        let engine = Engine::new(settings);
        let (chunks_in, chunks) = mpsc::channel::<std::io::Result<Bytes>>(4);
        let reader = std::thread::spawn(move || read_chunks(input, &chunks_in, &read_bytes));
        let (answers, mut lines) = mpsc::channel(streamed::ANSWERS_QUEUED);
        let chunks = futures_util::stream::unfold(chunks, |mut chunks| async move {
            chunks.recv().await.map(|chunk| (chunk, chunks))
        });
        let solving = tokio::spawn(streamed::solve_stream(
            engine.clone(),
            Box::pin(chunks),
            engine.line_limit(),
            // No timeouts on the command line: the run ends with its input.
            streamed::StreamBounds::none(),
            answers,
        ));
        let bar = progress.bar.clone();
        let writer = tokio::task::spawn_blocking(move || -> std::io::Result<()> {
            let mut out = std::io::BufWriter::with_capacity(READ_BYTES, std::io::stdout().lock());
            while let Some(line) = lines.blocking_recv() {
                out.write_all(&line.bytes)?;
                if let Some(bar) = &bar {
                    bar.inc(1);
                }
                if lines.is_empty() {
                    out.flush()?;
                }
            }
            out.flush()
        });
        let written = writer.await;
        let end = solving.await;
        let read = reader.join();
        (end, written, read)
    });
    progress.finish();
    match outcome {
        (Ok(StreamEnd { cut: None, .. }), Ok(Ok(())), Ok(Ok(()))) => ExitCode::SUCCESS,
        (end, written, read) => {
            if let Ok(Err(e)) = &read {
                eprintln!("head-impact: cannot read {}: {e}", file.display());
            }
            if let Ok(Err(e)) = &written {
                eprintln!("head-impact: cannot write the answers: {e}");
            }
            if let Ok(StreamEnd {
                cut: Some(why),
                lines,
            }) = &end
            {
                eprintln!("head-impact: the batch stopped after {lines} lines: {why:?}");
            }
            ExitCode::FAILURE
        }
    }
}
