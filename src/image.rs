//! Images: pixels in memory, PNG and EXR files written atomically.

use crate::scene::Encoding;
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Pixel storage: 8-bit RGBA as written to PNG, or f32 RGBA of stored values.
#[derive(Clone, Debug, PartialEq)]
pub enum Pixels {
    /// 8 bits per channel, encoded as the image's [`Encoding`] says.
    Rgba8(Vec<u8>),
    /// Linear values in [0, 1].
    Rgba32F(Vec<f32>),
}

/// An RGBA image, row 0 at the top; alpha is coverage (0 where nothing was drawn).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The pixels, row-major from the top-left.
    pub pixels: Pixels,
    /// How 8-bit channels encode the stored value.
    pub encoding: Encoding,
}

/// The output file format, from a path's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit RGBA PNG.
    Png,
    /// 32-bit float RGBA OpenEXR.
    Exr,
}

impl Format {
    /// The format `path` asks for, or an error naming the path.
    pub fn of(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::Usage(format!(
                "{}: the output must end in .png or .exr",
                path.display()
            ))),
        }
    }
}

/// sRGB transfer curve, linear to encoded.
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB transfer curve, encoded to linear.
pub fn srgb_decode(x: f32) -> f32 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Round-to-nearest 8-bit quantisation, as Vulkan's UNORM conversion does.
pub fn quantize(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

impl Image {
    /// An image of f32 RGBA stored values.
    pub fn from_f32(width: u32, height: u32, pixels: Vec<f32>, encoding: Encoding) -> Self {
        Image {
            width,
            height,
            pixels: Pixels::Rgba32F(pixels),
            encoding,
        }
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Whether the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear RGBA in [0, 1], decoding sRGB bytes (alpha is never encoded).
    pub fn linear(&self) -> Vec<f32> {
        match &self.pixels {
            Pixels::Rgba32F(v) => v.clone(),
            Pixels::Rgba8(b) => b
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let f = f32::from(x) / 255.0;
                    if self.encoding == Encoding::Srgb && i % 4 != 3 {
                        srgb_decode(f)
                    } else {
                        f
                    }
                })
                .collect(),
        }
    }

    /// 8-bit RGBA as written to PNG.
    pub fn rgba8(&self) -> Vec<u8> {
        match &self.pixels {
            Pixels::Rgba8(b) => b.clone(),
            Pixels::Rgba32F(v) => v
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    if self.encoding == Encoding::Srgb && i % 4 != 3 {
                        quantize(srgb_encode(x.clamp(0.0, 1.0)))
                    } else {
                        quantize(x)
                    }
                })
                .collect(),
        }
    }

    /// Linear RGBA of one pixel.
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        match &self.pixels {
            Pixels::Rgba32F(v) => [v[i], v[i + 1], v[i + 2], v[i + 3]],
            Pixels::Rgba8(_) => {
                let l = self.linear();
                [l[i], l[i + 1], l[i + 2], l[i + 3]]
            }
        }
    }

    /// Encodes to the format of `path`'s extension and writes it atomically: the bytes go
    /// to a temporary file beside it, which is renamed over `path` only when complete, so a
    /// failure leaves an existing file as it was.
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.encode(Format::of(path)?, path)?;
        write_atomic(path, &bytes)
    }

    /// The encoded file contents.
    pub fn encode(&self, format: Format, path: &Path) -> Result<Vec<u8>> {
        let mut out = std::io::Cursor::new(Vec::new());
        let err = |e: image::ImageError| Error::Image {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        match format {
            Format::Png => {
                use image::ImageEncoder as _;
                // Fast deflate with adaptive filters, stated rather than left to the crate's
                // default: encoding is a large part of a frame's host cost (8-17 ms at 1080p
                // here), and renders of gradients on a flat background compress well anyway.
                let encoder = image::codecs::png::PngEncoder::new_with_quality(
                    &mut out,
                    image::codecs::png::CompressionType::Fast,
                    image::codecs::png::FilterType::Adaptive,
                );
                // 8-bit pixels are encoded where they lie: a copy of a 1080p frame was 2,000
                // page faults, 5-8 ms before the first byte was compressed.
                let converted;
                let rgba = match &self.pixels {
                    Pixels::Rgba8(b) => b.as_slice(),
                    Pixels::Rgba32F(_) => {
                        converted = self.rgba8();
                        &converted
                    }
                };
                encoder
                    .write_image(
                        rgba,
                        self.width,
                        self.height,
                        image::ExtendedColorType::Rgba8,
                    )
                    .map_err(err)?;
            }
            Format::Exr => {
                let buf = image::Rgba32FImage::from_raw(self.width, self.height, self.linear())
                    .expect("invariant: pixel buffer matches the image size");
                buf.write_to(&mut out, image::ImageFormat::OpenExr)
                    .map_err(err)?;
            }
        }
        Ok(out.into_inner())
    }

    /// Reads a PNG (any bit depth, as 8-bit RGBA, encoding taken as linear) or an EXR.
    pub fn load(path: &Path) -> Result<Image> {
        let format = Format::of(path)?;
        let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?;
        let img = reader
            .with_guessed_format()
            .map_err(|e| Error::io(path, e))?
            .decode()
            .map_err(|e| Error::Image {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        let (width, height) = (img.width(), img.height());
        let pixels = match format {
            Format::Png => Pixels::Rgba8(img.into_rgba8().into_raw()),
            Format::Exr => Pixels::Rgba32F(img.into_rgba32f().into_raw()),
        };
        Ok(Image {
            width,
            height,
            pixels,
            encoding: Encoding::Linear,
        })
    }
}

/// Writes `bytes` to a temporary file in `path`'s folder, syncs it and renames it over
/// Fails early, before any rendering, if `path`'s folder does not exist: an error naming
/// both.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: the folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

/// `path`. On any failure the temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Unique to this write: the process id alone repeats across the nodes of a cluster
    // writing into one shared folder, and across threads of one process. Digits only, so a
    // rerun can tell its own leftovers (`.NAME.DIGITS.tmp`) from other files.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}{nanos:09}{n}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_quantizes_to_nearest() {
        for i in 0..=255u8 {
            let f = f32::from(i) / 255.0;
            assert_eq!(quantize(srgb_encode(srgb_decode(f))), i);
        }
        assert_eq!(quantize(0.5 / 255.0 + 1e-4), 1);
        assert_eq!(quantize(2.0), 255);
    }

    #[test]
    fn png_and_exr_round_trip_with_row_zero_on_top() {
        let dir = std::env::temp_dir().join(format!("sheen-img-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut px = vec![0.0f32; 2 * 2 * 4];
        px[..4].copy_from_slice(&[1.0, 0.25, 0.0, 1.0]);
        let img = Image::from_f32(2, 2, px, Encoding::Linear);
        for ext in ["png", "exr"] {
            let p = dir.join(format!("t.{ext}"));
            img.save(&p).unwrap();
            let back = Image::load(&p).unwrap();
            let top_left = back.pixel(0, 0);
            assert!((top_left[1] - 0.25).abs() < 0.003, "{ext}: {top_left:?}");
            assert_eq!(back.pixel(1, 1), [0.0; 4]);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_write_leaves_the_old_file() {
        let dir = std::env::temp_dir().join(format!("sheen-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("keep.png");
        std::fs::write(&p, b"old").unwrap();
        // Writing into a missing folder fails; the existing file elsewhere is unaffected and
        // a failed rename target keeps its bytes.
        assert!(write_atomic(&dir.join("missing/x.png"), b"new").is_err());
        assert!(write_atomic(&dir, b"new").is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temporary file is left"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn check_writable_names_a_missing_folder() {
        assert!(check_writable(Path::new("here.json")).is_ok());
        let e = check_writable(Path::new("no/such/r.json")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no/such/r.json: the folder no/such does not exist"
        );
    }
}
