//! Textures as both renderers read them: linear RGBA in UNORM16, with their mip chain.
//!
//! A [`Texture`] is read once ([`Texture::load`]) and converted, in f64, to what the GPU
//! image will hold texel for texel (`VK_FORMAT_R16G16B16A16_UNORM`): colour files are
//! sRGB-decoded here, not by an sRGB image format, so the CPU reference and the GPU filter
//! the very same linear values. The mip chain is built here too ([`Texture::with_mips`]),
//! by a stated box filter, and uploaded level by level: a `vkCmdBlitImage` chain would
//! filter as the driver likes, and the reference could not know how.
//!
//! Rows run top to bottom: row 0 is the image file's top row, which is also Vulkan's
//! `t = 0`. How a mesh's `(u, v)` maps to `(s, t)` is the caller's business.
//!
//! Sampling lives in [`crate::shading::sampler`]; this module is plain data.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The largest width or height read, in texels.
///
/// It is lavapipe's `maxImageDimension2D` (llvmpipe's 2D texture limit, 2^14): a texture
/// within it can be created on the device the project tests on. Vulkan only promises 4096,
/// so the GPU side still checks its own device's limit. It also bounds what a file can make
/// us allocate before a single pixel is decoded: 16384² texels at 8 bytes is 2 GiB for
/// level 0, checked from the header alone.
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// How coordinates outside `[0, 1]` find a texel (`addressModeU` and `addressModeV`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Wrap {
    /// `VK_SAMPLER_ADDRESS_MODE_REPEAT`: the texture tiles the plane.
    #[default]
    Repeat,
    /// `VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE`: the edge texels extend outwards.
    Clamp,
}

/// How texels are combined into one value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    /// `VK_FILTER_NEAREST` for min and mag, level 0 only (`maxLod = 0`).
    Nearest,
    /// `VK_FILTER_LINEAR` for min and mag, level 0 only (`maxLod = 0`).
    Bilinear,
    /// `VK_FILTER_LINEAR` for min and mag and `VK_SAMPLER_MIPMAP_MODE_LINEAR` over the
    /// whole chain (`maxLod = levels - 1`).
    #[default]
    Trilinear,
}

impl Filter {
    /// The name in scene files, flags and labels.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
        }
    }
}

/// What a texture's values mean, which decides how its file is decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureKind {
    /// A colour (`map_Kd`, ...): the file's RGB values are sRGB-encoded and decoded to
    /// linear; alpha is linear.
    Color,
    /// Numbers (normal maps, `map_Ns`): the file's values are taken as linear.
    Data,
}

/// One level of a mip chain.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MipLevel {
    /// Width in texels, at least 1.
    pub width: u32,
    /// Height in texels, at least 1.
    pub height: u32,
    /// `width * height` texels, row-major, row 0 the top row of the image file: linear
    /// RGBA as UNORM16 (`code / 65535`).
    pub texels: Vec<[u16; 4]>,
}

impl MipLevel {
    /// The texel at column `x`, row `y`.
    fn at(&self, x: u32, y: u32) -> [u16; 4] {
        self.texels[y as usize * self.width as usize + x as usize]
    }

    /// The next level down by the box filter [`Texture::with_mips`] documents.
    fn halved(&self) -> MipLevel {
        let width = (self.width / 2).max(1);
        let height = (self.height / 2).max(1);
        // Along a dimension of 1 the block is 1 texel long; otherwise 2, and an odd
        // dimension's last row or column falls outside every block.
        let bw: u32 = if self.width == 1 { 1 } else { 2 };
        let bh: u32 = if self.height == 1 { 1 } else { 2 };
        let n = f64::from(bw * bh);
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let mut sum = [0.0f64; 4];
                for dy in 0..bh {
                    for dx in 0..bw {
                        let t = self.at(x * 2 + dx, y * 2 + dy);
                        for (s, c) in sum.iter_mut().zip(t) {
                            *s += f64::from(c);
                        }
                    }
                }
                // The mean of codes is the mean of values in code units; n is 1, 2 or 4,
                // so the division is exact and the rounding is the only one.
                texels.push(sum.map(|s| (s / n).round() as u16));
            }
        }
        MipLevel {
            width,
            height,
            texels,
        }
    }
}

