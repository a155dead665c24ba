//! How sent values appear in error messages: short, and never the client's bytes at length.

use serde_json::Value;
use std::borrow::Cow;
use std::fmt;

/// Longest text (an object name, a string value) shown in a message; longer texts are cut, so a
/// client's 1 MB string does not come back in the answer.
pub(crate) const SHOWN_CHARS: usize = 64;

/// A text cut after [`SHOWN_CHARS`] characters, `...` marking the cut.
pub(crate) fn text(s: &str) -> Cow<'_, str> {
    match s.char_indices().nth(SHOWN_CHARS) {
        None => Cow::Borrowed(s),
        Some((end, _)) => Cow::Owned(format!("{}...", &s[..end])),
    }
}

/// A number as a message shows it: plain decimals for ordinary magnitudes, exponent notation
/// otherwise (Rust's `{}` writes 1e300 as 301 digits).
#[derive(Debug, Clone, Copy)]
pub(super) struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// A JSON value as a message shows it: numbers by [`Num`], strings quoted and cut, anything
/// else by its kind.
pub(super) fn value(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) => Num(x).to_string(),
            None => n.to_string(),
        },
        Value::String(s) => format!("{:?}", text(s)),
        other => super::parse::kind(other).to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_at_every_magnitude() {
        for (x, shown) in [
            (0.08, "0.08"),
            (6.5e9, "6500000000"),
            (1e300, "1e300"),
            (-2.1187062952486806e-280, "-2.1187062952486806e-280"),
            (f64::from_bits(1), "5e-324"),
            (-0.0, "-0"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Num(x).to_string(), shown);
        }
    }

    #[test]
    fn values_are_cut_or_named_by_kind() {
        assert_eq!(value(&Value::from("abc")), "\"abc\"");
        let long = value(&Value::from("x".repeat(10_000)));
        assert_eq!(long.len(), SHOWN_CHARS + 5, "{long}");
        assert_eq!(value(&serde_json::json!([1, 2])), "an array");
        assert_eq!(value(&serde_json::json!(2.5)), "2.5");
        assert_eq!(value(&serde_json::json!(u64::MAX)), "1.8446744073709552e19");
    }
}
