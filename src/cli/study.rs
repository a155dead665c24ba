//! `head-impact study TABLE.csv [--base BASE.json] [-o RESULTS.csv]`: the CSV study of
//! `POST /impact/study` without a server.
//!
//! The rows of `POST /impact/study`, byte for byte, answered in this process
//! ([`head_impact::engine::local_study`], without the cache) on `solver.max_concurrent`
//! threads, in the order they came in. The table is read and split ahead on one thread and
//! written behind on another, in blocks of about [`BLOCK_ROWS`] rows and at most
//! [`BLOCK_BYTES`] of input (and one chunk more), so memory stays bounded whatever the table's
//! length. A progress bar goes to standard error when it is a terminal, as `batch` has.

use super::progress::{Progress, READ_BYTES};
use head_impact::config::Settings;
use head_impact::contract::study::{RowCells, StudyBase, StudyTable};
use head_impact::contract::{Contract, Problem};
use head_impact::engine::local_study;
use head_impact::service::ndjson::{stream_cut, StreamCut};
use head_impact::service::study::RowSplitter;
use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};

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
    let progress = Progress::new(size, "rows");
    let (read_bytes, bar) = (progress.read_bytes.clone(), progress.bar.clone());
    let line_limit = settings.server.body_limit_bytes;
    // Blocks of rows are read and split ahead on a thread of their own, and written behind on
    // another, while the solver threads answer the block between them.
    let (blocks_in, blocks) = std::sync::mpsc::sync_channel::<std::io::Result<Vec<RowCells>>>(1);
    let reader =
        std::thread::spawn(move || read_blocks(input, line_limit, &read_bytes, &blocks_in));
    let (lines_out, lines) = std::sync::mpsc::sync_channel::<Vec<u8>>(2);
    let writer = std::thread::spawn(move || -> std::io::Result<()> {
        let mut out = std::io::BufWriter::with_capacity(READ_BYTES, sink);
        for block in lines {
            out.write_all(&block)?;
        }
        out.flush()
    });
    let solved = answer_blocks(settings, base, &blocks, &lines_out, bar.as_ref());
    drop((blocks, lines_out));
    let written = writer.join();
    let read = reader.join();
    progress.finish();
    match solved {
        Err(problem) => refused(&problem),
        Ok(cut) => match (cut, written, read) {
            (None, Ok(Ok(())), Ok(Ok(()))) => ExitCode::SUCCESS,
            (cut, written, read) => {
                if let Ok(Err(e)) = &read {
                    eprintln!("head-impact: cannot read {}: {e}", table.display());
                }
                if let Ok(Err(e)) = &written {
                    eprintln!("head-impact: cannot write the results: {e}");
                }
                if let Some(rows) = cut {
                    eprintln!("head-impact: the study stopped after {rows} rows");
                }
                ExitCode::FAILURE
            }
        },
    }
}

/// A block ends with the chunk read ([`READ_BYTES`]) that brings it to this many rows, or to
/// [`BLOCK_BYTES`] of input.
const BLOCK_ROWS: usize = 4096;
/// Input bytes of a block, at most this and one chunk more: what bounds a run's memory.
const BLOCK_BYTES: usize = 4 * 1024 * 1024;

/// Reads `input` and sends its rows (the header the first) in blocks; a read error ends the
/// blocks, sent as the last one and returned.
fn read_blocks(
    mut input: Box<dyn Read + Send>,
    line_limit: usize,
    read_bytes: &AtomicU64,
    blocks: &SyncSender<std::io::Result<Vec<RowCells>>>,
) -> std::io::Result<()> {
    let mut splitter = RowSplitter::new(line_limit);
    let mut buffer = vec![0u8; READ_BYTES];
    let (mut rows, mut bytes) = (Vec::new(), 0);
    loop {
        match input.read(&mut buffer) {
            Ok(0) => {
                splitter.finish(&mut rows);
                let _ = blocks.send(Ok(rows));
                return Ok(());
            }
            Ok(n) => {
                read_bytes.fetch_add(n as u64, Ordering::Relaxed);
                splitter.push(&buffer[..n], &mut rows);
                bytes += n;
                if rows.len() >= BLOCK_ROWS || bytes >= BLOCK_BYTES {
                    if blocks.send(Ok(std::mem::take(&mut rows))).is_err() {
                        return Ok(());
                    }
                    bytes = 0;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = blocks.send(Ok(rows));
                let _ = blocks.send(Err(std::io::Error::new(e.kind(), e.to_string())));
                return Err(e);
            }
        }
    }
}

/// Answers the blocks as they come: the header line, then each block's rows, to `lines`.
/// The number of rows answered if the input could not be read to its end (a last row then
/// says from which row on nothing was answered).
///
/// # Errors
/// The problem of the whole table: its header is missing or names a column that is not a
/// field.
fn answer_blocks(
    settings: &Settings,
    base: StudyBase,
    blocks: &Receiver<std::io::Result<Vec<RowCells>>>,
    lines: &SyncSender<Vec<u8>>,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<Option<usize>, Problem> {
    let contract = Contract::new(settings.request_limits());
    let threads = settings.solver_concurrency();
    let mut table: Option<StudyTable> = None;
    let mut answered = 0;
    for block in blocks {
        let mut rows = match block {
            Ok(rows) => rows,
            Err(e) => {
                let problem = stream_cut(answered, "rows", StreamCut::Unreadable(e.to_string()));
                let mut line = Vec::new();
                if let Some(table) = &table {
                    table.write_row(&mut line, &RowCells::Cells(Vec::new()), Err(&problem));
                }
                let _ = lines.send(line);
                return Ok(Some(answered));
            }
        };
        let table = match &table {
            Some(table) => table,
            None if rows.is_empty() => continue,
            None => {
                let opened = table.insert(StudyTable::of_header_row(base.clone(), rows.first())?);
                rows.remove(0);
                if lines.send(opened.header_line()).is_err() {
                    return Ok(Some(answered));
                }
                opened
            }
        };
        let out: Vec<u8> =
            local_study::answer_rows(table, rows.len(), &|i| rows[i].clone(), &contract, threads);
        if lines.send(out).is_err() {
            return Ok(Some(answered));
        }
        answered += rows.len();
        if let Some(bar) = bar {
            bar.inc(rows.len() as u64);
        }
    }
    if table.is_none() {
        // No header at all: refused as the route refuses it.
        StudyTable::of_header_row(base, None)?;
    }
    Ok(None)
}

/// The problem JSON on standard error; exit status 2.
fn refused(problem: &Problem) -> ExitCode {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(&problem.to_json()).and_then(|()| err.flush());
    ExitCode::from(2)
}
