//! Force histories: one answer of POST /impact, or the curves of a sweep.

use super::scale::{displayed_unit, format_significant, tick_label, Scale};
use super::{
    colour, decimate, displayed, legend_headroom, px, PlotError, CURVE_STROKE, DRAWING,
    MAX_CURVE_POINTS, MAX_PLOT_POINTS,
};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// Most legend entries of a sweep plot; further values are summed up in one entry.
const MAX_LEGEND_ENTRIES: usize = 16;

/// What a force history plot shows (SI units: s and N).
#[derive(Debug, Clone, Copy)]
pub struct ForceHistoryPlot<'a> {
    /// Sample times (s).
    pub time: &'a [f64],
    /// Contact force at those times (N).
    pub force: &'a [f64],
    /// The peak force (N), marked with its value.
    pub peak_force: f64,
    /// When the peak is reached (s).
    pub time_of_peak: f64,
    /// When the contact ends (s), marked by a vertical line; `None` if not within the horizon.
    pub contact_duration: Option<f64>,
}

/// One swept value and its force history, or `None` when that point has no answer.
#[derive(Debug, Clone, Copy)]
pub struct SweepCurve<'a> {
    /// The value of the swept field.
    pub value: f64,
    /// Times (s) and forces (N).
    pub history: Option<(&'a [f64], &'a [f64])>,
}

/// What a sweep plot shows: one force curve per value of `parameter`.
#[derive(Debug, Clone)]
pub struct SweepPlot<'a> {
    /// The swept field (`contact.gamma`).
    pub parameter: &'a str,
    /// Its unit as the contract states it (`m/s`, `kg/m^3`; `1` or empty for none).
    pub parameter_unit: &'a str,
    /// The values in order.
    pub curves: Vec<SweepCurve<'a>>,
}

/// The time and force ranges that hold every curve, with headroom above for labels (and a
/// legend of `legend_entries` lines) and a little room on the right (so that a mark at the
/// last time stays visible).
fn ranges<'a>(
    curves: impl Iterator<Item = (&'a [f64], &'a [f64])>,
    legend_entries: usize,
) -> (Range<f64>, Range<f64>) {
    let (mut t_max, mut f_min, mut f_max) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (time, force) in curves {
        t_max = time.iter().copied().fold(t_max, f64::max);
        for &f in force {
            f_min = f_min.min(f);
            f_max = f_max.max(f);
        }
    }
    if t_max <= 0.0 {
        t_max = 1e-6;
    }
    if f_max <= f_min {
        f_max = f_min + 1.0;
    }
    let headroom = if legend_entries == 0 {
        0.15 * (f_max - f_min)
    } else {
        legend_headroom(f_max - f_min, 0.0, legend_entries, 0.15)
    };
    (0.0..t_max * 1.04, f_min..f_max + headroom)
}

/// The chart frame: title, axes in the chosen units, light grid.
fn frame<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    time: Scale,
    force: Scale,
    (t, f): (Range<f64>, Range<f64>),
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, PlotError>
{
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", px(20)))
        .margin(px(16))
        .x_label_area_size(px(48))
        .y_label_area_size(px(64))
        .build_cartesian_2d(
            time.of(t.start)..time.of(t.end),
            force.of(f.start)..force.of(f.end),
        )?;
    let (t_span, f_span) = (time.of(t.end - t.start), force.of(f.end - f.start));
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick_label(*v, t_span))
        .y_label_formatter(&|v| tick_label(*v, f_span))
        .x_desc(format!("time ({})", time.unit))
        .y_desc(format!("contact force ({})", force.unit))
        .label_style(("sans-serif", px(14)))
        .axis_desc_style(("sans-serif", px(15)))
        .axis_style(BLACK.stroke_width(2))
        .set_all_tick_mark_size(px(5))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    Ok(chart)
}

