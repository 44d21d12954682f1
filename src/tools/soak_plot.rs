//! The soak run as a picture: resident memory and the allocator's device memory against
//! renders (top), and the median time of a render (bottom), block by block, so that a
//! long run's flatness, or its growth, is seen at a glance (`sheen soak --plot`).

use crate::image::{Format, Image};
use crate::scene::Encoding;
use crate::soak::SoakReport;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The picture's size in pixels.
const SIZE: (u32, u32) = (900, 640);

/// Writes the plot of `report` to `path`: SVG for `.svg`, PNG otherwise.
pub fn write(report: &SoakReport, path: &Path) -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, super::study::plot::FONT)
        .map_err(|_| failed(path, "the embedded font does not parse"))?;
    let bytes = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            draw(&root, report).map_err(|e| failed(path, e))?;
        }
        svg.into_bytes()
    } else {
        let (w, h) = SIZE;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            draw(&root, report).map_err(|e| failed(path, e))?;
        }
        let px: Vec<f32> = rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255].map(|c| f32::from(c) / 255.0))
            .collect();
        Image::from_f32(w, h, px, Encoding::Linear).encode(Format::Png, path)?
    };
    crate::image::write_atomic(path, &bytes)
}

fn failed(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message: format!("drawing the soak plot failed: {e}"),
    }
}

fn draw<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    r: &SoakReport,
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(SIZE.1 * 3 / 5);
    let mib = |k: u64| k as f64 / 1024.0;
    let renders: Vec<f64> = r.blocks.iter().map(|b| b.renders as f64).collect();
    let x_max = renders.last().copied().unwrap_or(1.0).max(1.0);
    let resident: Vec<(f64, f64)> = r
        .blocks
        .iter()
        .filter_map(|b| Some((b.renders as f64, mib(b.resident_kib?))))
        .collect();
    let device: Vec<(f64, f64)> = r
        .blocks
        .iter()
        .filter_map(|b| Some((b.renders as f64, mib(b.live?.device_memory_bytes >> 10))))
        .collect();
    let y_max = resident
        .iter()
        .chain(&device)
        .map(|p| p.1)
        .fold(1.0, f64::max)
        * 1.15;
    let blue = RGBColor(67, 147, 195);
    let red = RGBColor(214, 96, 77);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!(
                "sheen soak: {} renders from {} threads, {}",
                r.blocks.last().map_or(0, |b| b.renders),
                r.threads,
                r.device
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .y_desc("MiB")
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| renders_label(*v))
        .draw()?;
    chart
        .draw_series(LineSeries::new(resident, blue.stroke_width(2)))?
        .label("resident memory (process)")
        .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], blue.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(device, red.stroke_width(2)))?
        .label("device memory the allocator holds")
        .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], red.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;

    let times: Vec<(f64, f64)> = r
        .blocks
        .iter()
        .map(|b| (b.renders as f64, b.median_ms))
        .collect();
    let t_max = times.iter().map(|p| p.1).fold(0.1, f64::max) * 1.2;
    let mut chart = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, 0.0..t_max)?;
    chart
        .configure_mesh()
        .x_desc("renders")
        .y_desc("ms a render (median of the block)")
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| renders_label(*v))
        .draw()?;
    let green = RGBColor(77, 172, 38);
    chart.draw_series(LineSeries::new(times, green.stroke_width(2)))?;
    root.present()
}

/// 1000 as "1k", 1000000 as "1M".
fn renders_label(v: f64) -> String {
    match v {
        v if v >= 1e6 => format!("{}M", trim(v / 1e6)),
        v if v >= 1e3 => format!("{}k", trim(v / 1e3)),
        v => format!("{v:.0}"),
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.1}");
    s.strip_suffix(".0").unwrap_or(&s).to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn renders_are_labelled_in_thousands_and_millions() {
        assert_eq!(super::renders_label(0.0), "0");
        assert_eq!(super::renders_label(2500.0), "2.5k");
        assert_eq!(super::renders_label(1e6), "1M");
    }
}
