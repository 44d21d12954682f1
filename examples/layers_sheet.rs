//! Renders one scene with every output layer on the GPU and lays the layers side by side in
//! one PNG: colour, depth through a colour map with its scale bar, normals as `0.5 n + 0.5`,
//! and object ids in a palette. `docs/layers.png` is its output:
//!
//! ```sh
//! cargo run --release --example layers_sheet -- examples/layers.toml docs/layers.png
//! ```

use plotters::prelude::*;
use plotters::style::FontStyle;
use sheen::image::Format;
use sheen::layers::{Layer, LayerImage};
use sheen::{RenderOptions, Renderer, Scene};

/// A panel's colour at pixel `(x, y)`.
type Panel<'a> = Box<dyn Fn(u32, u32) -> [u8; 3] + 'a>;

const FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// Viridis at five stops, interpolated linearly between them.
fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    std::array::from_fn(|c| (STOPS[i][c] + f * (STOPS[i + 1][c] - STOPS[i][c])).round() as u8)
}

/// A distinct colour per id; 0 (the background) is dark grey.
fn palette(id: u32) -> [u8; 3] {
    const COLOURS: [[u8; 3]; 6] = [
        [230, 97, 1],
        [94, 60, 153],
        [26, 150, 65],
        [253, 184, 99],
        [178, 171, 210],
        [202, 0, 32],
    ];
    if id == 0 {
        [40, 40, 40]
    } else {
        COLOURS[(id as usize - 1) % COLOURS.len()]
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (scene_path, out) = match args.as_slice() {
        [_, s, o] => (s.clone(), o.clone()),
        _ => return Err("usage: layers_sheet SCENE.toml OUT.png".into()),
    };
    let scene = Scene::load(scene_path.as_ref())?;
    let renderer = Renderer::new(&RenderOptions {
        layers: Some(vec![Layer::Depth, Layer::Normal, Layer::ObjectId]),
        ..RenderOptions::default()
    })?;
    let r = renderer.render(&scene, Format::Png)?;
    let (w, h) = (r.image.width, r.image.height);
    let get = |l| r.layers.get(l).ok_or("a layer is missing");
    let (depth, normal, ids) = (
        get(Layer::Depth)?,
        get(Layer::Normal)?,
        get(Layer::ObjectId)?,
    );
    let finite: Vec<f64> = depth
        .f32s()
        .unwrap_or_default()
        .iter()
        .filter(|d| d.is_finite())
        .map(|&d| f64::from(d))
        .collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let color = r.image.rgba8();
    let panels: [(&str, Panel); 4] = [
        (
            "color",
            Box::new(|x, y| {
                let i = ((y * w + x) * 4) as usize;
                [color[i], color[i + 1], color[i + 2]]
            }),
        ),
        (
            "depth (view-space z)",
            Box::new(|x, y| {
                let d = depth.at(x, y)[0];
                if d.is_finite() {
                    viridis((d - lo) / (hi - lo).max(1e-12))
                } else {
                    [255, 255, 255]
                }
            }),
        ),
        (
            "normal (world, 0.5 n + 0.5)",
            Box::new(|x, y| normal_rgb(normal, x, y)),
        ),
        (
            "object_id",
            Box::new(|x, y| palette(ids.at(x, y)[0] as u32)),
        ),
    ];
    let (title, bar, gap) = (28u32, 56u32, 8u32);
    let sheet = (4 * w + 5 * gap, h + title + bar);
    let mut rgb = vec![255u8; (sheet.0 * sheet.1 * 3) as usize];
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font does not parse")?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, sheet).into_drawing_area();
        let style = ("sans-serif", 18).into_font().color(&BLACK);
        for (k, (name, px)) in panels.iter().enumerate() {
            let x0 = gap + k as u32 * (w + gap);
            root.draw(&Text::new(*name, (x0 as i32, 6), style.clone()))?;
            for y in 0..h {
                for x in 0..w {
                    let [r, g, b] = px(x, y);
                    root.draw_pixel(((x0 + x) as i32, (title + y) as i32), &RGBColor(r, g, b))?;
                }
            }
        }
        // The depth panel's scale bar, with its ends and middle labelled.
        let x0 = gap + w + gap;
        let top = (title + h + 8) as i32;
        for x in 0..w {
            let [r, g, b] = viridis(f64::from(x) / f64::from(w - 1));
            root.draw(&Rectangle::new(
                [((x0 + x) as i32, top), ((x0 + x) as i32 + 1, top + 14)],
                RGBColor(r, g, b).filled(),
            ))?;
        }
        let small = ("sans-serif", 14).into_font().color(&BLACK);
        for (f, anchor) in [(0.0, 0), (0.5, w as i32 / 2 - 20), (1.0, w as i32 - 44)] {
            let label = format!("{:.2}", lo + f * (hi - lo));
            root.draw(&Text::new(
                label,
                (x0 as i32 + anchor, top + 18),
                small.clone(),
            ))?;
        }
        root.draw(&Text::new(
            "scene units; white: background (+inf)",
            (x0 as i32, top + 34),
            small,
        ))?;
        root.present()?;
    }
    let img = image::RgbImage::from_raw(sheet.0, sheet.1, rgb).ok_or("sheet size")?;
    img.save(&out)?;
    println!("{out}: depth {lo:.3} .. {hi:.3}");
    Ok(())
}

fn normal_rgb(n: &LayerImage, x: u32, y: u32) -> [u8; 3] {
    let v = n.at(x, y);
    if v.iter().all(|&c| c == 0.0) {
        return [40, 40, 40];
    }
    std::array::from_fn(|c| ((0.5 * v[c] + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8)
}
