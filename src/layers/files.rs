//! Layer files: every layer in one EXR, or each layer in a PNG of its own.
//!
//! - **EXR** holds colour and every layer in one scanline-ordered file (row 0 at the top, as
//!   in memory), with the channel names of [`Layer::exr_channels`]: `R G B A`, `Z`,
//!   `distance`, `N.X N.Y N.Z`, `P.X P.Y P.Z` as 32-bit floats and `object_id`,
//!   `material_id` as 32-bit unsigned integers, so ids and values come back exactly.
//! - **PNG** holds one layer a file, as datasets store them: `depth` and `distance` as 16-bit
//!   grey counts of `1 / depth_scale` scene units (the BOP benchmark's millimetres at the
//!   default 1000 and a scene in metres), 0 where nothing was drawn or the value does not
//!   fit; ids as 16-bit grey; normals as 8-bit RGB `round(255 * (0.5 n + 0.5))`, black where
//!   nothing was drawn (no unit normal encodes to black). `position` has signed values no
//!   PNG holds and is refused.
//!
//! [`write_outputs`] encodes every file of a render before it writes any, so that a bad
//! value or path fails before a file is touched.

#![forbid(unsafe_code)]

use super::{Layer, LayerData, LayerImage, Layers};
use crate::image::{write_atomic, Format, Image};
use crate::{Error, Result};
use exr::prelude::traits::*;
use std::path::{Path, PathBuf};

/// PNG counts per scene unit of `depth` and `distance` when nothing says otherwise:
/// millimetres for a scene in metres.
pub const DEFAULT_DEPTH_SCALE: f64 = 1000.0;

/// The largest value a 16-bit PNG sample holds.
const PNG16_MAX: f64 = 65535.0;

/// Where a render's layers go and how layer PNGs are scaled.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerFiles {
    /// Files named for single layers (`--layer-out LAYER=PATH`, `.png` or `.exr`); every
    /// other layer goes into the colour EXR, or beside the colour PNG as `STEM.LAYER.png`.
    pub paths: Vec<(Layer, PathBuf)>,
    /// PNG counts per scene unit of `depth` and `distance` (`--depth-scale`).
    pub depth_scale: f64,
    /// What `depth` and `distance` hold where nothing was drawn
    /// ([`super::LayerSpec::background_depth`]): written as 0 to PNG, as `+inf` is.
    pub background_depth: f32,
}

impl Default for LayerFiles {
    fn default() -> Self {
        LayerFiles {
            paths: Vec::new(),
            depth_scale: DEFAULT_DEPTH_SCALE,
            background_depth: f32::INFINITY,
        }
    }
}

impl LayerFiles {
    /// The layers to render and where they go, from `--layers LIST` (`layers`),
    /// `--layer-out LAYER=PATH` (`layer_out`) and `--depth-scale`: the `layers` override of
    /// the render options (`None`: the scene's own `output.layers`) and the files. A layer
    /// given a file of its own is added to the ones asked for; every value is checked here,
    /// before anything renders.
    pub fn resolve(
        scene: &crate::scene::Scene,
        layers: Option<&str>,
        layer_out: &[String],
        depth_scale: f64,
    ) -> Result<(Option<Vec<Layer>>, LayerFiles)> {
        let asked = layers.map(Layer::parse_list).transpose()?;
        let paths = layer_out
            .iter()
            .map(|s| LayerFiles::parse_path(s))
            .collect::<Result<Vec<_>>>()?;
        let override_ = if paths.is_empty() {
            asked
        } else {
            let mut all = asked.unwrap_or_else(|| scene.output.layers.clone());
            all.extend(paths.iter().map(|(l, _)| *l).filter(|l| *l != Layer::Color));
            Some(all)
        };
        let files = LayerFiles {
            paths,
            depth_scale,
            background_depth: super::LayerSpec::of(scene, override_.as_deref()).background_depth,
        };
        Ok((override_, files))
    }

    /// Parses one `--layer-out LAYER=PATH`; the error names the value.
    pub fn parse_path(s: &str) -> Result<(Layer, PathBuf)> {
        let (name, path) = s.split_once('=').ok_or_else(|| {
            Error::Usage(format!(
                "--layer-out {s:?}: expected LAYER=PATH, e.g. depth=d.png"
            ))
        })?;
        let layer = Layer::parse(name.trim()).ok_or_else(|| {
            Error::Usage(format!(
                "--layer-out {s:?}: unknown layer {:?} (expected {})",
                name.trim(),
                Layer::ALL.map(Layer::name).join(", ")
            ))
        })?;
        if path.is_empty() {
            return Err(Error::Usage(format!(
                "--layer-out {s:?}: the path is empty"
            )));
        }
        Ok((layer, PathBuf::from(path)))
    }
}

