//! Every operation, listed once: its handler, whose `#[utoipa::path]` gives the method, the
//! path and the OpenAPI entry (collected by utoipa-axum's `routes!`), and the guard in front of
//! it. The router ([`super::router::app`]) and the OpenAPI document
//! ([`super::openapi::document`]) are both made from [`operations()`], so a route cannot be
//! served undocumented or documented unserved.

use super::state::AppState;
use super::{
    batch, fit, impact, locus, operations, page, roots, severity, study, sweep, uncertainty,
};
use utoipa_axum::router::UtoipaMethodRouter;
use utoipa_axum::routes;

/// What stands in front of an operation's handler.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Guard {
    /// Load shedding and the request timeout, and `Cache-Status` on every answer (the
    /// representations of `POST /impact`).
    Cached,
    /// Load shedding and the request timeout (one count shared with the cached operations).
    Counted,
    /// Nothing: the GET operations answer at once, whatever the load.
    Open,
}

/// Every operation with its guard, in the order of the OpenAPI document.
pub fn operations() -> Vec<(Guard, UtoipaMethodRouter<AppState>)> {
    use Guard::{Cached, Counted, Open};
    vec![
        (Cached, routes!(impact::impact)),
        (Cached, routes!(impact::impact_svg)),
        (Cached, routes!(impact::impact_csv)),
        (Counted, routes!(batch::batch)),
        (Counted, routes!(batch::batch_ndjson)),
        (Counted, routes!(study::study)),
        (Counted, routes!(sweep::sweep)),
        (Counted, routes!(sweep::sweep_svg)),
        (Counted, routes!(sweep::sweep_csv)),
        (Counted, routes!(uncertainty::uncertainty)),
        (Counted, routes!(uncertainty::uncertainty_svg)),
        (Counted, routes!(uncertainty::uncertainty_csv)),
        (Counted, routes!(roots::roots)),
        (Counted, routes!(fit::fit)),
        (Counted, routes!(locus::root_locus)),
        (Counted, routes!(locus::root_locus_svg)),
        (Counted, routes!(severity::severity)),
        (Open, routes!(operations::health)),
        (Open, routes!(operations::metrics)),
        (Open, routes!(operations::openapi)),
        (Open, routes!(page::page)),
    ]
}

/// The paths of the operations behind `guard`.
pub fn paths_of(guard: Guard) -> Vec<String> {
    operations()
        .into_iter()
        .filter(|(g, _)| *g == guard)
        .flat_map(|(_, (_, paths, _))| paths.paths.into_keys())
        .collect()
}