/// A texture: level 0 as read, and the levels below it once [`Texture::with_mips`] ran.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Texture {
    /// The file it came from (or a name, for a generated texture).
    pub path: PathBuf,
    /// How its values were decoded.
    pub kind: TextureKind,
    /// Level 0 first; never empty.
    pub levels: Vec<MipLevel>,
}

impl Texture {
    /// Reads PNG or JPEG (8 or 16 bits per channel, grey, grey+alpha, RGB, RGBA) and
    /// converts to linear UNORM16 RGBA.
    ///
    /// Grey is replicated to RGB and a missing alpha is 65535. A [`TextureKind::Color`]
    /// file's RGB is decoded with the exact IEC 61966-2-1 curve, in f64, whatever gamma or
    /// ICC chunk the file carries; [`TextureKind::Data`] is widened (`code * 257` from 8
    /// bits). The size is checked from the header before anything is decoded, so a file
    /// that claims 65536×65536 costs nothing. The error is one line saying why; the caller
    /// names the file and the material.
    pub fn load(path: &Path, kind: TextureKind) -> Result<Texture, String> {
        let reader = image::ImageReader::open(path)
            .map_err(|e| one_line(&e))?
            .with_guessed_format()
            .map_err(|e| one_line(&e))?;
        match reader.format() {
            Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
            Some(other) => return Err(format!("a {other:?} file; textures are PNG or JPEG")),
            None => return Err("not a PNG or JPEG file".to_string()),
        }
        // `into_decoder` reads the header only (it is what `into_dimensions` calls); the
        // reader's own limits are left at their defaults so that the size check below, not
        // a generic "limits exceeded", is what a too-large file reports.
        let decoder = reader.into_decoder().map_err(|e| one_line(&e))?;
        let (width, height) = image::ImageDecoder::dimensions(&decoder);
        check_size(width, height)?;
        let img = image::DynamicImage::from_decoder(decoder).map_err(|e| one_line(&e))?;
        use image::DynamicImage as D;
        let texels = match &img {
            D::ImageLuma8(b) => convert(b.as_raw(), 1, 255, kind),
            D::ImageLumaA8(b) => convert(b.as_raw(), 2, 255, kind),
            D::ImageRgb8(b) => convert(b.as_raw(), 3, 255, kind),
            D::ImageRgba8(b) => convert(b.as_raw(), 4, 255, kind),
            D::ImageLuma16(b) => convert(b.as_raw(), 1, 65535, kind),
            D::ImageLumaA16(b) => convert(b.as_raw(), 2, 65535, kind),
            D::ImageRgb16(b) => convert(b.as_raw(), 3, 65535, kind),
            D::ImageRgba16(b) => convert(b.as_raw(), 4, 65535, kind),
            other => return Err(format!("unsupported pixel layout {:?}", other.color())),
        };
        Ok(Texture::from_texels(path, kind, width, height, texels))
    }

    /// A one-level texture from linear UNORM16 texels, row 0 on top: for tests and
    /// generated textures.
    ///
    /// # Panics
    /// If a dimension is 0 or `texels` is not `width * height` long: a caller's bug, not
    /// a file's.
    pub fn from_texels(
        path: impl Into<PathBuf>,
        kind: TextureKind,
        width: u32,
        height: u32,
        texels: Vec<[u16; 4]>,
    ) -> Texture {
        assert!(
            width > 0 && height > 0,
            "invariant: a texture is at least 1x1"
        );
        assert_eq!(
            texels.len(),
            width as usize * height as usize,
            "invariant: width * height texels"
        );
        Texture {
            path: path.into(),
            kind,
            levels: vec![MipLevel {
                width,
                height,
                texels,
            }],
        }
    }

