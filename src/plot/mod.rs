//! Pictures and tables of the service's answers, without HTTP: SVG plots of a force history
//! ([`force_history_svg`]), of a sweep ([`sweep_svg`], the paper's Fig. 7 style) and of a root
//! locus ([`locus_svg`], Figs. 5-6 style), histograms of uncertainty samples
//! ([`histograms_svg`]), and the CSV of a force history ([`force_history_csv`]).
//!
//! The plots are drawn with plotters' SVG backend, which writes text as SVG `<text>` (the
//! viewer's sans-serif font; no font files are read). Every data curve is one `<polyline>` of
//! stroke width [`CURVE_STROKE`] (axes and ticks are thinner polylines); markers and legend
//! swatches are circles and rectangles, so a reader can count the curves. The drawing is made
//! at [`OVERSAMPLE`] times the displayed size (plotters rounds to whole units) and shown at
//! [`SIZE`] through the `viewBox`.

mod csv;
mod histogram;
mod history;
mod locus;
mod scale;

pub use csv::{force_history_csv, CSV_HEADER};
pub use histogram::{histograms_svg, Histogram, IndexBars};
pub use history::{force_history_svg, sweep_svg, ForceHistoryPlot, SweepCurve, SweepPlot};
pub use locus::{locus_svg, LocusBranchPoint, LocusPlot};
pub use scale::{displayed_unit, format_significant, tick_label, Scale};

/// Displayed width and height of every plot (CSS pixels).
pub const SIZE: (u32, u32) = (800, 500);

/// Drawing units per displayed pixel: curves are placed to half a pixel.
pub const OVERSAMPLE: u32 = 2;

/// Stroke width of every data curve, in drawing units (2.5 displayed pixels).
pub const CURVE_STROKE: u32 = 5;

/// The drawing size: [`SIZE`] times [`OVERSAMPLE`].
const DRAWING: (u32, u32) = (SIZE.0 * OVERSAMPLE, SIZE.1 * OVERSAMPLE);

/// `n` displayed pixels in drawing units.
const fn px(n: i32) -> i32 {
    n * OVERSAMPLE as i32
}

/// Shows the drawing at [`SIZE`]: plotters writes the drawing size as width and height.
fn displayed(svg: String) -> String {
    let drawn = format!("width=\"{}\" height=\"{}\"", DRAWING.0, DRAWING.1);
    let shown = format!("width=\"{}\" height=\"{}\"", SIZE.0, SIZE.1);
    svg.replacen(&drawn, &shown, 1)
}

/// Most points drawn for one curve: longer histories are reduced to the minimum and maximum
/// of equal runs of samples, which keeps the peak and the shape at screen resolution.
pub const MAX_CURVE_POINTS: usize = 2000;

/// Most points drawn over all curves of one plot (a sweep of many long histories).
pub const MAX_PLOT_POINTS: usize = 200_000;

/// A plot that could not be drawn (a bug: the SVG backend writes to a string).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(pub String);

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(error: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        Self(error.to_string())
    }
}

/// The room to leave above data spanning `span` (with `below` added underneath) so that a
/// legend of `entries` lines in the upper corner stays clear of it; at least `least` times the
/// span. A legend line is about 3.5 % of the plotting area's height, its frame 6 %.
fn legend_headroom(span: f64, below: f64, entries: usize, least: f64) -> f64 {
    let share = (0.06 + 0.035 * entries as f64).min(0.7);
    ((span + below) * share / (1.0 - share)).max(least * span)
}

/// The colours of successive curves (colour-blind-safe, after Okabe and Ito).
const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(0, 114, 178),
    plotters::style::RGBColor(213, 94, 0),
    plotters::style::RGBColor(0, 158, 115),
    plotters::style::RGBColor(204, 121, 167),
    plotters::style::RGBColor(230, 159, 0),
    plotters::style::RGBColor(86, 180, 233),
    plotters::style::RGBColor(120, 120, 120),
    plotters::style::RGBColor(0, 0, 0),
];

/// The colour of curve `i`.
fn colour(i: usize) -> plotters::style::RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// At most about `max` of the points `(x[i], y[i])`: all of them when there are few; else the
/// first and last point and, for each run of samples, its lowest and highest point in order.
fn decimate(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= max.max(4) {
        return x.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let buckets = (max / 2).max(2);
    let run = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push((x[0], y[0]));
    for start in (1..n - 1).step_by(run) {
        let end = (start + run).min(n - 1);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((x[a], y[a]));
        if b != a {
            out.push((x[b], y[b]));
        }
    }
    out.push((x[n - 1], y[n - 1]));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_ends_and_the_peak() {
        let x: Vec<f64> = (0..100_001).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|&t| (t / 9000.0).sin()).collect();
        let peak = y.iter().copied().fold(f64::MIN, f64::max);
        let points = decimate(&x, &y, 1000);
        assert!(points.len() <= 1004, "{}", points.len());
        assert_eq!(points[0], (0.0, y[0]));
        assert_eq!(*points.last().unwrap(), (100_000.0, y[100_000]));
        assert!(points.iter().any(|&(_, v)| v == peak));
        assert!(points.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn short_curves_are_drawn_whole() {
        let points = decimate(&[0.0, 1.0, 2.0], &[0.0, 5.0, 0.0], 1000);
        assert_eq!(points, vec![(0.0, 0.0), (1.0, 5.0), (2.0, 0.0)]);
    }
}
