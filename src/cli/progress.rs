//! What `batch` and `study` share: the input read in chunks, and the progress bar on a
//! terminal's standard error (items answered, their rate, and the share of the file read and
//! an ETA when the input is a file; nothing when standard error is not a terminal).

use bytes::Bytes;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Read};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// Bytes read from the input at a time.
pub const READ_BYTES: usize = 256 * 1024;

/// Reads `input` in chunks into `chunks` until its end; the error, if reading failed (it is
/// also sent, so the stream ends there).
pub fn read_chunks(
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
pub struct Progress {
    /// The bar, on a terminal.
    pub bar: Option<ProgressBar>,
    /// Bytes of the input read so far.
    pub read_bytes: Arc<AtomicU64>,
    ticker: Option<std::thread::JoinHandle<()>>,
    done: Arc<std::sync::atomic::AtomicBool>,
}

impl Progress {
    /// A bar counting `items` (`lines`, `rows`) answered, when standard error is a terminal.
    pub fn new(size: Option<u64>, items: &str) -> Self {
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
            format!("{{spinner}} {{pos}} {items} answered ({{per_sec}}) {{msg}}")
        } else {
            format!("{{spinner}} {{pos}} {items} answered ({{per_sec}}), {{elapsed}}")
        };
        if let Ok(style) = ProgressStyle::with_template(&template) {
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

    /// Stops the bar.
    pub fn finish(self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(ticker) = self.ticker {
            let _ = ticker.join();
        }
        if let Some(bar) = self.bar {
            bar.finish_with_message("done");
        }
    }
}
