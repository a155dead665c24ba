//! Histograms of the samples of POST /impact/uncertainty: peak force and HIC15 side by side,
//! and with Sobol' indices a bar chart of them.

use super::scale::{format_significant, tick_label, Scale};
use super::{colour, displayed, px, PlotError, DRAWING};
use plotters::prelude::*;

/// One histogram: the values of one output over the samples.
#[derive(Debug, Clone, Copy)]
pub struct Histogram<'a> {
    /// What the values are (`peak force`).
    pub name: &'a str,
    /// The values (N for a force, else dimensionless).
    pub values: &'a [f64],
    /// Whether the values are forces (the axis in N, kN or MN by magnitude) rather than
    /// dimensionless numbers.
    pub force: bool,
}

/// The Sobol' indices of one output, a pair of bars a field: first-order and total.
#[derive(Debug, Clone, Copy)]
pub struct IndexBars<'a> {
    /// What the indices are of (`HIC15`).
    pub output: &'a str,
    /// The varied fields' paths.
    pub fields: &'a [String],
    /// Each field's first-order index (1), if known.
    pub first_order: &'a [Option<f64>],
    /// Each field's total index (1), if known.
    pub total: &'a [Option<f64>],
}

/// The number of bins for `n` values: Rice's rule, 2 n^(1/3), from 5 to 60.
pub fn bins_for(n: usize) -> usize {
    ((2.0 * (n as f64).cbrt()).ceil() as usize).clamp(5, 60)
}

/// The bin counts of `values` over `bins` equal bins from `lo` to `hi` (the largest value in
/// the last bin).
pub fn counts(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<usize> {
    let mut counts = vec![0; bins];
    let width = (hi - lo) / bins as f64;
    for &v in values.iter().filter(|v| v.is_finite()) {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    counts
}

/// The SVG of the histograms of `plots`, side by side, under the title `title`; each bar is
/// one rectangle, its height the number of samples in the bin.
///
/// # Errors
/// Only if plotters fails to write to its string (a bug).
pub fn histograms_svg(
    title: &str,
    plots: &[Histogram<'_>],
    indices: Option<&IndexBars<'_>>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, DRAWING).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", px(20)))?;
        let panels = root.split_evenly((1, (plots.len() + usize::from(indices.is_some())).max(1)));
        for (i, (plot, area)) in plots.iter().zip(&panels).enumerate() {
            let finite: Vec<f64> = plot
                .values
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect();
            let (mut lo, mut hi) = finite
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            if finite.is_empty() {
                (lo, hi) = (0.0, 1.0);
            } else if hi <= lo {
                let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
                (lo, hi) = (lo - pad, hi + pad);
            }
            let scale = if plot.force {
                Scale::force(lo.abs().max(hi.abs()))
            } else {
                Scale {
                    factor: 1.0,
                    unit: "",
                }
            };
            let bins = bins_for(finite.len());
            let counts = counts(&finite, lo, hi, bins);
            let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
            let (x0, x1) = (scale.of(lo), scale.of(hi));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} ({} samples)", plot.name, finite.len()),
                    ("sans-serif", px(16)),
                )
                .margin(px(12))
                .x_label_area_size(px(44))
                .y_label_area_size(px(56))
                .build_cartesian_2d(x0..x1, 0.0..top)?;
            let span = x1 - x0;
            let x_desc = if scale.unit.is_empty() {
                plot.name.to_owned()
            } else {
                format!("{} ({})", plot.name, scale.unit)
            };
            chart
                .configure_mesh()
                .x_labels(6)
                .x_label_formatter(&|v| tick_label(*v, span))
                .y_label_formatter(&|v| format_significant(v.round(), 6))
                .x_desc(x_desc)
                .y_desc("samples")
                .label_style(("sans-serif", px(13)))
                .axis_desc_style(("sans-serif", px(14)))
                .axis_style(BLACK.stroke_width(2))
                .light_line_style(RGBColor(238, 238, 238))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()?;
            let width = (x1 - x0) / bins as f64;
            let fill = colour(i);
            chart.draw_series(counts.iter().enumerate().filter(|(_, &c)| c > 0).map(
                |(k, &c)| {
                    let left = x0 + k as f64 * width;
                    Rectangle::new([(left, 0.0), (left + width, c as f64)], fill.filled())
                },
            ))?;
        }
        if let (Some(bars), Some(area)) = (indices, panels.get(plots.len())) {
            index_bars(bars, area)?;
        }
        root.present()?;
    }
    Ok(displayed(svg))
}

/// Draws `bars` on `area`: for field k, its first-order index on [k + 0.1, k + 0.5] and its
/// total index on [k + 0.5, k + 0.9], from 0 (an index below 0 is drawn at 0).
fn index_bars<DB: DrawingBackend>(
    bars: &IndexBars<'_>,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let n = bars.fields.len().max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("Sobol' indices of {}", bars.output),
            ("sans-serif", px(16)),
        )
        .margin(px(12))
        .x_label_area_size(px(44))
        .y_label_area_size(px(56))
        .build_cartesian_2d(0.0..n, 0.0..1.05)?;
    let label = |v: &f64| {
        let k = v.floor() as usize;
        let centred = (v - v.floor() - 0.5).abs() < 1e-9;
        match bars.fields.get(k) {
            Some(field) if centred => field.clone(),
            _ => String::new(),
        }
    };
    chart
        .configure_mesh()
        .x_labels(2 * bars.fields.len() + 1)
        .x_label_formatter(&label)
        .y_desc("first-order (left), total (right)")
        .label_style(("sans-serif", px(13)))
        .axis_desc_style(("sans-serif", px(14)))
        .axis_style(BLACK.stroke_width(2))
        .disable_x_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    for (column, (values, from)) in [(bars.first_order, 0.1), (bars.total, 0.5)]
        .into_iter()
        .enumerate()
    {
        let fill = colour(column);
        chart.draw_series(values.iter().enumerate().filter_map(|(k, value)| {
            let height = (*value)?.clamp(0.0, 1.05);
            let left = k as f64 + from;
            Some(Rectangle::new(
                [(left, 0.0), (left + 0.4, height)],
                fill.filled(),
            ))
        }))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_falls_in_one_bin() {
        let values: Vec<f64> = (0..1000).map(|k| f64::from(k) / 999.0).collect();
        assert_eq!(
            (bins_for(8), bins_for(125), bins_for(1_000_000)),
            (5, 10, 60)
        );
        let c = counts(&values, 0.0, 1.0, 20);
        assert_eq!(c.iter().sum::<usize>(), 1000);
        assert!(c.iter().all(|&k| k == 50), "{c:?}");
    }
}
