//! A study's CSV input taken in chunks as they arrive ([`RowSplitter`]), and a group of its rows
//! turned into /impact computations ([`row_items`]). The table's rules are
//! [`crate::contract::study`]'s.

use crate::contract::study::{RowCells, StudyTable};
use crate::contract::{Contract, Problem};
use crate::domain::ImpactCase;
use csv_core::{ReadRecordResult, Reader, ReaderBuilder};

/// The UTF-8 byte-order mark some spreadsheets write first.
const BYTE_ORDER_MARK: &[u8] = b"\xEF\xBB\xBF";

/// Splits CSV bytes pushed in chunks of any size into rows, each at most `limit` bytes (a longer
/// row is [`RowCells::Unreadable`], the rows after it are read as usual). Quoted cells may
/// hold commas and line breaks; lines starting with `#` and blank lines are skipped.
pub struct RowSplitter {
    reader: Reader,
    record: Vec<u8>,
    ends: Vec<usize>,
    record_len: usize,
    ends_len: usize,
    limit: usize,
    overlong: bool,
    /// Whether the first bytes have been seen (and a byte-order mark skipped).
    started: bool,
    /// The first bytes while they may still be the start of a byte-order mark.
    first: Vec<u8>,
    ended: bool,
}

impl RowSplitter {
    /// A splitter of rows of at most `limit` bytes.
    pub fn new(limit: usize) -> Self {
        Self {
            reader: ReaderBuilder::new().comment(Some(b'#')).build(),
            record: vec![0; 1024],
            ends: vec![0; 32],
            record_len: 0,
            ends_len: 0,
            limit: limit.max(1),
            overlong: false,
            started: false,
            first: Vec::new(),
            ended: false,
        }
    }

    /// Reads `input`, appending every row it completes to `rows`.
    pub fn push(&mut self, input: &[u8], rows: &mut Vec<RowCells>) {
        if self.started {
            if !input.is_empty() {
                self.read(input, rows);
            }
            return;
        }
        // A mark may come split over chunks: the first bytes wait until they are known not
        // to be one, or to be a whole one.
        self.first.extend_from_slice(input);
        if self.first.len() >= BYTE_ORDER_MARK.len() || !BYTE_ORDER_MARK.starts_with(&self.first) {
            self.start(rows);
        }
    }

    /// The end of the input: the last row, if it has no line ending.
    pub fn finish(&mut self, rows: &mut Vec<RowCells>) {
        if !self.started {
            self.start(rows);
        }
        if !self.ended {
            self.read(&[], rows);
        }
    }

    /// Reads the first bytes, without their byte-order mark.
    fn start(&mut self, rows: &mut Vec<RowCells>) {
        self.started = true;
        let first = std::mem::take(&mut self.first);
        let input = first.strip_prefix(BYTE_ORDER_MARK).unwrap_or(&first);
        if !input.is_empty() {
            self.read(input, rows);
        }
    }

    /// Runs the parser over `input` (empty: the end of the input).
    fn read(&mut self, mut input: &[u8], rows: &mut Vec<RowCells>) {
        let at_end = input.is_empty();
        loop {
            // An empty input tells the parser the input has ended: only at the end.
            if input.is_empty() && !at_end {
                return;
            }
            let (result, read, written, ends) = self.reader.read_record(
                input,
                &mut self.record[self.record_len..],
                &mut self.ends[self.ends_len..],
            );
            input = &input[read..];
            self.record_len += written;
            self.ends_len += ends;
            match result {
                ReadRecordResult::InputEmpty => {}
                ReadRecordResult::OutputFull => {
                    if self.record.len() >= self.limit {
                        // Too long to keep: its bytes are dropped, the row is reported.
                        self.overlong = true;
                        self.record_len = 0;
                        self.ends_len = 0;
                    } else {
                        let grown = (self.record.len() * 2).min(self.limit);
                        self.record.resize(grown, 0);
                    }
                }
                ReadRecordResult::OutputEndsFull => {
                    if self.overlong {
                        self.ends_len = 0;
                    } else {
                        let grown = self.ends.len() * 2;
                        self.ends.resize(grown, 0);
                    }
                }
                ReadRecordResult::Record => {
                    if let Some(row) = self.take() {
                        rows.push(row);
                    }
                }
                ReadRecordResult::End => {
                    self.ended = true;
                    return;
                }
            }
        }
    }

