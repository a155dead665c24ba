//! Answer lines kept on disk while a client is not reading, so that a client that sends its
//! whole body before it reads the answer (Python's `urllib`, `requests`, httpx and the
//! generated clients do) is served however long its body is.
//!
//! Without it such a client and the server wait for each other: the server stops reading the
//! body when the answers it has made are not read (its memory is bounded), and the client
//! reads nothing before it has sent everything. [`frames`] relays a stream's answer lines to
//! the response body: lines go out as fast as the client takes them; while it takes none they
//! are gathered in memory up to one frame ([`FRAME_BYTES`]), then appended to a spool file
//! (`server.spool_dir`), which frees their place in the stream's window so that solving and
//! the reading of the body go on. The file is unlinked as soon as it is opened, so it
//! disappears with its request (or the process); it is emptied whenever the client has read
//! it all, and it holds at most `server.spool_max_bytes` (plus one line): beyond that the
//! lines wait in memory, and the stream is back to TCP back-pressure and its idle timeout.

use super::core::StreamSettings;
use super::streamed::{AnswerLine, Progress};
use bytes::Bytes;
use futures_util::Stream;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tokio::io::{AsyncReadExt, AsyncSeekExt, AsyncWriteExt};
use tokio::sync::mpsc;

/// Most bytes of one frame of the answer, and of the lines gathered in memory before the
/// spool is used.
pub const FRAME_BYTES: usize = 256 * 1024;

/// The answer body of a stream: `lines` in frames of ready lines, spooled (up to
/// `spool_max_bytes`; 0: never) while the client is not reading. Each frame taken by the
/// client touches `progress`.
pub fn frames(
    lines: mpsc::Receiver<AnswerLine>,
    settings: &StreamSettings,
    spool_max_bytes: u64,
    progress: Arc<Progress>,
) -> impl Stream<Item = Bytes> + Send + 'static {
    let (out, taken) = mpsc::channel(1);
    let dir = settings.spool_dir.clone();
    tokio::spawn(relay(lines, out, dir, spool_max_bytes));
    futures_util::stream::unfold((taken, progress), |(mut taken, progress)| async move {
        let frame = taken.recv().await?;
        progress.touch();
        Some((frame, (taken, progress)))
    })
}

/// Moves lines from `lines` to `out`: straight on while `out` takes them, through memory and
/// the spool file while it does not.
async fn relay(
    mut lines: mpsc::Receiver<AnswerLine>,
    out: mpsc::Sender<Bytes>,
    dir: std::path::PathBuf,
    spool_max_bytes: u64,
) {
    let mut pending: Vec<u8> = Vec::new();
    let mut spool: Option<SpoolFile> = None;
    let mut spooling = spool_max_bytes > 0;
    let mut input_open = true;
    loop {
        let unread = spool.as_ref().map_or(0, SpoolFile::unread);
        let has_output = !pending.is_empty() || unread > 0;
        if !input_open && !has_output {
            return;
        }
        let to_memory = unread == 0 && pending.len() < FRAME_BYTES;
        let to_spool = spooling && unread < spool_max_bytes;
        tokio::select! {
            biased;
            permit = out.reserve(), if has_output => {
                let Ok(permit) = permit else {
                    return; // The client has gone.
                };
                let frame = if pending.is_empty() {
                    let Some(file) = spool.as_mut() else { return };
                    match file.read(FRAME_BYTES).await {
                        Ok(frame) => frame,
                        Err(e) => {
                            tracing::error!(error = %e, "cannot read the spool file");
                            return;
                        }
                    }
                } else {
                    // The lines already made go out together.
                    while pending.len() < FRAME_BYTES {
                        match lines.try_recv() {
                            Ok(line) => pending.extend_from_slice(&line.bytes),
                            Err(mpsc::error::TryRecvError::Empty) => break,
                            Err(mpsc::error::TryRecvError::Disconnected) => {
                                input_open = false;
                                break;
                            }
                        }
                    }
                    std::mem::take(&mut pending)
                };
                permit.send(Bytes::from(frame));
            }
            line = lines.recv(), if input_open && (to_memory || to_spool) => match line {
                None => input_open = false,
                Some(line) if to_memory => pending.extend_from_slice(&line.bytes),
                Some(line) => {
                    if spool.is_none() {
                        match SpoolFile::create(&dir).await {
                            Ok(file) => spool = Some(file),
                            Err(e) => {
                                tracing::error!(error = %e, dir = %dir.display(), "cannot create a spool file; the stream waits for its client instead");
                                spooling = false;
                            }
                        }
                    }
                    let written = match spool.as_mut() {
                        Some(file) => file.write(&line.bytes).await,
                        None => Err(std::io::Error::other("no spool file")),
                    };
                    if let Err(e) = written {
                        tracing::error!(error = %e, "cannot write the spool file");
                        return;
                    }
                }
            },
        }
    }
}

/// Tells spool files of one process apart.
static SPOOL_FILES: AtomicU64 = AtomicU64::new(0);