/// The SVG plot of one force history: the curve, the peak marked with its value and time, the
/// end of the contact marked by a vertical line with its time. Time in ns/µs/ms/s and force in
/// N/kN/MN, whichever puts the largest value between 1 and 1000.
///
/// # Errors
/// Only if plotters fails to write to its string (a bug).
pub fn force_history_svg(plot: &ForceHistoryPlot<'_>) -> Result<String, PlotError> {
    let (t_range, f_range) = ranges(std::iter::once((plot.time, plot.force)), 0);
    // The contact end stays inside the frame when the history stops before it.
    let t_range = 0.0..t_range.end.max(1.04 * plot.contact_duration.unwrap_or(0.0));
    let time = Scale::time(t_range.end);
    let force = Scale::force(f_range.end.abs().max(f_range.start.abs()));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, DRAWING).into_drawing_area();
        let mut chart = frame(
            &root,
            "Contact force history",
            time,
            force,
            (t_range.clone(), f_range.clone()),
        )?;
        let points = decimate(plot.time, plot.force, MAX_CURVE_POINTS);
        chart.draw_series(LineSeries::new(
            points.iter().map(|&(t, f)| (time.of(t), force.of(f))),
            colour(0).stroke_width(CURVE_STROKE),
        ))?;
        let grey = RGBColor(90, 90, 90);
        if let Some(end) = plot.contact_duration {
            // A bar one displayed pixel wide, not a path: the curves stay the only thick
            // polylines. `width` is in drawing units; the bar spans two of them.
            let (width, _) = chart.plotting_area().dim_in_pixel();
            let half = (t_range.end - t_range.start) / f64::from(width.max(1));
            chart.draw_series(std::iter::once(Rectangle::new(
                [
                    (time.of(end - half), force.of(f_range.start)),
                    (time.of(end + half), force.of(f_range.end)),
                ],
                grey.filled(),
            )))?;
            let style = ("sans-serif", px(14))
                .into_font()
                .color(&grey)
                .pos(Pos::new(HPos::Right, VPos::Top));
            chart.draw_series(std::iter::once(
                EmptyElement::at((time.of(end), force.of(f_range.end)))
                    + Text::new(
                        format!("contact ends at {}", time.label(end, 5)),
                        (px(-6), px(4)),
                        style,
                    ),
            ))?;
        }
        let red = RGBColor(200, 0, 0);
        let peak_label = format!(
            "peak {} at {}",
            force.label(plot.peak_force, 5),
            time.label(plot.time_of_peak, 5)
        );
        // Left of the mark when the peak is late, so that the label stays inside the frame.
        let late = plot.time_of_peak > 0.6 * t_range.end;
        let (anchor, dx) = if late {
            (HPos::Right, px(-4))
        } else {
            (HPos::Left, px(4))
        };
        let style = ("sans-serif", px(15))
            .into_font()
            .color(&red)
            .pos(Pos::new(anchor, VPos::Bottom));
        chart.draw_series(std::iter::once(
            EmptyElement::at((time.of(plot.time_of_peak), force.of(plot.peak_force)))
                + Circle::new((0, 0), px(5), red.filled())
                + Text::new(peak_label, (dx, px(-8)), style),
        ))?;
        root.present()?;
    }
    Ok(displayed(svg))
}

/// The SVG plot of a sweep (the paper's Fig. 7 style): one force history per swept value, the
/// legend naming the field and each value with its unit; values without an answer are listed
/// in the legend as such. At most `MAX_LEGEND_ENTRIES` legend entries (the rest summed up).
///
/// # Errors
/// Only if plotters fails to write to its string (a bug).
pub fn sweep_svg(plot: &SweepPlot<'_>) -> Result<String, PlotError> {
    let solved = || plot.curves.iter().filter_map(|c| c.history);
    let legend_entries = plot.curves.len().min(MAX_LEGEND_ENTRIES + 1);
    let (t_range, f_range) = ranges(solved(), legend_entries);
    let time = Scale::time(t_range.end);
    let force = Scale::force(f_range.end.abs().max(f_range.start.abs()));
    let unit = displayed_unit(plot.parameter_unit);
    let name = plot.parameter;
    let legend_text = |value: f64| {
        let value = format_significant(value, 6);
        if unit.is_empty() {
            format!("{name} = {value}")
        } else {
            format!("{name} = {value} {unit}")
        }
    };
    let count = solved().count().max(1);
    let per_curve = (MAX_PLOT_POINTS / count).clamp(50, MAX_CURVE_POINTS);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, DRAWING).into_drawing_area();
        let title = format!("Contact force for {} values of {name}", plot.curves.len());
        let mut chart = frame(&root, &title, time, force, (t_range, f_range))?;
        let mut entries = 0;
        for (i, curve) in plot.curves.iter().enumerate() {
            let labelled = entries + 1 < MAX_LEGEND_ENTRIES || i + 1 == plot.curves.len();
            let colour = colour(i);
            match curve.history {
                Some((t, f)) => {
                    let points = decimate(t, f, per_curve);
                    let series = chart.draw_series(LineSeries::new(
                        points.iter().map(|&(t, f)| (time.of(t), force.of(f))),
                        colour.stroke_width(CURVE_STROKE),
                    ))?;
                    if labelled {
                        series
                            .label(legend_text(curve.value))
                            .legend(move |(x, y)| {
                                Rectangle::new(
                                    [(x, y - px(2)), (x + px(18), y + px(2))],
                                    colour.filled(),
                                )
                            });
                    }
                }
                None if labelled => {
                    chart
                        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                        .label(format!("{}: no answer", legend_text(curve.value)))
                        .legend(move |(x, y)| {
                            Rectangle::new(
                                [(x, y - px(5)), (x + px(18), y + px(5))],
                                colour.stroke_width(2),
                            )
                        });
                }
                None => {}
            }
            if labelled {
                entries += 1;
            } else if entries + 1 == MAX_LEGEND_ENTRIES {
                // This value and all after it but the last, which closes the legend.
                let rest = plot.curves.len() - 1 - i;
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label(format!("... {rest} more values"))
                    .legend(|(x, y)| Rectangle::new([(x, y), (x + 1, y + 1)], WHITE.filled()));
                entries += 1;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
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