    /// A coverage map (MTL's `map_d`) with its coverage in alpha: the file's alpha where it
    /// has any transparency, else its first channel (a grey mask). Level 0 only; make the
    /// chain after.
    pub fn with_coverage_in_alpha(mut self) -> Texture {
        self.levels.truncate(1);
        let level = &mut self.levels[0];
        if level.texels.iter().all(|t| t[3] == u16::MAX) {
            for t in &mut level.texels {
                t[3] = t[0];
            }
        }
        self
    }

    /// The full chain down to 1×1, from level 0 (levels already below it are rebuilt).
    ///
    /// Level `k+1` is `max(1, w/2) × max(1, h/2)`, integer halving, which is how Vulkan
    /// sizes mip levels, so there are `floor(log2(max(w, h))) + 1` of them. Each texel is
    /// the mean, in f64 over the linear UNORM16 values (alpha too, not premultiplied), of
    /// the 2×2 block at `(2x, 2y)` of the level above, rounded to the nearest UNORM16.
    /// Where a dimension of the level above is 1 the block is 1 texel along it. Along an
    /// odd dimension the last row or column is left out: a plain box filter, not the
    /// 3-tap one that would cover it, so every texel below is an equal-weight mean of
    /// level-0 texels and easy to check by hand.
    pub fn with_mips(mut self) -> Texture {
        self.levels.truncate(1);
        loop {
            let last = self.levels.last().expect("invariant: never empty");
            if last.width == 1 && last.height == 1 {
                return self;
            }
            let next = last.halved();
            self.levels.push(next);
        }
    }

    /// Level 0's width.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// Level 0's height.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// The texel at column `x`, row `y` of `level`, as the GPU reads UNORM16: `c / 65535`
    /// per channel.
    pub fn texel(&self, level: usize, x: u32, y: u32) -> [f64; 4] {
        self.levels[level].at(x, y).map(|c| f64::from(c) / 65535.0)
    }

    /// The size of all levels, at 8 bytes a texel: what the GPU image holds.
    pub fn bytes(&self) -> u64 {
        self.levels
            .iter()
            .map(|l| u64::from(l.width) * u64::from(l.height) * 8)
            .sum()
    }
}

/// Refuses a size the header gives before it is allocated.
fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 || width > MAX_TEXTURE_SIZE || height > MAX_TEXTURE_SIZE {
        return Err(format!(
            "{width}×{height} texels; a texture is 1 to {MAX_TEXTURE_SIZE} texels a side"
        ));
    }
    Ok(())
}