/// An unlinked file read in the order it was written.
struct SpoolFile {
    writer: tokio::fs::File,
    reader: tokio::fs::File,
    /// Bytes not yet written to the file.
    buffer: Vec<u8>,
    /// Bytes in the file, and how many of them have been read.
    written: u64,
    read: u64,
}

impl SpoolFile {
    async fn create(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join(format!(
            "head-impact-spool-{}-{}",
            std::process::id(),
            SPOOL_FILES.fetch_add(1, Ordering::Relaxed)
        ));
        let writer = tokio::fs::OpenOptions::new()
            .append(true)
            .create_new(true)
            .open(&path)
            .await?;
        let reader = tokio::fs::File::open(&path).await;
        // Unlinked at once: the open handles keep it, nothing outlives them.
        let removed = tokio::fs::remove_file(&path).await;
        let reader = reader?;
        removed?;
        Ok(Self {
            writer,
            reader,
            buffer: Vec::new(),
            written: 0,
            read: 0,
        })
    }

    /// Bytes written and not yet read.
    fn unread(&self) -> u64 {
        self.written - self.read + self.buffer.len() as u64
    }

    async fn write(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.buffer.extend_from_slice(bytes);
        if self.buffer.len() >= FRAME_BYTES {
            self.flush().await?;
        }
        Ok(())
    }

    async fn flush(&mut self) -> std::io::Result<()> {
        self.writer.write_all(&self.buffer).await?;
        self.writer.flush().await?;
        self.written += self.buffer.len() as u64;
        self.buffer.clear();
        Ok(())
    }

    /// Up to `most` bytes from where the last read ended; the file is emptied once all of it
    /// has been read.
    async fn read(&mut self, most: usize) -> std::io::Result<Vec<u8>> {
        if self.read == self.written {
            self.flush().await?;
        }
        let want = usize::try_from(self.written - self.read).map_or(most, |left| left.min(most));
        let mut frame = vec![0; want];
        self.reader.read_exact(&mut frame).await?;
        self.read += want as u64;
        if self.read == self.written && self.buffer.is_empty() {
            self.writer.set_len(0).await?;
            self.reader.seek(std::io::SeekFrom::Start(0)).await?;
            self.written = 0;
            self.read = 0;
        }
        Ok(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use futures_util::StreamExt;

    fn settings(dir: &Path) -> StreamSettings {
        StreamSettings {
            idle_timeout: std::time::Duration::from_secs(10),
            spool_dir: dir.to_owned(),
            spool_max_bytes: 1 << 30,
        }
    }

    /// Every line comes out once, in order, whether the reader keeps up or not; the spool
    /// directory is left empty.
    #[tokio::test]
    async fn lines_written_while_nobody_reads_come_out_in_order_and_leave_no_file() {
        let dir =
            std::env::temp_dir().join(format!("head-impact-spool-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (lines_in, lines) = mpsc::channel(4);
        let body = frames(lines, &settings(&dir), 1 << 30, Progress::new());
        let expected: Vec<u8> = (0..20_000)
            .flat_map(|i| {
                format!("{{\"index\":{i},\"pad\":\"{}\"}}\n", "x".repeat(i % 700)).into_bytes()
            })
            .collect();
        // All lines are accepted with nobody reading: they go to the spool.
        let writer = {
            let expected = expected.clone();
            tokio::spawn(async move {
                for line in expected.split_inclusive(|&b| b == b'\n') {
                    lines_in
                        .send(AnswerLine::unheld(line.to_vec()))
                        .await
                        .unwrap();
                }
            })
        };
        tokio::time::timeout(std::time::Duration::from_secs(20), writer)
            .await
            .expect("the relay takes every line while nobody reads")
            .unwrap();
        let spooled = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(spooled, 0, "the spool file is unlinked");
        let got: Vec<u8> = body.map(|b| b.to_vec()).concat().await;
        assert_eq!(got.len(), expected.len());
        assert!(
            got == expected,
            "the lines come out in the order they went in"
        );
        std::fs::remove_dir(&dir).unwrap();
    }

    /// With no spool, a reader that does not read stops the lines after one frame of memory.
    #[tokio::test]
    async fn without_a_spool_lines_wait_for_the_reader() {
        let dir = std::env::temp_dir();
        let (lines_in, lines) = mpsc::channel(1);
        let body = frames(lines, &settings(&dir), 0, Progress::new());
        let line = vec![b'x'; 64 * 1024];
        let mut sent = 0;
        while tokio::time::timeout(
            std::time::Duration::from_millis(200),
            lines_in.send(AnswerLine::unheld(line.clone())),
        )
        .await
        .is_ok()
        {
            sent += 1;
            assert!(sent < 64, "lines are held back without a reader");
        }
        drop(lines_in);
        let got: Vec<u8> = body.map(|b| b.to_vec()).concat().await;
        assert_eq!(got.len(), sent * line.len());
    }
}
