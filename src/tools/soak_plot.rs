//! The soak runs as a picture: for each pattern run, resident memory against renders
//! (top), the device's live Vulkan objects (middle), and the kept scenes and pipelines
//! (bottom), block by block, so that a long run's flatness, or its growth, is seen at a
//! glance (`sheen soak --plot`).

use crate::image::{Format, Image};
use crate::scene::Encoding;
use crate::soak::SoakReport;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The picture's size in pixels.
pub const SIZE: (u32, u32) = (900, 900);

/// One colour per pattern run, in order.
const COLOURS: [RGBColor; 5] = [
    RGBColor(67, 147, 195),
    RGBColor(214, 96, 77),
    RGBColor(77, 172, 38),
    RGBColor(153, 112, 171),
    RGBColor(224, 130, 20),
];

/// Writes the plot of `reports` to `path`: SVG for `.svg`, PNG otherwise.
pub fn write(reports: &[SoakReport], path: &Path) -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, super::study::plot::FONT)
        .map_err(|_| failed(path, "the embedded font does not parse"))?;
    let bytes = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            draw(&root, reports).map_err(|e| failed(path, e))?;
        }
        svg.into_bytes()
    } else {
        let (w, h) = SIZE;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            draw(&root, reports).map_err(|e| failed(path, e))?;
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

/// One panel's lines: per report, its label and points.
type Lines = Vec<(String, Vec<(f64, f64)>, bool)>;

fn draw<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    reports: &[SoakReport],
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((3, 1));
    let x_max = reports
        .iter()
        .filter_map(|r| r.blocks.last())
        .map(|b| b.renders as f64)
        .fold(1.0, f64::max);
    let label = |r: &SoakReport| format!("{} ({} threads)", r.pattern.name(), r.threads);
    let series = |f: &dyn Fn(&crate::soak::SoakBlock) -> Option<f64>| -> Vec<Vec<(f64, f64)>> {
        reports
            .iter()
            .map(|r| {
                r.blocks
                    .iter()
                    .filter_map(|b| Some((b.renders as f64, f(b)?)))
                    .collect()
            })
            .collect()
    };
    let resident: Lines = series(&|b| Some(b.stats.resident_kib? as f64 / 1024.0))
        .into_iter()
        .zip(reports)
        .map(|(p, r)| (label(r), p, false))
        .collect();
    let live: Lines = series(&|b| {
        let l = b.stats.live?;
        Some(
            (l.buffers
                + l.images
                + l.image_views
                + l.pipelines
                + l.descriptor_pools
                + l.command_pools
                + l.fences
                + l.query_pools
                + l.samplers) as f64,
        )
    })
    .into_iter()
    .zip(reports)
    .map(|(p, r)| (label(r), p, false))
    .collect();
    let mut kept: Lines = Vec::new();
    for (r, (scenes, pipelines)) in reports.iter().zip(
        series(&|b| Some(b.stats.kept_scenes as f64))
            .into_iter()
            .zip(series(&|b| Some(b.stats.kept_pipelines? as f64))),
    ) {
        kept.push((format!("{}: scenes", r.pattern.name()), scenes, false));
        kept.push((format!("{}: pipelines", r.pattern.name()), pipelines, true));
    }
    let device = reports.first().map_or(String::new(), |r| r.device.clone());
    let renders = reports
        .iter()
        .filter_map(|r| r.blocks.last())
        .map(|b| b.renders)
        .max()
        .unwrap_or(0);
    panel(
        &panels[0],
        &format!("sheen soak: up to {renders} renders a pattern, {device}"),
        "resident MiB",
        x_max,
        &resident,
        1,
    )?;
    panel(&panels[1], "", "live Vulkan objects", x_max, &live, 1)?;
    panel(
        &panels[2],
        "",
        "kept scenes, kept pipelines (dashed)",
        x_max,
        &kept,
        2,
    )?;
    root.present()
}

/// One panel: `lines` against renders, every `per_colour` lines in one colour.
fn panel<B: DrawingBackend>(
    area: &DrawingArea<B, Shift>,
    caption: &str,
    y_desc: &str,
    x_max: f64,
    lines: &Lines,
    per_colour: usize,
) -> std::result::Result<(), DrawingAreaErrorKind<B::ErrorType>> {
    let y_max = lines
        .iter()
        .flat_map(|l| l.1.iter().map(|p| p.1))
        .fold(1.0, f64::max)
        * 1.15;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(60);
    if !caption.is_empty() {
        builder.caption(caption, ("sans-serif", 18));
    }
    let mut chart = builder.build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .y_desc(y_desc)
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| renders_label(*v))
        .draw()?;
    for (k, (name, points, dashed)) in lines.iter().enumerate() {
        let colour = COLOURS[(k / per_colour) % COLOURS.len()];
        let style = colour.stroke_width(2);
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(points.clone(), 6, 4, style))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], style));
        } else {
            chart
                .draw_series(LineSeries::new(points.clone(), style))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], style));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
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