/// One file of a render's output: its path and what it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedFile {
    /// Where it goes.
    pub path: PathBuf,
    /// Its format, from the extension.
    pub format: Format,
    /// Whether it holds colour (the `-o` file).
    pub color: bool,
    /// The layers it holds, in the order rendered.
    pub layers: Vec<Layer>,
}

/// The files a render with `layers` (besides colour) writes for the colour output `out`:
/// the colour file first, then one per layer not in it. Checks everything a write could
/// refuse before anything renders: the extensions, `position` to PNG, two layers for one
/// file, a missing folder, the depth scale.
pub fn plan(out: &Path, layers: &[Layer], files: &LayerFiles) -> Result<Vec<PlannedFile>> {
    let format = Format::of(out)?;
    if !(files.depth_scale.is_finite() && files.depth_scale > 0.0) {
        return Err(Error::Usage(format!(
            "--depth-scale {}: expected a positive number of PNG counts per scene unit",
            files.depth_scale
        )));
    }
    let mut planned = vec![PlannedFile {
        path: out.to_path_buf(),
        format,
        color: true,
        layers: Vec::new(),
    }];
    for (i, (layer, path)) in files.paths.iter().enumerate() {
        if *layer == Layer::Color {
            return Err(Error::Usage(format!(
                "--layer-out color={}: colour goes to -o",
                path.display()
            )));
        }
        if files.paths[..i].iter().any(|(l, _)| l == layer) {
            return Err(Error::Usage(format!(
                "--layer-out {}: named twice",
                layer.name()
            )));
        }
        if !layers.contains(layer) {
            return Err(Error::Usage(format!(
                "--layer-out {}={}: the {} layer is not rendered",
                layer.name(),
                path.display(),
                layer.name()
            )));
        }
    }
    for &layer in layers.iter().filter(|&&l| l != Layer::Color) {
        let named = files.paths.iter().find(|(l, _)| *l == layer);
        match (named, format) {
            (Some((_, path)), _) => planned.push(PlannedFile {
                path: path.clone(),
                format: Format::of(path)?,
                color: false,
                layers: vec![layer],
            }),
            (None, Format::Exr) => planned[0].layers.push(layer),
            (None, Format::Png) => planned.push(PlannedFile {
                path: beside(out, layer),
                format: Format::Png,
                color: false,
                layers: vec![layer],
            }),
        }
    }
    for (i, f) in planned.iter().enumerate() {
        if f.format == Format::Png && f.layers.contains(&Layer::Position) {
            return Err(Error::Usage(format!(
                "{}: the position layer needs EXR (a PNG holds no signed values); \
                 write -o FILE.exr or --layer-out position=FILE.exr",
                f.path.display()
            )));
        }
        if planned[..i].iter().any(|g| g.path == f.path) {
            return Err(Error::Usage(format!(
                "{}: two outputs name this file",
                f.path.display()
            )));
        }
        let dir = match f.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            let what = if dir.exists() {
                "is not a folder"
            } else {
                "does not exist"
            };
            return Err(Error::Usage(format!(
                "{}: the folder {} {what}",
                f.path.display(),
                dir.display()
            )));
        }
    }
    Ok(planned)
}

/// `out.png` with `layer` becomes `out.LAYER.png` in the same folder.
pub fn beside(out: &Path, layer: Layer) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "sheen".to_string(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}.{}.png", layer.name()))
}

