//! `GET /`: the page to explore the model in a browser, one self-contained HTML document.
//!
//! `assets/page.html`, `page.css` and `page.js` are embedded at build time and the style sheet
//! and the script are inlined into the HTML once, at first use: the page loads nothing from
//! anywhere (its Content-Security-Policy says so), and the files stay editable and openable on
//! their own.

use crate::contract::Problem;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use std::sync::LazyLock;

const HTML: &str = include_str!("../../assets/page.html");
const CSS: &str = include_str!("../../assets/page.css");
const JS: &str = include_str!("../../assets/page.js");

/// Inline style and script only, requests to this origin only, no framing.
const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'unsafe-inline'; \
style-src 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; \
form-action 'none'; frame-ancestors 'none'";

/// The page with its style sheet and script inlined.
pub static PAGE: LazyLock<String> = LazyLock::new(|| {
    HTML.replacen(
        r#"<link rel="stylesheet" href="page.css">"#,
        &format!("<style>\n{CSS}</style>"),
        1,
    )
    .replacen(
        r#"<script src="page.js"></script>"#,
        &format!("<script>\n{JS}</script>"),
        1,
    )
});

/// The page: a form for every parameter of POST /impact, with a switch between the shells and
/// the rigid model (each prefilled with its own example, computed on load), the force history plot, the summary and severity figures,
/// sweep and root-locus tabs, JSON and CSV downloads. Self-contained (no external resources).
#[utoipa::path(
    get,
    path = "/",
    tag = "page",
    operation_id = "page",
    responses(
        (status = 200, description = "The HTML page (style and script inline).",
            body = String, content_type = "text/html"),
        (status = 405, description = "Only GET (and HEAD) are allowed.", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn page() -> Response {
    (
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/html; charset=utf-8"),
            ),
            (
                header::CONTENT_SECURITY_POLICY,
                HeaderValue::from_static(CONTENT_SECURITY_POLICY),
            ),
            (
                header::X_CONTENT_TYPE_OPTIONS,
                HeaderValue::from_static("nosniff"),
            ),
        ],
        PAGE.as_str(),
    )
        .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_is_self_contained() {
        assert!(PAGE.contains("<style>") && PAGE.contains("<script>"));
        assert!(!PAGE.contains(r#"href="page.css""#) && !PAGE.contains(r#"src="page.js""#));
        // Nothing is loaded from elsewhere.
        assert!(
            !PAGE.contains("http://") && !PAGE.contains("https://"),
            "external URL"
        );
    }
}
