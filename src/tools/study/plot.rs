//! The work-precision diagram: error against GPU time, log-log, one series per technique,
//! the Pareto front marked, drawn with plotters to PNG (bitmap) and SVG.
//!
//! Text in the PNG is rasterised by ab_glyph from DejaVu Sans, embedded from
//! `assets/fonts/DejaVuSans.ttf` (Bitstream Vera licence, which allows redistribution; see
//! `assets/fonts/LICENSE-DejaVu.txt`), so no system font, fontconfig or FreeType is needed.

use super::table::Row;
use crate::image::Image;
use crate::scene::{Encoding, Shading};
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const FONT: &[u8] = include_bytes!(concat!(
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

fn draw<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    rows: &[Row],
    labels: &Labels,
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    root.fill(&WHITE)?;
    let pos = |v: f64| v.max(1e-9);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in rows {
        x0 = x0.min(pos(r.cost_ms()));
        x1 = x1.max(pos(r.cost_ms()));
        y0 = y0.min(pos(r.rmse()));
        y1 = y1.max(pos(r.rmse()));
    }
    if rows.is_empty() {
        (x0, x1, y0, y1) = (0.1, 1.0, 1e-3, 1e-1);
    }
    let mut chart = ChartBuilder::on(root)
        .caption(labels.title, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0 / 1.3..x1 * 1.3).log_scale(),
            (y0 / 1.5..y1 * 1.5).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc(labels.x)
        .y_desc("RMSE vs analytic ground truth (linear intensity, all pixels)")
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|v| match *v {
            v if v >= 10.0 => format!("{v:.0}"),
            v if v >= 1.0 => format!("{v:.1}"),
            v => format!("{v:.2}"),
        })
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for s in Shading::ALL {
        let c = colour(s);
        let mine: Vec<&Row> = rows.iter().filter(|r| r.config.shading == s).collect();
        if mine.is_empty() {
            continue;
        }
        let xy = |r: &Row| (pos(r.cost_ms()), pos(r.rmse()));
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
    let mut front: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.pareto)
        .map(|r| (pos(r.cost_ms()), pos(r.rmse())))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(2)))?
        .label("Pareto front (circled)")
        .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLACK.stroke_width(2)));
    chart.draw_series(
        front
            .iter()
            .map(|&p| Circle::new(p, 7, BLACK.stroke_width(1))),
    )?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message: format!("drawing the diagram failed: {e}"),
    }
}

/// The diagram as PNG bytes (for `png_path`'s errors) and as SVG text.
pub fn render(rows: &[Row], labels: &Labels, png_path: &Path) -> Result<(Vec<u8>, String)> {
    // Registering again replaces the same font; ab_glyph parses it lazily.
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| plot_error(png_path, "the embedded font does not parse"))?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, rows, labels).map_err(|e| plot_error(png_path, e))?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, rows, labels).map_err(|e| plot_error(png_path, e))?;
    }
    let px: Vec<f32> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255].map(|c| f32::from(c) / 255.0))
        .collect();
    let png =
        Image::from_f32(w, h, px, Encoding::Linear).encode(crate::image::Format::Png, png_path)?;
    Ok((png, svg))
}