/// An error message on one line: decoders' messages may span several.
fn one_line(e: &dyn std::fmt::Display) -> String {
    e.to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// `x` in `[0, 1]` to the nearest UNORM16 code.
fn unorm16(x: f64) -> u16 {
    (x.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// The IEC 61966-2-1 sRGB decoding curve, exactly, in f64.
fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Interleaved samples (`channels` per pixel, codes up to `max`) to linear UNORM16 RGBA.
///
/// Both curves go through a table of every code, so a 16-bit file costs 65536 `powf`
/// calls, not three per texel.
fn convert<T: Copy + Into<u16>>(
    raw: &[T],
    channels: usize,
    max: u16,
    kind: TextureKind,
) -> Vec<[u16; 4]> {
    let linear: Vec<u16> = (0..=max)
        .map(|c| unorm16(f64::from(c) / f64::from(max)))
        .collect();
    let color: Vec<u16> = match kind {
        TextureKind::Data => linear.clone(),
        TextureKind::Color => (0..=max)
            .map(|c| unorm16(srgb_to_linear(f64::from(c) / f64::from(max))))
            .collect(),
    };
    let rgb = |s: T| color[usize::from(s.into())];
    let a = |s: T| linear[usize::from(s.into())];
    raw.chunks_exact(channels)
        .map(|p| match *p {
            [g] => [rgb(g), rgb(g), rgb(g), u16::MAX],
            [g, al] => [rgb(g), rgb(g), rgb(g), a(al)],
            [r, g, b] => [rgb(r), rgb(g), rgb(b), u16::MAX],
            [r, g, b, al] => [rgb(r), rgb(g), rgb(b), a(al)],
            _ => unreachable!("invariant: 1 to 4 channels"),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sheen-texture-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The expected UNORM16 of an 8-bit sRGB code, by the formula written out again.
    fn srgb8(code: u8) -> u16 {
        let c = f64::from(code) / 255.0;
        let l = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
        (l * 65535.0).round() as u16
    }

    #[test]
    fn srgb_png_decodes_to_linear_unorm16() {
        let d = scratch("srgb");
        let p = d.join("a.png");
        // One row: 0, 10, 128, 255 in R, G and B; alpha 255, 128, 0, 10.
        let img = image::RgbaImage::from_raw(
            4,
            1,
            vec![
                0, 0, 0, 255, 10, 10, 10, 128, 128, 128, 128, 0, 255, 255, 255, 10,
            ],
        )
        .unwrap();
        img.save(&p).unwrap();
        let t = Texture::load(&p, TextureKind::Color).unwrap();
        assert_eq!((t.width(), t.height(), t.levels.len()), (4, 1, 1));
        // By hand: 10/255 = 0.0392 <= 0.04045, so 0.0392/12.92 * 65535 = 198.9 -> 199;
        // 128/255 -> ((0.50196 + 0.055)/1.055)^2.4 = 0.21586 -> 14146.
        assert_eq!(srgb8(10), 199);
        assert_eq!(srgb8(128), 14146);
        let px = &t.levels[0].texels;
        assert_eq!(px[0], [0, 0, 0, 65535]);
        assert_eq!(px[1], [199, 199, 199, 128 * 257]);
        assert_eq!(px[2], [14146, 14146, 14146, 0]);
        assert_eq!(px[3], [65535, 65535, 65535, 10 * 257]);
        // Data keeps the codes, widened.
        let t = Texture::load(&p, TextureKind::Data).unwrap();
        assert_eq!(t.levels[0].texels[2], [128 * 257, 128 * 257, 128 * 257, 0]);
        assert_eq!(t.texel(0, 3, 0), [1.0, 1.0, 1.0, 10.0 / 255.0]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn sixteen_bit_and_grey_alpha_pngs() {
        let d = scratch("16");
        let p = d.join("rgb16.png");
        let img: image::ImageBuffer<image::Rgb<u16>, Vec<u16>> =
            image::ImageBuffer::from_raw(2, 1, vec![0, 1000, 65535, 30000, 2, 7]).unwrap();
        img.save(&p).unwrap();
        let t = Texture::load(&p, TextureKind::Data).unwrap();
        assert_eq!(
            t.levels[0].texels,
            vec![[0, 1000, 65535, 65535], [30000, 2, 7, 65535]]
        );
        let t = Texture::load(&p, TextureKind::Color).unwrap();
        let c = 30000.0 / 65535.0;
        let want = (((c + 0.055) / 1.055f64).powf(2.4) * 65535.0).round() as u16;
        assert_eq!(t.levels[0].texels[1][0], want);
        // 2/65535 is on the linear segment: 2/12.92 rounds to 0.
        assert_eq!(t.levels[0].texels[1][1], 0);

        let p = d.join("ga.png");
        let img = image::GrayAlphaImage::from_raw(2, 1, vec![128, 255, 0, 64]).unwrap();
        img.save(&p).unwrap();
        let t = Texture::load(&p, TextureKind::Color).unwrap();
        assert_eq!(
            t.levels[0].texels,
            vec![[14146, 14146, 14146, 65535], [0, 0, 0, 64 * 257]]
        );
        let p = d.join("g16.png");
        let img: image::ImageBuffer<image::Luma<u16>, Vec<u16>> =
            image::ImageBuffer::from_raw(1, 1, vec![40000]).unwrap();
        img.save(&p).unwrap();
        let t = Texture::load(&p, TextureKind::Data).unwrap();
        assert_eq!(t.levels[0].texels, vec![[40000, 40000, 40000, 65535]]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn jpeg_round_trips_loosely() {
        let d = scratch("jpeg");
        let p = d.join("a.jpg");
        let img = image::RgbImage::from_pixel(16, 8, image::Rgb([200, 100, 50]));
        img.save(&p).unwrap();
        let t = Texture::load(&p, TextureKind::Data).unwrap();
        assert_eq!((t.width(), t.height()), (16, 8));
        for px in &t.levels[0].texels {
            for (c, want) in px.iter().zip([200u16, 100, 50, 255]) {
                assert!(c.abs_diff(want * 257) <= 4 * 257, "{px:?}");
            }
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn truncated_and_foreign_files_are_errors() {
        let d = scratch("bad");
        let p = d.join("a.png");
        image::RgbImage::from_fn(64, 64, |x, y| image::Rgb([x as u8, y as u8, 7]))
            .save(&p)
            .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = Texture::load(&p, TextureKind::Color).unwrap_err();
        assert!(!e.is_empty() && !e.contains('\n'), "{e}");

        let p = d.join("a.jpg");
        image::RgbImage::from_fn(64, 64, |x, y| image::Rgb([x as u8, y as u8, 7]))
            .save(&p)
            .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        // A JPEG decoder may fill a cut-off scan with grey rather than fail; either way it
        // must not panic, and a failure is one line.
        if let Err(e) = Texture::load(&p, TextureKind::Color) {
            assert!(!e.contains('\n'), "{e}");
        }

        let p = d.join("b.png");
        std::fs::write(&p, b"not an image at all").unwrap();
        assert!(Texture::load(&p, TextureKind::Color).is_err());
        assert!(Texture::load(&d.join("missing.png"), TextureKind::Color).is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// CRC-32 (ISO-HDLC, as PNG uses), bit by bit: small enough to trust.
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = u32::MAX;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    /// A valid 1×1 PNG with its IHDR's width and height replaced and the CRC recomputed.
    fn png_claiming(width: u32, height: u32) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        image::RgbaImage::from_pixel(1, 1, image::Rgba([1, 2, 3, 4]))
            .write_to(&mut buf, image::ImageFormat::Png)
            .unwrap();
        let mut png = buf.into_inner();
        // Signature (8), length (4), "IHDR" (4), then width and height.
        assert_eq!(&png[12..16], b"IHDR");
        png[16..20].copy_from_slice(&width.to_be_bytes());
        png[20..24].copy_from_slice(&height.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        png
    }

    #[test]
    fn sizes_are_refused_from_the_header() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        let d = scratch("size");
        let p = d.join("a.png");
        // The patched file still reads as 1×1 when the size is put back: the CRC is right.
        std::fs::write(&p, png_claiming(1, 1)).unwrap();
        assert!(Texture::load(&p, TextureKind::Color).is_ok());
        // 65536² RGBA8 would be 16 GiB decoded; the header alone refuses it, naming both.
        std::fs::write(&p, png_claiming(65536, 65536)).unwrap();
        let e = Texture::load(&p, TextureKind::Color).unwrap_err();
        assert!(e.contains("65536×65536") && e.contains("16384"), "{e}");
        std::fs::write(&p, png_claiming(16385, 1)).unwrap();
        let e = Texture::load(&p, TextureKind::Color).unwrap_err();
        assert!(e.contains("16385×1") && e.contains("16384"), "{e}");
        // PNG forbids 0 in IHDR: the decoder or the size check refuses it.
        std::fs::write(&p, png_claiming(0, 0)).unwrap();
        let e = Texture::load(&p, TextureKind::Color).unwrap_err();
        assert!(!e.contains('\n'), "{e}");
        assert!(check_size(0, 5).unwrap_err().contains("0×5"));
        assert!(check_size(16384, 16384).is_ok());
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn grey(v: &[u16]) -> Vec<[u16; 4]> {
        v.iter().map(|&g| [g, g, g, g]).collect()
    }

    #[test]
    fn mips_of_4x4_by_hand() {
        #[rustfmt::skip]
        let t = Texture::from_texels("t", TextureKind::Data, 4, 4, grey(&[
            0, 4, 8, 12,
            16, 20, 24, 28,
            100, 101, 102, 103,
            0, 0, 65535, 65535,
        ])).with_mips();
        assert_eq!(t.levels.len(), 3);
        // (0+4+16+20)/4 = 10; (8+12+24+28)/4 = 18; (100+101+0+0)/4 = 50.25 -> 50;
        // (102+103+65535+65535)/4 = 32818.75 -> 32819.
        assert_eq!((t.levels[1].width, t.levels[1].height), (2, 2));
        assert_eq!(t.levels[1].texels, grey(&[10, 18, 50, 32819]));
        // (10+18+50+32819)/4 = 8224.25 -> 8224 (from the rounded level above).
        assert_eq!(t.levels[2].texels, grey(&[8224]));
        assert_eq!(t.bytes(), (16 + 4 + 1) * 8);
        // with_mips again rebuilds the same chain.
        assert_eq!(t.clone().with_mips(), t);
    }

    #[test]
    fn mips_of_5x3_by_hand() {
        #[rustfmt::skip]
        let t = Texture::from_texels("t", TextureKind::Data, 5, 3, grey(&[
            1, 3, 5, 7, 1000,
            9, 11, 13, 15, 1000,
            2000, 2000, 2000, 2000, 2000,
        ])).with_mips();
        // floor(log2(5)) + 1 = 3 levels: 5×3, 2×1, 1×1. Column 4 and row 2 are left out.
        let sizes: Vec<_> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 3), (2, 1), (1, 1)]);
        // (1+3+9+11)/4 = 6; (5+7+13+15)/4 = 10.
        assert_eq!(t.levels[1].texels, grey(&[6, 10]));
        // The 2×1 level's block is 2×1: (6+10)/2 = 8.
        assert_eq!(t.levels[2].texels, grey(&[8]));
    }

    #[test]
    fn mips_of_thin_textures_keep_the_unit_dimension() {
        let t = Texture::from_texels("t", TextureKind::Data, 1, 4, grey(&[0, 2, 4, 7])).with_mips();
        let sizes: Vec<_> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(1, 4), (1, 2), (1, 1)]);
        // Blocks 1×2: (0+2)/2 = 1, (4+7)/2 = 5.5 -> 6 (half rounds away from zero);
        // then (1+6)/2 = 3.5 -> 4.
        assert_eq!(t.levels[1].texels, grey(&[1, 6]));
        assert_eq!(t.levels[2].texels, grey(&[4]));
        let one = Texture::from_texels("t", TextureKind::Data, 1, 1, grey(&[9])).with_mips();
        assert_eq!(one.levels.len(), 1);
    }

    #[test]
    fn wrap_and_filter_read_lowercase() {
        #[derive(Deserialize)]
        struct T {
            w: Wrap,
            f: Filter,
        }
        let t: T = toml::from_str("w = \"clamp\"\nf = \"bilinear\"").unwrap();
        assert_eq!((t.w, t.f), (Wrap::Clamp, Filter::Bilinear));
        assert_eq!(
            (Wrap::default(), Filter::default()),
            (Wrap::Repeat, Filter::Trilinear)
        );
    }
}
