//! The work-precision diagram: error against GPU time, log-log (PSNR, already logarithmic,
//! on a linear axis), one series per technique, each point with a horizontal bar for its
//! cost interval, the Pareto front marked, drawn with plotters to PNG (bitmap) and SVG.
//!
//! Text in the PNG is rasterised by ab_glyph from DejaVu Sans, embedded from
//! `assets/fonts/DejaVuSans.ttf` (Bitstream Vera licence, which allows redistribution; see
//! `assets/fonts/LICENSE-DejaVu.txt`), so no system font, fontconfig or FreeType is needed.

use super::table::{median_front, metric_value, Row};
use crate::image::Image;
use crate::scene::{Encoding, Metric, Shading};
use crate::{Error, Result};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(crate) const FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));
/// The diagram's size in pixels.
pub const SIZE: (u32, u32) = (900, 600);

fn colour(s: Shading) -> RGBColor {
    match s {
        Shading::Flat => RGBColor(214, 96, 77),
        Shading::Gouraud => RGBColor(67, 147, 195),
        Shading::Phong => RGBColor(77, 172, 38),
    }
}

/// What the axes say.
pub struct Labels<'a> {
    /// The caption.
    pub title: &'a str,
    /// The x axis (cost).
    pub x: &'a str,
}

/// The y axis's description.
fn y_label(m: Metric) -> &'static str {
    match m {
        Metric::Rmse => "RMSE vs analytic ground truth (linear intensity, all pixels)",
        Metric::InteriorRmse => "RMSE vs analytic ground truth (its interior pixels)",
        Metric::Psnr => "PSNR vs analytic ground truth (dB, all pixels)",
        Metric::InteriorPsnr => "PSNR vs analytic ground truth (dB, its interior pixels)",
        Metric::MaxAbs => "largest error vs analytic ground truth (any channel)",
        Metric::Flip => "mean FLIP vs analytic ground truth (all pixels)",
        Metric::InteriorFlip => "mean FLIP vs analytic ground truth (its interior pixels)",
    }
}

/// A log axis's label: the decades (1e-3, 1e-2, ...) only, so the ticks between them stay
/// unlabelled instead of crowding the axis with "2e-3 3e-3 ...".
pub fn decade_label(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-6 {
        format!("1e{}", e.round() as i32)
    } else {
        String::new()
    }
}

/// Finite PSNRs for the axis: identical images (infinite PSNR) are drawn at the top.
fn finite_or(v: f64, cap: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        cap
    }
}

fn draw<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    rows: &[Row],
    metric: Metric,
    labels: &Labels,
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    root.fill(&WHITE)?;
    let pos = |v: f64| v.max(1e-9);
    let log_y = !metric.higher_is_better();
    let finite_max = rows
        .iter()
        .map(|r| metric_value(metric, &r.error))
        .filter(|v| v.is_finite())
        .fold(f64::MIN, f64::max);
    let psnr_cap = if finite_max > f64::MIN {
        finite_max + 10.0
    } else {
        100.0
    };
    let y_of = |r: &Row| {
        let v = metric_value(metric, &r.error);
        if log_y {
            pos(v)
        } else {
            finite_or(v, psnr_cap)
        }
    };
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in rows {
        let c = r.cost();
        x0 = x0.min(pos(c.lo.min(c.median)));
        x1 = x1.max(pos(c.hi.max(c.median)));
        y0 = y0.min(y_of(r));
        y1 = y1.max(y_of(r));
    }
    if rows.is_empty() {
        (x0, x1, y0, y1) = (0.1, 1.0, 1e-3, 1e-1);
    }
    let builder = |root| {
        let mut b = ChartBuilder::on(root);
        b.caption(labels.title, ("sans-serif", 18))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80);
        b
    };
    let x_range = (x0 / 1.3..x1 * 1.3).log_scale();
    let xy = |r: &Row| (pos(r.cost().median), y_of(r));
    let bar = |r: &Row| (pos(r.cost().lo), pos(r.cost().hi));
    if log_y {
        let mut chart =
            builder(root).build_cartesian_2d(x_range, (y0 / 1.5..y1 * 1.5).log_scale())?;
        mesh(&mut chart, metric, labels, &|v: &f64| decade_label(*v))?;
        series(&mut chart, rows, metric, &xy, &bar)?;
    } else {
        let pad = ((y1 - y0) * 0.08).max(0.5);
        let mut chart = builder(root).build_cartesian_2d(x_range, y0 - pad..y1 + pad)?;
        mesh(&mut chart, metric, labels, &|v: &f64| format!("{v:.0}"))?;
        series(&mut chart, rows, metric, &xy, &bar)?;
    }
    root.present()?;
    Ok(())
}

type Chart<'a, B, Y> = ChartContext<'a, B, Cartesian2d<LogCoord<f64>, Y>>;

