//! Draws which pixels the interior metrics count when a coarse render is compared with the
//! ground truth: the render (GPU), the truth (analytic, 4 x 4 samples a pixel) and, pixel by
//! pixel, the reference's interior against the interior of both images, with a 4x zoom of
//! one stretch of the rim. `docs/interior-masks.png` is its output:
//!
//! ```sh
//! cargo run --release --example interior_masks -- examples/octagon.toml docs/interior-masks.png
//! ```

use plotters::prelude::*;
use plotters::style::FontStyle;
use sheen::compare::{compare, interior_mask};
use sheen::image::Format;
use sheen::{Backend, RenderOptions, Renderer, Scene};

const FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// What a pixel is to the two definitions, and its colour in the picture.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// Interior to both images: counted before and now.
    Both,
    /// The reference's interior, the render covers it near its own rim: counted now only.
    RenderRim,
    /// The reference's interior, the render leaves it empty: counted now only, with the
    /// whole error of background against surface.
    Missed,
    /// The reference covers it, outside its interior: counted by neither.
    ReferenceRim,
    /// Only the render covers it: counted by neither.
    RenderOnly,
    /// Background in both.
    Empty,
}

impl Kind {
    const ALL: [Kind; 6] = [
        Kind::Both,
        Kind::RenderRim,
        Kind::Missed,
        Kind::ReferenceRim,
        Kind::RenderOnly,
        Kind::Empty,
    ];

    fn colour(self) -> RGBColor {
        match self {
            Kind::Both => RGBColor(190, 190, 190),
            Kind::RenderRim => RGBColor(240, 150, 40),
            Kind::Missed => RGBColor(215, 35, 35),
            Kind::ReferenceRim => RGBColor(60, 110, 190),
            Kind::RenderOnly => RGBColor(160, 80, 200),
            Kind::Empty => RGBColor(20, 20, 20),
        }
    }

    fn label(self) -> &'static str {
        match self {
            Kind::Both => "interior to both images: counted before and now",
            Kind::RenderRim => "the reference's interior, at the render's rim: counted now",
            Kind::Missed => "the reference's interior, left empty by the render: counted now",
            Kind::ReferenceRim => "the reference's rim: counted by neither",
            Kind::RenderOnly => "covered by the render only: counted by neither",
            Kind::Empty => "background",
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (scene_path, out) = match args.as_slice() {
        [_, s, o] => (s.clone(), o.clone()),
        _ => return Err("usage: interior_masks SCENE.toml OUT.png".into()),
    };
    let scene = Scene::load(scene_path.as_ref())?;
    let render = Renderer::new(&RenderOptions::default())?
        .render(&scene, Format::Exr)?
        .image;
    let truth = Renderer::new(&RenderOptions {
        backend: Backend::Analytic,
        supersample: 4,
        ..RenderOptions::default()
    })?
    .render(&scene, Format::Exr)?
    .image;
    let (w, h) = (render.width, render.height);
    let (lr, lt) = (render.linear(), truth.linear());
    let (ir, it) = (interior_mask(&lr, w, h), interior_mask(&lt, w, h));
    let kinds: Vec<Kind> = (0..(w * h) as usize)
        .map(|i| {
            let (r, t) = (lr[i * 4 + 3] > 0.0, lt[i * 4 + 3] > 0.0);
            match (it[i], ir[i], r, t) {
                (true, true, _, _) => Kind::Both,
                (true, false, true, _) => Kind::RenderRim,
                (true, false, false, _) => Kind::Missed,
                (false, _, _, true) => Kind::ReferenceRim,
                (false, _, true, false) => Kind::RenderOnly,
                _ => Kind::Empty,
            }
        })
        .collect();
    let c = compare(&render, &truth)?;
    let both = kinds.iter().filter(|k| **k == Kind::Both).count();
    let missed = kinds.iter().filter(|k| **k == Kind::Missed).count();
    // The PSNR over the pixels interior to both, as the metric was once taken.
    let sq: f64 = (0..(w * h) as usize)
        .filter(|&i| kinds[i] == Kind::Both)
        .map(|i| {
            (0..3)
                .map(|c| (f64::from(lr[i * 4 + c]) - f64::from(lt[i * 4 + c])).powi(2))
                .sum::<f64>()
        })
        .sum();
    let both_psnr = 10.0 * (3.0 * both as f64 / sq).log10();

    // Four panels: render, truth, masks, and the masks 4x around the rim's upper right.
    let zoom = 4u32;
    let crop = (w / zoom, h / zoom);
    let origin = (w / 2 + w / 8, h / 8);
    let (gap, title, legend) = (8u32, 28u32, 20u32 * 3 + 16);
    let sheet = (4 * w + 5 * gap, title + h + legend);
    let mut rgb = vec![255u8; (sheet.0 * sheet.1 * 3) as usize];
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font does not parse")?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, sheet).into_drawing_area();
        let style = ("sans-serif", 16).into_font().color(&BLACK);
        let (rgba_r, rgba_t) = (render.rgba8(), truth.rgba8());
        let names = [
            "render (Phong, 8 subdivisions)",
            "ground truth (analytic, 4x4)",
            "which pixels count",
            "the same, 4x (frame on the left)",
        ];
        for (k, name) in names.iter().enumerate() {
            let x0 = gap + k as u32 * (w + gap);
            root.draw(&Text::new(*name, (x0 as i32, 6), style.clone()))?;
            for y in 0..h {
                for x in 0..w {
                    let colour = match k {
                        0 | 1 => {
                            let px = if k == 0 { &rgba_r } else { &rgba_t };
                            let i = ((y * w + x) * 4) as usize;
                            RGBColor(px[i], px[i + 1], px[i + 2])
                        }
                        2 => kinds[(y * w + x) as usize].colour(),
                        _ => {
                            let (sx, sy) = (origin.0 + x / zoom, origin.1 + y / zoom);
                            kinds[(sy * w + sx) as usize].colour()
                        }
                    };
                    root.draw_pixel(((x0 + x) as i32, (title + y) as i32), &colour)?;
                }
            }
        }
        let x0 = (gap + 2 * (w + gap) + origin.0) as i32;
        let y0 = (title + origin.1) as i32;
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + crop.0 as i32, y0 + crop.1 as i32)],
            WHITE.stroke_width(1),
        ))?;
        let small = ("sans-serif", 14).into_font().color(&BLACK);
        for (k, kind) in Kind::ALL.iter().enumerate() {
            let (col, row) = ((k / 3) as i32, (k % 3) as i32);
            let x = gap as i32 + col * (2 * (w + gap)) as i32;
            let y = (title + h + 10) as i32 + row * 20;
            root.draw(&Rectangle::new(
                [(x, y), (x + 14, y + 14)],
                kind.colour().filled(),
            ))?;
            root.draw(&Text::new(kind.label(), (x + 20, y), small.clone()))?;
        }
        root.present()?;
    }
    let img = image::RgbImage::from_raw(sheet.0, sheet.1, rgb).ok_or("sheet size")?;
    img.save(&out)?;
    println!(
        "{out}: the reference's interior {} px ({missed} left empty by the render), PSNR {:.2} dB; interior to both {both} px, PSNR {both_psnr:.2} dB",
        c.interior.pixels,
        c.interior.psnr_db.unwrap_or(f64::INFINITY)
    );
    Ok(())
}