/// Writes `color` to `out` and every layer of `layers` as [`plan`] places them, and returns
/// the paths written, colour first. Every file is encoded before any is written, each is
/// written atomically, and should a later write fail the files this call created are
/// removed again.
pub fn write_outputs(
    color: &Image,
    layers: &Layers,
    out: &Path,
    files: &LayerFiles,
) -> Result<Vec<PathBuf>> {
    let names: Vec<Layer> = layers.images.iter().map(|i| i.layer).collect();
    let planned = plan(out, &names, files)?;
    let mut encoded = Vec::with_capacity(planned.len());
    for f in &planned {
        let imgs: Vec<&LayerImage> = f.layers.iter().filter_map(|&l| layers.get(l)).collect();
        let named = |e: Error| match e {
            Error::Usage(message) => Error::Image {
                path: f.path.clone(),
                message,
            },
            e => e,
        };
        let bytes = match (f.format, f.color) {
            (Format::Exr, true) => exr_bytes(Some(color), &imgs).map_err(named)?,
            (Format::Exr, false) => exr_bytes(None, &imgs).map_err(named)?,
            (Format::Png, true) => color.encode(Format::Png, &f.path)?,
            (Format::Png, false) => {
                let img = imgs
                    .first()
                    .expect("invariant: a layer PNG is planned for a rendered layer");
                png_bytes(img, files.depth_scale, files.background_depth).map_err(named)?
            }
        };
        encoded.push((f.path.as_path(), bytes));
    }
    let mut created: Vec<&Path> = Vec::new();
    for (path, bytes) in &encoded {
        let existed = path.exists();
        if let Err(e) = write_atomic(path, bytes) {
            for p in created {
                let _ = std::fs::remove_file(p);
            }
            return Err(e);
        }
        if !existed {
            created.push(path);
        }
    }
    Ok(planned.into_iter().map(|f| f.path).collect())
}

/// An EXR of `color` and every layer of `layers`.
pub fn encode_exr(color: &Image, layers: &Layers) -> Result<Vec<u8>> {
    let imgs: Vec<&LayerImage> = layers.images.iter().collect();
    exr_bytes(Some(color), &imgs)
}

/// An EXR of one layer's channels alone.
pub fn encode_layer_exr(layer: &LayerImage) -> Result<Vec<u8>> {
    exr_bytes(None, &[layer])
}

fn exr_bytes(color: Option<&Image>, layers: &[&LayerImage]) -> Result<Vec<u8>> {
    use exr::image::{AnyChannel, AnyChannels, Encoding, FlatSamples};
    let (width, height) = match (color, layers.first()) {
        (Some(c), _) => (c.width, c.height),
        (None, Some(l)) => (l.width, l.height),
        (None, None) => return Err(Error::Usage("an EXR needs colour or a layer".into())),
    };
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    if let Some(c) = color {
        let rgba = c.linear();
        for (k, name) in Layer::Color.exr_channels().iter().enumerate() {
            let v = rgba.iter().skip(k).step_by(4).copied().collect();
            channels.push(AnyChannel::new(*name, FlatSamples::F32(v)));
        }
    }
    for img in layers {
        if (img.width, img.height) != (width, height) {
            return Err(Error::Usage(format!(
                "the {} layer is {}x{}, the image {width}x{height}",
                img.layer.name(),
                img.width,
                img.height
            )));
        }
        let n = img.channels();
        for (k, name) in img.layer.exr_channels().iter().take(n).enumerate() {
            let samples = match &img.data {
                LayerData::F32(v) => {
                    FlatSamples::F32(v.iter().skip(k).step_by(n).copied().collect())
                }
                LayerData::U32(v) => {
                    FlatSamples::U32(v.iter().skip(k).step_by(n).copied().collect())
                }
            };
            channels.push(AnyChannel::new(*name, samples));
        }
    }
    // Lossless, as ids and reference values must come back exactly; run-length encoding
    // is nearly as fast as none, and the image crate's own EXR writer uses it too.
    let layer = exr::image::Layer::new(
        (width as usize, height as usize),
        exr::meta::header::LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    exr::image::Image::from_layer(layer)
        .write()
        .to_buffered(&mut out)
        .map_err(|e| Error::Usage(format!("EXR encoding failed: {e}")))?;
    Ok(out.into_inner())
}

/// A PNG of one layer (see the module docs for each layer's encoding), `depth_scale` PNG
/// counts per scene unit for `depth` and `distance`. An id above 65535 and the `position`
/// layer are errors naming them.
pub fn encode_png(layer: &LayerImage, depth_scale: f64) -> Result<Vec<u8>> {
    png_bytes(layer, depth_scale, f32::INFINITY)
}

fn png_bytes(layer: &LayerImage, depth_scale: f64, background: f32) -> Result<Vec<u8>> {
    let (w, h) = (layer.width, layer.height);
    match (layer.layer, &layer.data) {
        (Layer::Depth | Layer::Distance, LayerData::F32(v)) => {
            let counts = v
                .iter()
                .map(|&d| depth_count(d, depth_scale, background))
                .collect();
            let buf = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, counts)
                .expect("invariant: a layer holds width * height values");
            png_encode(|e| buf.write_with_encoder(e))
        }
        (Layer::ObjectId | Layer::MaterialId, LayerData::U32(v)) => {
            let ids = v
                .iter()
                .map(|&id| {
                    u16::try_from(id).map_err(|_| {
                        Error::Usage(format!(
                            "the {} layer holds id {id}, more than a 16-bit PNG holds (65535); write it to .exr",
                            layer.layer.name()
                        ))
                    })
                })
                .collect::<Result<Vec<u16>>>()?;
            let buf = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, ids)
                .expect("invariant: a layer holds width * height values");
            png_encode(|e| buf.write_with_encoder(e))
        }
        (Layer::Normal, LayerData::F32(v)) => {
            let rgb = v.chunks_exact(3).flat_map(normal_rgb8).collect();
            let buf = image::RgbImage::from_raw(w, h, rgb)
                .expect("invariant: a layer holds width * height values");
            png_encode(|e| buf.write_with_encoder(e))
        }
        (Layer::Shadow, LayerData::F32(v)) => {
            // 16 bits per light, 65535 lit: grey for one light, grey and alpha for two,
            // RGB for three, RGBA for four.
            let counts: Vec<u16> = v
                .iter()
                .map(|&f| (f64::from(f).clamp(0.0, 1.0) * PNG16_MAX).round() as u16)
                .collect();
            let bad = "invariant: a layer holds width * height values";
            match layer.channels() {
                1 => png_encode(|e| {
                    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(w, h, counts)
                        .expect(bad)
                        .write_with_encoder(e)
                }),
                2 => png_encode(|e| {
                    image::ImageBuffer::<image::LumaA<u16>, _>::from_raw(w, h, counts)
                        .expect(bad)
                        .write_with_encoder(e)
                }),
                3 => png_encode(|e| {
                    image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(w, h, counts)
                        .expect(bad)
                        .write_with_encoder(e)
                }),
                _ => png_encode(|e| {
                    image::ImageBuffer::<image::Rgba<u16>, _>::from_raw(w, h, counts)
                        .expect(bad)
                        .write_with_encoder(e)
                }),
            }
        }
        (Layer::Position, _) => Err(Error::Usage(
            "the position layer needs EXR (a PNG holds no signed values)".into(),
        )),
        (l, _) => Err(Error::Usage(format!(
            "the {} layer has no PNG layer encoding",
            l.name()
        ))),
    }
}

