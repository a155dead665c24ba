//! A batch streamed as `application/x-ndjson`: one `/impact` request a line.
//!
//! The body is cut into lines as its bytes arrive ([`LineSplitter`]), so a stream of any length
//! is read with one line's worth of memory; a line longer than the limit is skipped to its end
//! without being held, and answered as its own problem. Blank lines (a trailing newline
//! included) are not requests and take no index.

use crate::contract::Request;
use crate::contract::{Contract, ImpactRequest, Problem, ProblemKind};
use crate::domain::ImpactCase;

/// One line of the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Line {
    /// The bytes of a request line (without its line ending).
    Request(Vec<u8>),
    /// A line over the limit; its bytes were skipped.
    TooLong,
}

/// Cuts a byte stream into [`Line`]s.
#[derive(Debug)]
pub struct LineSplitter {
    limit: usize,
    current: Vec<u8>,
    /// Inside a line already reported as [`Line::TooLong`].
    skipping: bool,
}

impl LineSplitter {
    /// A splitter for lines of at most `limit` bytes (line ending excluded).
    pub fn new(limit: usize) -> Self {
        Self {
            limit,
            current: Vec::new(),
            skipping: false,
        }
    }

    /// Appends the lines `bytes` completes (or finds too long) to `lines`.
    pub fn push(&mut self, mut bytes: &[u8], lines: &mut Vec<Line>) {
        while !bytes.is_empty() {
            let (piece, rest, ends) = match bytes.iter().position(|&b| b == b'\n') {
                Some(at) => (&bytes[..at], &bytes[at + 1..], true),
                None => (bytes, &[][..], false),
            };
            bytes = rest;
            if !self.skipping {
                if self.current.len() + piece.len()
                    > self.limit + usize::from(piece.ends_with(b"\r"))
                {
                    self.skipping = true;
                    self.current = Vec::new();
                    lines.push(Line::TooLong);
                } else {
                    self.current.extend_from_slice(piece);
                }
            }
            if ends {
                self.end_line(lines);
            }
        }
    }

    /// The last line, if the stream did not end with a line ending.
    pub fn finish(mut self, lines: &mut Vec<Line>) {
        self.end_line(lines);
    }

    fn end_line(&mut self, lines: &mut Vec<Line>) {
        if self.skipping {
            self.skipping = false;
            return;
        }
        let mut line = std::mem::take(&mut self.current);
        if line.last() == Some(&b'\r') {
            line.pop();
        }
        if line.iter().any(|b| !b.is_ascii_whitespace()) {
            lines.push(Line::Request(line));
        }
    }
}

/// Each line validated as a `POST /impact` body: the computation, or the problem
/// `POST /impact` would answer for it (a line over the limit: 413).
pub fn line_items(
    lines: &[Line],
    contract: &Contract,
    limit: usize,
) -> Vec<Result<ImpactCase, Problem>> {
    lines
        .iter()
        .map(|line| match line {
            Line::Request(bytes) => {
                ImpactRequest::from_json_slice(bytes, &contract.validator).map_err(Problem::from)
            }
            Line::TooLong => Err(line_too_large(limit)),
        })
        .collect()
}

/// 413 of one line over the limit.
pub fn line_too_large(limit: usize) -> Problem {
    Problem::new(
        413,
        ProblemKind::PayloadTooLarge,
        "The line is too large",
        format!(
            "a line of a streamed batch may hold at most {limit} bytes (server.body_limit_bytes)"
        ),
    )
}

/// The last line of a stream cut short: the lines (or rows: `items` names them) from
/// `first_unread` on were not answered.
pub fn stream_cut(first_unread: usize, items: &str, why: StreamCut) -> Problem {
    match why {
        StreamCut::Timeout { limit_ms } => Problem::new(
            408,
            ProblemKind::Timeout,
            "The stream took too long",
            format!(
                "the stream did not end within {limit_ms} ms (server.stream_timeout_ms); {items} from index {first_unread} on were not answered"
            ),
        ),
        StreamCut::Idle { limit_ms } => Problem::new(
            408,
            ProblemKind::Timeout,
            "The stream made no progress",
            format!(
                "no byte of the body arrived and no answer line was taken for {limit_ms} ms (server.stream_idle_timeout_ms); {items} from index {first_unread} on were not answered"
            ),
        ),
        StreamCut::Unreadable(error) => Problem::unreadable_body(format!(
            "{error}; {items} from index {first_unread} on were not answered"
        )),
    }
}

/// Why a stream ended before its last line was answered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StreamCut {
    /// `server.stream_timeout_ms` passed.
    Timeout {
        /// The limit (ms).
        limit_ms: u64,
    },
    /// `server.stream_idle_timeout_ms` passed with no byte of the body read and no answer line
    /// taken.
    Idle {
        /// The limit (ms).
        limit_ms: u64,
    },
    /// The body could not be read further (the client went away, ...).
    Unreadable(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(chunks: &[&[u8]], limit: usize) -> Vec<Line> {
        let mut splitter = LineSplitter::new(limit);
        let mut lines = Vec::new();
        for chunk in chunks {
            splitter.push(chunk, &mut lines);
        }
        splitter.finish(&mut lines);
        lines
    }

    fn request(text: &str) -> Line {
        Line::Request(text.as_bytes().to_vec())
    }

    #[test]
    fn lines_are_cut_wherever_the_chunks_end() {
        let whole: &[u8] = b"{\"a\":1}\r\n\n  \n{\"b\":2}\n{\"c\":3}";
        let expected = vec![
            request("{\"a\":1}"),
            request("{\"b\":2}"),
            request("{\"c\":3}"),
        ];
        assert_eq!(split(&[whole], 100), expected);
        for cut in 0..whole.len() {
            let (a, b) = whole.split_at(cut);
            assert_eq!(split(&[a, b], 100), expected, "cut at {cut}");
        }
        let bytes: Vec<&[u8]> = whole.chunks(1).collect();
        assert_eq!(split(&bytes, 100), expected);
    }

    #[test]
    fn a_line_over_the_limit_is_one_too_long_line_and_the_next_line_is_read() {
        let lines = split(&[b"12345", b"678\n1234\n", b"123456789", b"0\n"], 5);
        assert_eq!(lines, vec![Line::TooLong, request("1234"), Line::TooLong]);
        // Exactly at the limit is fine, and a CRLF ending does not count.
        assert_eq!(
            split(&[b"12345\r\n12345"], 5),
            vec![request("12345"), request("12345")]
        );
        assert_eq!(split(&[b"123456"], 5), vec![Line::TooLong]);
    }
}
