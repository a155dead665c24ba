//! The root locus: poles in the complex plane as a parameter varies (the paper's Figs. 5-6).

use super::scale::{format_significant, tick_label};
use super::{colour, displayed, legend_headroom, px, PlotError, CURVE_STROKE, DRAWING};
use plotters::prelude::*;
use std::ops::Range;

/// Most branches named in the legend (the others are drawn all the same).
const MAX_NAMED_BRANCHES: usize = 10;

/// One point of a branch: the parameter's value and the pole there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocusBranchPoint {
    /// The swept parameter.
    pub value: f64,
    /// Real part of the pole.
    pub re: f64,
    /// Imaginary part of the pole.
    pub im: f64,
}

/// What a root-locus plot shows.
#[derive(Debug, Clone, Copy)]
pub struct LocusPlot<'a> {
    /// The swept parameter (`tau_eps`, `zeta`).
    pub parameter: &'a str,
    /// Its unit (`s`; empty when dimensionless).
    pub parameter_unit: &'a str,
    /// The unit of the poles (`1/s`, or `1` for p* = p / Omega_inf).
    pub pole_unit: &'a str,
    /// The continuous branches, each in the order of the parameter.
    pub branches: &'a [Vec<LocusBranchPoint>],
    /// Intervals of the parameter where no pole oscillates.
    pub aperiodic: &'a [(f64, f64)],
}

/// A power of 1000 to divide the coordinates by, so that the largest is below 1000.
fn power_of_thousand(largest: f64) -> i32 {
    if largest <= 0.0 || !largest.is_finite() {
        return 0;
    }
    let exponent = largest.log10().floor() as i32;
    (exponent.div_euclid(3) * 3).max(0)
}

/// `lo..hi` with a margin, and above it room for a legend of `entries` lines.
fn padded(lo: f64, hi: f64, entries: usize) -> Range<f64> {
    let span = hi - lo;
    if span <= 0.0 {
        let pad = lo.abs().max(1.0) * 0.5;
        return lo - pad..hi + pad;
    }
    let pad = 0.08 * span;
    lo - pad..hi + legend_headroom(span, pad, entries, 0.08)
}

/// The SVG plot of a root locus: Re and Im of the poles (in the pole unit, scaled by a power
/// of 1000 named on the axes), one line per branch, each branch's start marked by a ring and
/// its end by a square, and the poles at the sampled values that lie in an aperiodic interval
/// marked by red dots; every interval is named in the legend.
///
/// # Errors
/// Only if plotters fails to write to its string (a bug).
pub fn locus_svg(plot: &LocusPlot<'_>) -> Result<String, PlotError> {
    let points = || plot.branches.iter().flatten();
    let fold = |f: fn(&LocusBranchPoint) -> f64| {
        points()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (mut re_lo, mut re_hi) = fold(|p| p.re);
    let (mut im_lo, mut im_hi) = fold(|p| p.im);
    if !re_lo.is_finite() {
        (re_lo, re_hi, im_lo, im_hi) = (-1.0, 0.0, -1.0, 1.0);
    }
    let largest = [re_lo, re_hi, im_lo, im_hi]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let power = if plot.pole_unit == "1" {
        0
    } else {
        power_of_thousand(largest)
    };
    let scale = 10f64.powi(power);
    let axis = |part: &str| match (plot.pole_unit, power) {
        ("1", _) => format!("{part} p* (p / Omega_inf)"),
        (unit, 0) => format!("{part} p ({unit})"),
        (unit, power) => format!("{part} p (10^{power} {unit})"),
    };
    let legend_entries = plot.branches.len().min(MAX_NAMED_BRANCHES) + plot.aperiodic.len();
    let (re_range, im_range) = (
        padded(re_lo / scale, re_hi / scale, 0),
        padded(im_lo / scale, im_hi / scale, legend_entries),
    );
    let (re_span, im_span) = (re_range.end - re_range.start, im_range.end - im_range.start);
    let with_unit = |value: f64| {
        let value = format_significant(value, 4);
        if plot.parameter_unit.is_empty() {
            value
        } else {
            format!("{value} {}", plot.parameter_unit)
        }
    };
    let name = plot.parameter;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, DRAWING).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Root locus: the poles as {name} varies"),
                ("sans-serif", px(20)),
            )
            .margin(px(16))
            .x_label_area_size(px(48))
            .y_label_area_size(px(72))
            .build_cartesian_2d(re_range, im_range)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v| tick_label(*v, re_span))
            .y_label_formatter(&|v| tick_label(*v, im_span))
            .x_desc(axis("Re"))
            .y_desc(axis("Im"))
            .label_style(("sans-serif", px(14)))
            .axis_desc_style(("sans-serif", px(15)))
            .axis_style(BLACK.stroke_width(2))
            .set_all_tick_mark_size(px(5))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()?;
        let at = |p: &LocusBranchPoint| (p.re / scale, p.im / scale);
        for (i, branch) in plot.branches.iter().enumerate() {
            let colour = colour(i);
            let series = chart.draw_series(LineSeries::new(
                branch.iter().map(at),
                colour.stroke_width(CURVE_STROKE),
            ))?;
            if let (Some(first), Some(last), true) =
                (branch.first(), branch.last(), i < MAX_NAMED_BRANCHES)
            {
                series
                    .label(format!(
                        "branch {}: {name} {} to {}",
                        i + 1,
                        with_unit(first.value),
                        with_unit(last.value)
                    ))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - px(2)), (x + px(18), y + px(2))], colour.filled())
                    });
            }
            if let Some(first) = branch.first() {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(at(first))
                        + Circle::new((0, 0), px(5), colour.stroke_width(px(2) as u32)),
                ))?;
            }
            if let Some(last) = branch.last().filter(|_| branch.len() > 1) {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(at(last))
                        + Rectangle::new([(px(-4), px(-4)), (px(4), px(4))], colour.filled()),
                ))?;
            }
        }
        let aperiodic = RGBColor(220, 0, 0);
        for &(from, to) in plot.aperiodic {
            let inside: Vec<(f64, f64)> = points()
                .filter(|p| (from..=to).contains(&p.value))
                .map(at)
                .collect();
            let note = if inside.is_empty() {
                " (between samples)"
            } else {
                ""
            };
            chart
                .draw_series(
                    inside
                        .into_iter()
                        .map(|p| Circle::new(p, px(4), aperiodic.filled())),
                )?
                .label(format!(
                    "aperiodic: {name} from {} to {}{note}",
                    with_unit(from),
                    with_unit(to)
                ))
                .legend(move |(x, y)| Circle::new((x + px(9), y), px(4), aperiodic.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(190, 190, 190))
            .margin(px(10))
            .legend_area_size(px(26))
            .label_font(("sans-serif", px(13)))
            .draw()?;
        root.present()?;
    }
    Ok(displayed(svg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_are_scaled_by_powers_of_a_thousand() {
        assert_eq!(power_of_thousand(1_335_465.8), 6);
        assert_eq!(power_of_thousand(204_458.0), 3);
        assert_eq!(power_of_thousand(0.9), 0);
        assert_eq!(power_of_thousand(0.0), 0);
    }
}