/// The 16-bit count of a depth: 0 (invalid) for the background, a non-finite or
/// non-positive value, and one too far for 16 bits — never a clamped, wrong distance.
fn depth_count(d: f32, scale: f64, background: f32) -> u16 {
    if !d.is_finite() || d <= 0.0 || d == background {
        return 0;
    }
    let c = (f64::from(d) * scale).round();
    if c <= PNG16_MAX {
        c as u16
    } else {
        0
    }
}

/// `round(255 * (0.5 n + 0.5))` per channel; the background's zero normal (or a
/// non-finite one) is black.
fn normal_rgb8(n: &[f32]) -> [u8; 3] {
    if n.iter().all(|&c| c == 0.0) || n.iter().any(|c| !c.is_finite()) {
        return [0; 3];
    }
    let q = |c: f32| (255.0 * (0.5 * c.clamp(-1.0, 1.0) + 0.5)).round() as u8;
    [q(n[0]), q(n[1]), q(n[2])]
}

fn png_encode(
    write: impl FnOnce(image::codecs::png::PngEncoder<&mut Vec<u8>>) -> image::ImageResult<()>,
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    // The same fast settings as colour PNGs (see `Image::encode`).
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    write(encoder).map_err(|e| Error::Usage(format!("PNG encoding failed: {e}")))?;
    Ok(out)
}

/// Reads `layer` back from a file written here: from an EXR by its channel names (any EXR
/// with them: float channels of any precision, ids as UINT or as whole floats), or from a
/// layer PNG, `depth_scale` counts per scene unit, 0 read as the background (`+inf`).
/// Errors name the file and the channel or encoding at fault.
pub fn load_layer(path: &Path, layer: Layer, depth_scale: f64) -> Result<LayerImage> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    match Format::of(path)? {
        Format::Exr => decode_exr(&bytes, layer),
        Format::Png => decode_png(&bytes, layer, depth_scale),
    }
    .map_err(|e| match e {
        Error::Usage(message) => Error::Image {
            path: path.to_path_buf(),
            message,
        },
        e => e,
    })
}

