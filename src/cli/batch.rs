//! `head-impact batch [FILE|-]`: the ndjson batch of `POST /impact/batch` without a server,
//! for pipelines on a cluster node.
//!
//! The same pipeline as a batch streamed in over HTTP ([`head_impact::engine::streamed`]): the
//! same cache, every core, the same answer lines, in order of completion, on standard output.
//! Reading, solving and writing overlap, and memory stays bounded whatever the input's length
//! (a slow reader of standard output slows the reading of the input). A progress bar (lines
//! answered, rate, and the share of the file read and an ETA when the input is a file) goes to
//! standard error when it is a terminal, nothing when it is not.

use bytes::Bytes;
use head_impact::config::Settings;
use head_impact::engine::streamed::{self, StreamEnd};
use head_impact::engine::Engine;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Read, Write};
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// Bytes read from the input at a time.
const READ_BYTES: usize = 256 * 1024;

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
    let progress = Progress::new(size);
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

/// Reads `input` in chunks into `chunks` until its end; the error, if reading failed (it is
/// also sent, so the stream ends there).
fn read_chunks(
    mut input: Box<dyn Read + Send>,
    chunks: &mpsc::Sender<std::io::Result<Bytes>>,
    read_bytes: &AtomicU64,
) -> std::io::Result<()> {
    let mut buffer = vec![0u8; READ_BYTES];
    loop {
        match input.read(&mut buffer) {
            Ok(0) => return Ok(()),
            Ok(n) => {
                read_bytes.fetch_add(n as u64, Ordering::Relaxed);
                if chunks
                    .blocking_send(Ok(Bytes::copy_from_slice(&buffer[..n])))
                    .is_err()
                {
                    return Ok(());
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                let kind = e.kind();
                let _ = chunks.blocking_send(Err(std::io::Error::new(kind, e.to_string())));
                return Err(e);
            }
        }
    }
}

/// The progress bar on a terminal's standard error, or nothing.
struct Progress {
    bar: Option<ProgressBar>,
    read_bytes: Arc<AtomicU64>,
    ticker: Option<std::thread::JoinHandle<()>>,
    done: Arc<std::sync::atomic::AtomicBool>,
}

impl Progress {
    fn new(size: Option<u64>) -> Self {
        let read_bytes = Arc::new(AtomicU64::new(0));
        let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
        if !std::io::stderr().is_terminal() {
            return Self {
                bar: None,
                read_bytes,
                ticker: None,
                done,
            };
        }
        // Lines answered, their rate; with a file, the share read and the time left by it.
        let bar = ProgressBar::new_spinner();
        let template = if size.is_some() {
            "{spinner} {pos} lines answered ({per_sec}) {msg}"
        } else {
            "{spinner} {pos} lines answered ({per_sec}), {elapsed}"
        };
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(200));
        let ticker = size.filter(|&s| s > 0).map(|size| {
            let (bar, read_bytes, done) = (bar.clone(), read_bytes.clone(), done.clone());
            std::thread::spawn(move || {
                let started = std::time::Instant::now();
                while !done.load(Ordering::Relaxed) {
                    let read = read_bytes.load(Ordering::Relaxed) as f64 / size as f64;
                    let elapsed = started.elapsed().as_secs_f64();
                    let left = if read > 0.0 {
                        format!(", about {:.0} s left", elapsed * (1.0 - read) / read)
                    } else {
                        String::new()
                    };
                    bar.set_message(format!("{:.0} % of the file read{left}", 100.0 * read));
                    std::thread::sleep(Duration::from_millis(250));
                }
            })
        });
        Self {
            bar: Some(bar),
            read_bytes,
            ticker,
            done,
        }
    }

    fn finish(self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(ticker) = self.ticker {
            let _ = ticker.join();
        }
        if let Some(bar) = self.bar {
            bar.finish_with_message("done");
        }
    }
}