fn mesh<'a, B: DrawingBackend + 'a, Y: Ranged<ValueType = f64> + ValueFormatter<f64>>(
    chart: &mut Chart<'a, B, Y>,
    metric: Metric,
    labels: &Labels,
    y_format: &dyn Fn(&f64) -> String,
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    chart
        .configure_mesh()
        .x_desc(labels.x)
        .y_desc(y_label(metric))
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|v| match *v {
            v if v >= 10.0 => format!("{v:.0}"),
            v if v >= 1.0 => format!("{v:.1}"),
            v => format!("{v:.2}"),
        })
        .y_label_formatter(y_format)
        .draw()
}

fn series<'a, B: DrawingBackend + 'a, Y: Ranged<ValueType = f64> + ValueFormatter<f64>>(
    chart: &mut Chart<'a, B, Y>,
    rows: &[Row],
    metric: Metric,
    xy: &dyn Fn(&Row) -> (f64, f64),
    bar: &dyn Fn(&Row) -> (f64, f64),
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    for s in Shading::ALL {
        let c = colour(s);
        let mine: Vec<&Row> = rows.iter().filter(|r| r.config.shading == s).collect();
        if mine.is_empty() {
            continue;
        }
        // The cost interval of each point, as a thin horizontal bar.
        chart.draw_series(mine.iter().map(|r| {
            let (lo, hi) = bar(r);
            let y = xy(r).1;
            PathElement::new(vec![(lo, y), (hi, y)], c.mix(0.6).stroke_width(1))
        }))?;
        chart
            .draw_series(
                mine.iter()
                    .filter(|r| r.config.msaa == 1)
                    .map(|r| Circle::new(xy(r), 4, c.filled())),
            )?
            .label(s.name())
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
        chart.draw_series(
            mine.iter()
                .filter(|r| r.config.msaa > 1)
                .map(|r| TriangleMarker::new(xy(r), 5, c.filled())),
        )?;
    }
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("MSAA 1")
        .legend(move |(x, y)| Circle::new((x, y), 4, grey.filled()));
    chart
        .draw_series(std::iter::empty::<TriangleMarker<(f64, f64), i32>>())?
        .label("MSAA > 1")
        .legend(move |(x, y)| TriangleMarker::new((x, y), 5, grey.filled()));
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
        .label("cost interval (95% of the median)")
        .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], grey.stroke_width(1)));
    // The line joins the front of the medians; the circles mark every point that no other
    // beats beyond its cost interval (the front the table and summary use), which may hold
    // points the line passes by: their costs are not told apart from a better point's.
    let mut line: Vec<(f64, f64)> = rows
        .iter()
        .zip(median_front(rows, metric))
        .filter(|(_, f)| *f)
        .map(|(r, _)| xy(r))
        .collect();
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))?
        .label("front of the medians")
        .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(
            rows.iter()
                .filter(|r| r.pareto)
                .map(|r| Circle::new(xy(r), 7, BLACK.stroke_width(1))),
        )?
        .label("not dominated beyond the interval")
        .legend(|(x, y)| Circle::new((x, y), 6, BLACK.stroke_width(1)));
    // Where the worst, dearest points are not: top right for errors, bottom right for PSNR.
    let corner = if metric.higher_is_better() {
        SeriesLabelPosition::LowerRight
    } else {
        SeriesLabelPosition::UpperRight
    };
    chart
        .configure_series_labels()
        .position(corner)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message: format!("drawing the diagram failed: {e}"),
    }
}

/// The diagram of `metric` as PNG bytes (for `png_path`'s errors) and as SVG text; the
/// front drawn is the rows' `pareto` marks.
pub fn render(
    rows: &[Row],
    metric: Metric,
    labels: &Labels,
    png_path: &Path,
) -> Result<(Vec<u8>, String)> {
    // Registering again replaces the same font; ab_glyph parses it lazily.
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| plot_error(png_path, "the embedded font does not parse"))?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, rows, metric, labels).map_err(|e| plot_error(png_path, e))?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, rows, metric, labels).map_err(|e| plot_error(png_path, e))?;
    }
    let px: Vec<f32> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255].map(|c| f32::from(c) / 255.0))
        .collect();
    let png =
        Image::from_f32(w, h, px, Encoding::Linear).encode(crate::image::Format::Png, png_path)?;
    Ok((png, svg))
}

#[cfg(test)]
mod tests {
    use super::decade_label;

    #[test]
    fn only_decades_are_labelled() {
        assert_eq!(decade_label(1e-3), "1e-3");
        assert_eq!(decade_label(0.01), "1e-2");
        assert_eq!(decade_label(1.0), "1e0");
        assert_eq!(decade_label(2e-3), "");
        assert_eq!(decade_label(5e-2), "");
    }
}