    /// The row just completed; `None` for a blank line.
    fn take(&mut self) -> Option<RowCells> {
        let (len, ends) = (self.record_len, self.ends_len);
        self.record_len = 0;
        self.ends_len = 0;
        if std::mem::take(&mut self.overlong) {
            return Some(RowCells::Unreadable(format!(
                "is longer than {} bytes (server.body_limit_bytes)",
                self.limit
            )));
        }
        let bytes = &self.record[..len];
        if ends == 1 && self.ends[0] == 0 {
            return None;
        }
        let mut cells = Vec::with_capacity(ends);
        let mut start = 0;
        for (i, &end) in self.ends[..ends].iter().enumerate() {
            match std::str::from_utf8(&bytes[start..end]) {
                Ok(cell) => cells.push(cell.to_owned()),
                Err(_) => {
                    return Some(RowCells::Unreadable(format!(
                        "cell {} is not UTF-8 text",
                        i + 1
                    )))
                }
            }
            start = end;
        }
        Some(RowCells::Cells(cells))
    }
}

/// Each row of a group: its /impact computation, or the problem it answers.
pub fn row_items(
    rows: &[RowCells],
    table: &StudyTable,
    contract: &Contract,
) -> Vec<Result<ImpactCase, Problem>> {
    rows.iter()
        .map(|row| table.row(row, &contract.validator))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(chunks: &[&[u8]], limit: usize) -> Vec<RowCells> {
        let mut splitter = RowSplitter::new(limit);
        let mut rows = Vec::new();
        for chunk in chunks {
            splitter.push(chunk, &mut rows);
        }
        splitter.finish(&mut rows);
        rows
    }

    fn cells(cells: &[&str]) -> RowCells {
        RowCells::Cells(cells.iter().map(|c| (*c).to_owned()).collect())
    }

    #[test]
    fn rows_are_the_same_whatever_the_chunks() {
        let text: &[u8] = b"\xEF\xBB\xBFa,b\r\n# a comment\n1,\"2,5\"\n\n\"x\ny\",4\n5,6";
        let whole = split(&[text], 1 << 20);
        assert_eq!(
            whole,
            vec![
                cells(&["a", "b"]),
                cells(&["1", "2,5"]),
                cells(&["x\ny", "4"]),
                cells(&["5", "6"]),
            ]
        );
        for at in 0..text.len() {
            let (left, right) = text.split_at(at);
            assert_eq!(split(&[left, right], 1 << 20), whole, "split at {at}");
        }
        let bytes: Vec<&[u8]> = text.chunks(1).collect();
        assert_eq!(split(&bytes, 1 << 20), whole);
    }

    #[test]
    fn a_row_over_the_limit_is_reported_and_the_next_is_read() {
        let long = format!("{},1\n2,3\n", "9".repeat(5000));
        let rows = split(&[long.as_bytes()], 1000);
        assert!(matches!(&rows[0], RowCells::Unreadable(why) if why.contains("1000 bytes")));
        assert_eq!(rows[1], cells(&["2", "3"]));
        assert_eq!(rows.len(), 2);
    }

    #[test]
    fn a_cell_that_is_not_utf8_is_reported() {
        let rows = split(&[b"1,\xFF\xFE\n2,3\n"], 1000);
        assert!(matches!(&rows[0], RowCells::Unreadable(why) if why.contains("cell 2")));
        assert_eq!(rows[1], cells(&["2", "3"]));
    }
}