/// `layer` from the bytes of an EXR file.
pub fn decode_exr(bytes: &[u8], layer: Layer) -> Result<LayerImage> {
    let image = exr::image::read::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| Error::Usage(format!("not a readable EXR: {e}")))?;
    let l = &image.layer_data;
    let (w, h) = (l.size.width(), l.size.height());
    let list = &l.channel_data.list;
    // The shadow layer has as many channels as its scene has lights with shadows: those of
    // its names the file holds, in order.
    let names: Vec<&str> = match layer {
        Layer::Shadow => {
            let held: Vec<&str> = layer
                .exr_channels()
                .iter()
                .copied()
                .take_while(|n| list.iter().any(|c| c.name == **n))
                .collect();
            if held.is_empty() {
                layer.exr_channels()[..1].to_vec()
            } else {
                held
            }
        }
        _ => layer.exr_channels().to_vec(),
    };
    let n = names.len();
    let mut channels = Vec::with_capacity(n);
    for name in &names {
        let c = list.iter().find(|c| c.name == **name).ok_or_else(|| {
            let have: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
            Error::Usage(format!(
                "no {name} channel for the {} layer (channels: {})",
                layer.name(),
                have.join(" ")
            ))
        })?;
        if c.sample_data.len() != w * h {
            return Err(Error::Usage(format!(
                "the {name} channel is subsampled; sheen reads full-resolution layers only"
            )));
        }
        channels.push(&c.sample_data);
    }
    let data = if layer.is_id() {
        let mut v = vec![0u32; w * h * n];
        for (k, c) in channels.iter().enumerate() {
            let name = names[k];
            match c {
                exr::image::FlatSamples::U32(s) => {
                    for (i, &x) in s.iter().enumerate() {
                        v[i * n + k] = x;
                    }
                }
                _ => {
                    for (i, x) in c.values_as_f32().enumerate() {
                        if !(x >= 0.0 && x.fract() == 0.0 && f64::from(x) <= f64::from(u32::MAX)) {
                            return Err(Error::Usage(format!(
                                "the {name} channel holds {x}, not an id"
                            )));
                        }
                        v[i * n + k] = x as u32;
                    }
                }
            }
        }
        LayerData::U32(v)
    } else {
        let mut v = vec![0f32; w * h * n];
        for (k, c) in channels.iter().enumerate() {
            for (i, x) in c.values_as_f32().enumerate() {
                v[i * n + k] = x;
            }
        }
        LayerData::F32(v)
    };
    Ok(LayerImage {
        layer,
        width: w as u32,
        height: h as u32,
        data,
    })
}

