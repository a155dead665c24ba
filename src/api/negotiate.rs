//! Content negotiation on `Accept` (RFC 9110 section 12.5.1) for the operations that answer
//! more than JSON: POST /impact and /impact/sweep (JSON, SVG, CSV), /impact/uncertainty and
//! /root-locus (JSON, SVG).

use crate::contract::Problem;
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::Response;

/// The JSON answer, the default.
pub const JSON: &str = "application/json";
/// An SVG plot of the answer.
pub const SVG: &str = "image/svg+xml";
/// The force history as CSV.
pub const CSV: &str = "text/csv";
/// `Content-Type` of a CSV answer (RFC 4180 with its `header` parameter).
pub const CSV_CONTENT_TYPE: &str = "text/csv; charset=utf-8; header=present";

/// What POST /impact answers, in the order of preference when `Accept` ties.
pub const IMPACT: &[&str] = &[JSON, SVG, CSV];
/// What POST /impact/uncertainty and POST /root-locus answer.
pub const PLOTTED: &[&str] = &[JSON, SVG];
/// What a sweep answers: JSON, the plot, or the table of its points' figures.
pub const SWEPT: &[&str] = &[JSON, SVG, CSV];
/// Media type of the streamed batch answer: one JSON object per line.
pub const NDJSON: &str = "application/x-ndjson";
/// What POST /impact/batch answers, in order of preference.
pub const BATCH: &[&str] = &[JSON, NDJSON];

/// One media range of `Accept`: `type/subtype` (either may be `*`) and its quality.
#[derive(Debug, Clone, PartialEq)]
struct MediaRange {
    kind: String,
    subtype: String,
    quality: f32,
}

impl MediaRange {
    /// `type/subtype;param=...;q=0.5`, or `None` if malformed (ignored, as RFC 9110 allows).
    fn parse(text: &str) -> Option<Self> {
        let mut parts = text.split(';');
        let essence = parts.next()?.trim().to_ascii_lowercase();
        let (kind, subtype) = essence.split_once('/')?;
        let token = |s: &str| !s.is_empty() && !s.contains(char::is_whitespace);
        if !token(kind) || !token(subtype) || (kind == "*" && subtype != "*") {
            return None;
        }
        let mut quality = 1.0;
        for parameter in parts {
            let (name, value) = parameter.split_once('=')?;
            if name.trim().eq_ignore_ascii_case("q") {
                quality = value
                    .trim()
                    .parse::<f32>()
                    .ok()
                    .filter(|q| (0.0..=1.0).contains(q))?;
            }
        }
        Some(Self {
            kind: kind.to_owned(),
            subtype: subtype.to_owned(),
            quality,
        })
    }

    /// How specifically this range names `media` (`type/subtype`): 2 exactly, 1 as `type/*`,
    /// 0 as `*/*`; `None` if it does not match.
    fn specificity(&self, media: &str) -> Option<u8> {
        let (kind, subtype) = media.split_once('/')?;
        match (self.kind.as_str(), self.subtype.as_str()) {
            ("*", "*") => Some(0),
            (k, "*") if k == kind => Some(1),
            (k, s) if k == kind && s == subtype => Some(2),
            _ => None,
        }
    }
}

/// The quality `ranges` give `media`: that of the most specific matching range, 0 if none.
fn quality(ranges: &[MediaRange], media: &str) -> f32 {
    ranges
        .iter()
        .filter_map(|range| range.specificity(media).map(|s| (s, range.quality)))
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map_or(0.0, |(_, quality)| quality)
}

/// The media type of `offered` (in order of preference) that `Accept` prefers: the first of
/// the highest quality. Without `Accept` (or with nothing parseable in it) the first offered.
///
/// # Errors
/// 406 `not-acceptable` listing the offered types when `Accept` gives every one quality 0.
pub fn choose(headers: &HeaderMap, offered: &[&'static str]) -> Result<&'static str, Problem> {
    let ranges: Vec<MediaRange> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|text| text.split(','))
        .filter_map(MediaRange::parse)
        .collect();
    if ranges.is_empty() {
        return Ok(offered[0]);
    }
    let mut best: Option<(&'static str, f32)> = None;
    for &media in offered {
        let q = quality(&ranges, media);
        if q > 0.0 && best.is_none_or(|(_, b)| q > b) {
            best = Some((media, q));
        }
    }
    best.map(|(media, _)| media)
        .ok_or_else(|| not_acceptable(offered))
}

/// 406: `Accept` allows none of `offered`.
pub fn not_acceptable(offered: &[&str]) -> Problem {
    Problem::not_acceptable(offered)
}

/// Adds `Vary: Accept` (the answer depends on it), keeping any `Vary` already set.
pub fn vary_on_accept(mut response: Response) -> Response {
    response
        .headers_mut()
        .append(header::VARY, HeaderValue::from_static("accept"));
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pick(accept: &[&str], offered: &[&'static str]) -> Result<&'static str, u16> {
        let mut headers = HeaderMap::new();
        for value in accept {
            headers.append(header::ACCEPT, HeaderValue::from_str(value).unwrap());
        }
        choose(&headers, offered).map_err(|p| p.status)
    }

    #[test]
    fn json_is_the_default() {
        assert_eq!(pick(&[], IMPACT), Ok(JSON));
        assert_eq!(pick(&["*/*"], IMPACT), Ok(JSON));
        assert_eq!(pick(&["application/json"], IMPACT), Ok(JSON));
        assert_eq!(pick(&["application/*"], IMPACT), Ok(JSON));
        assert_eq!(pick(&["nonsense"], IMPACT), Ok(JSON));
        // A browser's navigation Accept.
        let browser = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8";
        assert_eq!(pick(&[browser], IMPACT), Ok(JSON));
    }

    #[test]
    fn the_highest_quality_wins() {
        assert_eq!(pick(&["image/svg+xml"], IMPACT), Ok(SVG));
        assert_eq!(pick(&["image/*"], IMPACT), Ok(SVG));
        assert_eq!(pick(&["text/csv"], IMPACT), Ok(CSV));
        assert_eq!(pick(&["TEXT/CSV; charset=utf-8"], IMPACT), Ok(CSV));
        assert_eq!(pick(&["application/json;q=0.5, text/csv"], IMPACT), Ok(CSV));
        assert_eq!(
            pick(&["application/json;q=0.5", "image/svg+xml;q=0.6"], IMPACT),
            Ok(SVG)
        );
        assert_eq!(pick(&["text/csv, image/svg+xml"], IMPACT), Ok(SVG));
        // The most specific range sets the quality: */* does not revive a refused JSON.
        assert_eq!(pick(&["application/json;q=0, */*"], IMPACT), Ok(SVG));
        assert_eq!(pick(&["text/csv"], PLOTTED), Err(406));
    }

    #[test]
    fn nothing_acceptable_is_406() {
        assert_eq!(pick(&["text/html"], IMPACT), Err(406));
        assert_eq!(pick(&["application/problem+json"], IMPACT), Err(406));
        assert_eq!(pick(&["*/*;q=0"], IMPACT), Err(406));
        assert_eq!(pick(&["image/png, text/plain"], PLOTTED), Err(406));
        let problem = not_acceptable(IMPACT);
        assert!(problem
            .detail
            .contains("application/json, image/svg+xml, text/csv"));
    }
}
