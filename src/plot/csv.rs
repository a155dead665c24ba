//! The force history as CSV (RFC 4180: a header line, CRLF line ends).

/// The header line of [`force_history_csv`]: time in s, force in N.
pub const CSV_HEADER: &str = "time,force";

/// `time,force` then one line per sample, every line ending in CRLF (RFC 4180). Numbers are
/// written exactly as in the JSON answer (shortest text that reads back as the same f64).
pub fn force_history_csv(time: &[f64], force: &[f64]) -> String {
    let mut out = String::with_capacity(16 + time.len() * 48);
    out.push_str(CSV_HEADER);
    out.push_str("\r\n");
    for (t, f) in time.iter().zip(force) {
        push_number(&mut out, *t);
        out.push(',');
        push_number(&mut out, *f);
        out.push_str("\r\n");
    }
    out
}

/// The number as serde_json writes it (`0.0`, `1.0976193061460783e-6`).
fn push_number(out: &mut String, value: f64) {
    match serde_json::Number::from_f64(value) {
        Some(number) => out.push_str(&number.to_string()),
        // Not reached: the answers hold finite numbers only.
        None => out.push_str("NaN"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_the_json_numbers() {
        let csv = force_history_csv(&[0.0, 5.85353020518062e-7], &[0.0, 8099.151928216747]);
        assert_eq!(
            csv,
            "time,force\r\n0.0,0.0\r\n5.85353020518062e-7,8099.151928216747\r\n"
        );
    }
}