/// `layer` from the bytes of a layer PNG (as [`encode_png`] writes it).
pub fn decode_png(bytes: &[u8], layer: Layer, depth_scale: f64) -> Result<LayerImage> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| Error::Usage(format!("not a readable PNG: {e}")))?;
    let (width, height) = (img.width(), img.height());
    let wrong = |expected: &str| {
        Error::Usage(format!(
            "a {} layer PNG is {expected}, this one is {:?}",
            layer.name(),
            img.color()
        ))
    };
    let data = match layer {
        Layer::Depth | Layer::Distance => {
            if !(depth_scale.is_finite() && depth_scale > 0.0) {
                return Err(Error::Usage(format!(
                    "--depth-scale {depth_scale}: expected a positive number of PNG counts per scene unit"
                )));
            }
            let image::DynamicImage::ImageLuma16(g) = &img else {
                return Err(wrong("16-bit grey"));
            };
            LayerData::F32(
                g.as_raw()
                    .iter()
                    .map(|&c| {
                        if c == 0 {
                            f32::INFINITY
                        } else {
                            (f64::from(c) / depth_scale) as f32
                        }
                    })
                    .collect(),
            )
        }
        Layer::ObjectId | Layer::MaterialId => {
            let image::DynamicImage::ImageLuma16(g) = &img else {
                return Err(wrong("16-bit grey"));
            };
            LayerData::U32(g.as_raw().iter().map(|&c| u32::from(c)).collect())
        }
        Layer::Normal => {
            let image::DynamicImage::ImageRgb8(rgb) = &img else {
                return Err(wrong("8-bit RGB"));
            };
            LayerData::F32(
                rgb.as_raw()
                    .chunks_exact(3)
                    .flat_map(|p| {
                        let q = |c: u8| f32::from(c) / 127.5 - 1.0;
                        if p == [0, 0, 0] {
                            [0.0; 3]
                        } else {
                            [q(p[0]), q(p[1]), q(p[2])]
                        }
                    })
                    .collect(),
            )
        }
        Layer::Shadow => {
            let fraction = |c: &u16| (f64::from(*c) / PNG16_MAX) as f32;
            match &img {
                image::DynamicImage::ImageLuma16(g) => {
                    LayerData::F32(g.as_raw().iter().map(fraction).collect())
                }
                image::DynamicImage::ImageLumaA16(g) => {
                    LayerData::F32(g.as_raw().iter().map(fraction).collect())
                }
                image::DynamicImage::ImageRgb16(g) => {
                    LayerData::F32(g.as_raw().iter().map(fraction).collect())
                }
                image::DynamicImage::ImageRgba16(g) => {
                    LayerData::F32(g.as_raw().iter().map(fraction).collect())
                }
                _ => return Err(wrong("16-bit grey, grey-alpha, RGB or RGBA")),
            }
        }
        Layer::Position | Layer::Color => {
            return Err(Error::Usage(format!(
                "the {} layer is not stored in a layer PNG",
                layer.name()
            )))
        }
    };
    Ok(LayerImage {
        layer,
        width,
        height,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Encoding;

    const W: u32 = 3;
    const H: u32 = 2;

    /// Every layer with distinct values per pixel, background in the bottom-right pixel.
    fn layers() -> Layers {
        let px = (W * H) as usize;
        let f = |layer: Layer, v: Vec<f32>| LayerImage {
            layer,
            width: W,
            height: H,
            data: LayerData::F32(v),
        };
        let depth: Vec<f32> = (0..px)
            .map(|i| {
                if i == px - 1 {
                    f32::INFINITY
                } else {
                    1.5 + i as f32 * 0.37
                }
            })
            .collect();
        let distance: Vec<f32> = depth.iter().map(|d| d * 1.25).collect();
        let mut normal = Vec::new();
        for i in 0..px {
            let n = if i == px - 1 {
                glam::Vec3::ZERO
            } else {
                glam::Vec3::new(i as f32 - 2.0, 1.0, 0.5).normalize()
            };
            normal.extend_from_slice(&n.to_array());
        }
        let position: Vec<f32> = (0..px * 3).map(|i| i as f32 * -0.75 + 0.1).collect();
        let id = |k: u32| LayerImage {
            layer: if k == 1 {
                Layer::ObjectId
            } else {
                Layer::MaterialId
            },
            width: W,
            height: H,
            data: LayerData::U32((0..px as u32).map(|i| (i * 7 * k) % 11).collect()),
        };
        // Two lights with shadows: two channels.
        let shadow: Vec<f32> = (0..px * 2).map(|i| (i % 9) as f32 / 8.0).collect();
        Layers {
            images: vec![
                f(Layer::Depth, depth),
                f(Layer::Distance, distance),
                f(Layer::Normal, normal),
                f(Layer::Position, position),
                id(1),
                id(2),
                f(Layer::Shadow, shadow),
            ],
        }
    }

    fn color() -> Image {
        let mut px = vec![0.0f32; (W * H * 4) as usize];
        px[..4].copy_from_slice(&[1.0, 0.25, 0.0, 1.0]);
        Image::from_f32(W, H, px, Encoding::Linear)
    }

    fn tempdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sheen-layers-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn every_layer_round_trips_exactly_through_one_exr() {
        let layers = layers();
        let bytes = encode_exr(&color(), &layers).unwrap();
        for img in &layers.images {
            assert_eq!(
                &decode_exr(&bytes, img.layer).unwrap(),
                img,
                "{:?}",
                img.layer
            );
        }
        let alone = encode_layer_exr(&layers.images[0]).unwrap();
        assert_eq!(decode_exr(&alone, Layer::Depth).unwrap(), layers.images[0]);
        let e = decode_exr(&alone, Layer::Normal).unwrap_err().to_string();
        assert!(e.contains("no N.X channel for the normal layer"), "{e}");
    }

    #[test]
    fn the_exr_header_names_standard_channels_with_ids_as_uint_and_row_zero_on_top() {
        let bytes = encode_exr(&color(), &layers()).unwrap();
        let meta =
            exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(&bytes), false).unwrap();
        let header = &meta.headers[0];
        let list: Vec<(String, exr::meta::attribute::SampleType)> = header
            .channels
            .list
            .iter()
            .map(|c| (c.name.to_string(), c.sample_type))
            .collect();
        let images = layers();
        let color_layer = [(Layer::Color, 4)];
        let held = images.images.iter().map(|i| (i.layer, i.channels()));
        for (l, n) in color_layer.into_iter().chain(held) {
            for name in l.exr_channels().iter().take(n) {
                let (_, t) = list
                    .iter()
                    .find(|(n, _)| n == name)
                    .unwrap_or_else(|| panic!("{name} missing from {list:?}"));
                let expected = if l.is_id() {
                    exr::meta::attribute::SampleType::U32
                } else {
                    exr::meta::attribute::SampleType::F32
                };
                assert_eq!(*t, expected, "{name}");
            }
        }
        // Another reader (the image crate's) sees the top-left pixel first.
        let back = image::load_from_memory_with_format(&bytes, image::ImageFormat::OpenExr)
            .unwrap()
            .into_rgba32f();
        assert_eq!(back.get_pixel(0, 0).0, [1.0, 0.25, 0.0, 1.0]);
        assert_eq!(back.get_pixel(W - 1, H - 1).0, [0.0; 4]);
        let depth = decode_exr(&bytes, Layer::Depth).unwrap();
        assert_eq!(depth.at(0, 0), vec![1.5]);
    }

    #[test]
    fn layer_pngs_round_trip_within_quantisation_and_keep_the_background() {
        let layers = layers();
        for img in layers.images.iter().filter(|i| i.layer != Layer::Position) {
            let bytes = encode_png(img, DEFAULT_DEPTH_SCALE).unwrap();
            let back = decode_png(&bytes, img.layer, DEFAULT_DEPTH_SCALE).unwrap();
            assert_eq!((back.width, back.height), (W, H));
            if img.layer.is_id() {
                assert_eq!(&back, img);
                continue;
            }
            let tol = match img.layer {
                Layer::Normal => 0.5 / 127.5 + 1e-6,
                Layer::Shadow => 0.5 / 65535.0 + 1e-6,
                _ => 0.5 / DEFAULT_DEPTH_SCALE + 1e-6,
            };
            let (a, b) = (img.f32s().unwrap(), back.f32s().unwrap());
            for (x, y) in a.iter().zip(b) {
                if x.is_finite() {
                    assert!(
                        (f64::from(*x) - f64::from(*y)).abs() <= tol,
                        "{:?}: {x} vs {y}",
                        img.layer
                    );
                } else {
                    assert_eq!(x, y);
                }
            }
            // Row 0 on top: the first pixel is the top-left one.
            let decoded = image::load_from_memory(&bytes).unwrap();
            if img.layer == Layer::Depth {
                assert_eq!(decoded.into_luma16().get_pixel(0, 0).0, [1500]);
            }
        }
        let normal = encode_png(&layers.images[2], 1000.0).unwrap();
        let rgb = image::load_from_memory(&normal).unwrap().into_rgb8();
        assert_eq!(
            rgb.get_pixel(W - 1, H - 1).0,
            [0, 0, 0],
            "background is black"
        );
    }

    #[test]
    fn depth_pngs_write_zero_where_a_value_does_not_fit_and_refuse_what_they_cannot_hold() {
        let img = LayerImage {
            layer: Layer::Depth,
            width: 4,
            height: 1,
            data: LayerData::F32(vec![65.535, 65.536, f32::NAN, -1.0]),
        };
        let back = decode_png(&encode_png(&img, 1000.0).unwrap(), Layer::Depth, 1000.0).unwrap();
        assert_eq!(back.f32s().unwrap()[0], 65.535);
        assert!(back.f32s().unwrap()[1..]
            .iter()
            .all(|d| *d == f32::INFINITY));
        // A scale of 10 counts per unit reaches 6553.5 units.
        let back = decode_png(&encode_png(&img, 10.0).unwrap(), Layer::Depth, 10.0).unwrap();
        assert_eq!(back.f32s().unwrap()[1], 65.5);

        let ids = LayerImage {
            layer: Layer::ObjectId,
            width: 1,
            height: 1,
            data: LayerData::U32(vec![70_000]),
        };
        let e = encode_png(&ids, 1000.0).unwrap_err().to_string();
        assert!(e.contains("object_id") && e.contains("70000"), "{e}");
        let e = encode_png(&layers().images[3], 1000.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("position layer needs EXR"), "{e}");
        let e = decode_png(&encode_png(&ids_small(), 1.0).unwrap(), Layer::Normal, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("8-bit RGB"), "{e}");
    }

    fn ids_small() -> LayerImage {
        LayerImage {
            layer: Layer::ObjectId,
            width: 1,
            height: 1,
            data: LayerData::U32(vec![3]),
        }
    }

    #[test]
    fn a_png_render_puts_each_layer_beside_colour_unless_named() {
        let d = tempdir("plan");
        let out = d.join("out.png");
        let mut files = LayerFiles::default();
        let wanted = [Layer::Depth, Layer::Normal, Layer::ObjectId];
        let p = plan(&out, &wanted, &files).unwrap();
        let paths: Vec<PathBuf> = p.iter().map(|f| f.path.clone()).collect();
        assert_eq!(
            paths,
            [
                d.join("out.png"),
                d.join("out.depth.png"),
                d.join("out.normal.png"),
                d.join("out.object_id.png")
            ]
        );
        files.paths.push((Layer::Depth, d.join("z.exr")));
        let p = plan(&out, &wanted, &files).unwrap();
        assert_eq!(p[1].path, d.join("z.exr"));
        assert_eq!(p[1].format, Format::Exr);
        // An EXR holds colour and every layer not named elsewhere.
        let p = plan(&d.join("all.exr"), &wanted, &files).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].layers, [Layer::Normal, Layer::ObjectId]);

        let e = plan(&out, &[Layer::Position], &LayerFiles::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("out.position.png") && e.contains("needs EXR"),
            "{e}"
        );
        let missing = LayerFiles {
            paths: vec![(Layer::Depth, d.join("nowhere/z.png"))],
            ..LayerFiles::default()
        };
        let e = plan(&out, &wanted, &missing).unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
        let same = LayerFiles {
            paths: vec![(Layer::Depth, out.clone())],
            ..LayerFiles::default()
        };
        assert!(plan(&out, &wanted, &same).is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn writing_outputs_writes_every_file_or_none() {
        let d = tempdir("write");
        let out = d.join("out.png");
        let mut layers = layers();
        let written = write_outputs(
            &color(),
            &Layers {
                images: layers
                    .images
                    .iter()
                    .filter(|i| i.layer != Layer::Position)
                    .cloned()
                    .collect(),
            },
            &out,
            &LayerFiles::default(),
        )
        .unwrap();
        // Colour and every layer but position (no PNG holds it), shadow's included.
        assert_eq!(written.len(), 7);
        for p in &written {
            assert!(p.is_file(), "{}", p.display());
        }
        let depth = load_layer(&d.join("out.depth.png"), Layer::Depth, 1000.0).unwrap();
        assert_eq!(depth.at(0, 0), vec![1.5]);

        // An id too large for PNG fails before any file is written.
        let fresh = d.join("fresh.png");
        layers.images.retain(|i| i.layer == Layer::ObjectId);
        layers.images[0].data = LayerData::U32(vec![70_000; (W * H) as usize]);
        let e = write_outputs(&color(), &layers, &fresh, &LayerFiles::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fresh.object_id.png") && e.contains("70000"),
            "{e}"
        );
        assert!(!fresh.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_background_depth_is_zero_in_png() {
        let img = LayerImage {
            layer: Layer::Depth,
            width: 2,
            height: 1,
            data: LayerData::F32(vec![2.0, 100.0]),
        };
        let bytes = png_bytes(&img, 1000.0, 100.0).unwrap();
        let back = decode_png(&bytes, Layer::Depth, 1000.0).unwrap();
        assert_eq!(back.f32s().unwrap(), [2.0, f32::INFINITY]);
    }

    #[test]
    fn layer_out_names_its_layer_and_path() {
        assert_eq!(
            LayerFiles::parse_path("depth=a/d.png").unwrap(),
            (Layer::Depth, PathBuf::from("a/d.png"))
        );
        let e = LayerFiles::parse_path("depth").unwrap_err().to_string();
        assert!(e.contains("\"depth\"") && e.contains("LAYER=PATH"), "{e}");
        let e = LayerFiles::parse_path("dpeth=d.png")
            .unwrap_err()
            .to_string();
        assert!(e.contains("\"dpeth\""), "{e}");
    }

    #[test]
    fn resolve_adds_the_layers_given_files_to_the_ones_asked_for() {
        let scene = crate::scene::Scene::default_scene();
        let (none, files) = LayerFiles::resolve(&scene, None, &[], 1000.0).unwrap();
        assert!(none.is_none() && files.paths.is_empty());
        let out = ["normal=n.png".to_string(), "color=c.png".to_string()];
        let (layers, files) = LayerFiles::resolve(&scene, Some("depth"), &out, 10.0).unwrap();
        assert_eq!(layers.unwrap(), [Layer::Depth, Layer::Normal]);
        assert_eq!((files.paths.len(), files.depth_scale), (2, 10.0));
        assert!(LayerFiles::resolve(&scene, None, &["depth".into()], 1.0).is_err());
    }
}
