//! Comparing two images: max abs error, mean abs error, RMSE and PSNR on linear values, and
//! mean FLIP ([`crate::flip`]) on what a display would show.
//!
//! Errors are over the RGB channels (alpha is coverage, not colour) of all pixels, and again
//! over the reference's interior: the pixels whose 3x3 neighbourhood the reference (the
//! second image: the ground truth, the golden) covers (alpha > 0). The approximation's own
//! coverage is not consulted, so a pixel it leaves empty there counts with its full error
//! (the background against the surface): a coarse tessellation's missing silhouette is
//! measured, not dropped, while the reference's own rim, where a rasterizer may
//! legitimately place a pixel on either side, stays out. Pixels covered in one image only
//! are counted beside the errors, over all pixels and over that interior.

#![forbid(unsafe_code)]

use crate::image::{Format, Image};
use crate::scene::Scene;
use crate::{Backend, Error, RenderOptions, Renderer, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::report::ErrorReport;
pub use crate::report::Stats;

/// What "interior" means, as the caches and shard manifests that hold measured errors are
/// keyed: a calibration or a shard's verdicts measured under another definition are
/// measured again rather than read as if they were comparable.
pub const INTERIOR_DEFINITION: &str = "interior: 3x3 neighbourhood covered in the reference";

/// The comparison of an image with its reference.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Comparison {
    /// Over every pixel.
    pub all: Stats,
    /// Over the reference's interior pixels ([`interior_mask`] of the reference), whatever
    /// the other image covers there.
    pub interior: Stats,
    /// Pixels covered in one image and not the other.
    pub coverage_mismatch: usize,
    /// Coverage mismatches at the reference's interior pixels: there the reference covers
    /// every pixel, so these are pixels the other image leaves empty.
    pub coverage_mismatch_interior: usize,
}

#[derive(Default)]
struct Acc {
    n: usize,
    max: f64,
    sq: f64,
    abs: f64,
    flip: f64,
}

impl Acc {
    fn add(&mut self, a: &[f32], b: &[f32], flip: f32) {
        self.n += 1;
        self.flip += f64::from(flip);
        for c in 0..3 {
            let d = f64::from(a[c]) - f64::from(b[c]);
            self.max = self.max.max(d.abs());
            self.sq += d * d;
            self.abs += d.abs();
        }
    }
    fn stats(&self) -> Stats {
        let mse = if self.n == 0 {
            0.0
        } else {
            self.sq / (3 * self.n) as f64
        };
        Stats {
            pixels: self.n,
            max_abs: self.max,
            rmse: mse.sqrt(),
            psnr_db: if mse > 0.0 {
                Some(10.0 * (1.0 / mse).log10())
            } else {
                None
            },
            mean_abs: if self.n == 0 {
                0.0
            } else {
                self.abs / (3 * self.n) as f64
            },
            flip_mean: if self.n == 0 {
                0.0
            } else {
                self.flip / self.n as f64
            },
        }
    }
}

/// Whether pixel `(x, y)` and its 8 neighbours are all covered.
pub fn interior_mask(img: &[f32], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    let covered = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && img[((y * w + x) * 4 + 3) as usize] > 0.0
    };
    let mut out = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            out[(y * w + x) as usize] =
                (-1..=1).all(|dy| (-1..=1).all(|dx| covered(x + dx, y + dy)));
        }
    }
    out
}

/// Compares `a` with the reference `b`, which must have the same size. `b` is FLIP's
/// reference too, and its coverage alone decides which pixels are interior.
pub fn compare(a: &Image, b: &Image) -> Result<Comparison> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Usage(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let (la, lb) = (a.linear(), b.linear());
    let interior_of_reference = interior_mask(&lb, b.width, b.height);
    let flip = crate::flip::flip_map(b, a)?;
    let (mut all, mut interior) = (Acc::default(), Acc::default());
    let (mut mismatch, mut mismatch_interior) = (0, 0);
    for i in 0..a.len() {
        let (pa, pb) = (&la[i * 4..i * 4 + 4], &lb[i * 4..i * 4 + 4]);
        all.add(pa, pb, flip[i]);
        if interior_of_reference[i] {
            interior.add(pa, pb, flip[i]);
        }
        if (pa[3] > 0.0) != (pb[3] > 0.0) {
            mismatch += 1;
            if interior_of_reference[i] {
                mismatch_interior += 1;
            }
        }
    }
    Ok(Comparison {
        all: all.stats(),
        interior: interior.stats(),
        coverage_mismatch: mismatch,
        coverage_mismatch_interior: mismatch_interior,
    })
}

/// A heatmap of the per-pixel largest channel error, scaled so the image's largest error is
/// white: black (0), red, yellow, white (max). Alpha is 1 everywhere.
pub fn heatmap(a: &Image, b: &Image) -> Result<Image> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Usage(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let (la, lb) = (a.linear(), b.linear());
    let err: Vec<f32> = la
        .chunks_exact(4)
        .zip(lb.chunks_exact(4))
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f32::max))
        .collect();
    let max = err.iter().copied().fold(0.0f32, f32::max);
    let mut px = Vec::with_capacity(err.len() * 4);
    for e in err {
        let t = if max > 0.0 { e / max } else { 0.0 };
        px.extend_from_slice(&[
            (t * 3.0).min(1.0),
            (t * 3.0 - 1.0).clamp(0.0, 1.0),
            (t * 3.0 - 2.0).clamp(0.0, 1.0),
            1.0,
        ]);
    }
    Ok(Image::from_f32(
        a.width,
        a.height,
        px,
        crate::scene::Encoding::Linear,
    ))
}

impl ErrorReport {
    /// The block for a comparison against `reference`.
    pub fn new(reference: &str, c: &Comparison) -> Self {
        ErrorReport {
            reference: reference.to_string(),
            rmse: c.all.rmse,
            max_abs: c.all.max_abs,
            psnr_db: c.all.psnr_db,
            mean_abs: c.all.mean_abs,
            flip_mean: c.all.flip_mean,
            interior: c.interior,
            coverage_mismatch: c.coverage_mismatch,
            coverage_mismatch_interior: c.coverage_mismatch_interior,
        }
    }
}

impl Comparison {
    /// The one line `sheen render --compare` and `sheen compare` print.
    pub fn line(&self, reference: &str) -> String {
        let psnr = |p: Option<f64>| p.map_or("inf".to_string(), |v| format!("{v:.2}"));
        let (a, i) = (&self.all, &self.interior);
        format!(
            "vs {reference}: all: max_abs {:.6} mean_abs {:.6} rmse {:.6} psnr {} dB flip {:.4} | interior ({} px): max_abs {:.6} mean_abs {:.6} rmse {:.6} psnr {} dB flip {:.4} | coverage mismatch {} px ({} in the interior)",
            a.max_abs,
            a.mean_abs,
            a.rmse,
            psnr(a.psnr_db),
            a.flip_mean,
            i.pixels,
            i.max_abs,
            i.mean_abs,
            i.rmse,
            psnr(i.psnr_db),
            i.flip_mean,
            self.coverage_mismatch,
            self.coverage_mismatch_interior
        )
    }
}

/// What `--compare REF` compares with: a backend rendered now, or an image file.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// `cpu` or `analytic`: the same scene rendered by that backend.
    Backend(Backend),
    /// Any other word: an image file (.png or .exr).
    File(PathBuf),
}

impl Reference {
    /// `cpu` and `analytic` name backends; anything else is a path.
    pub fn parse(s: &str) -> Self {
        match Backend::parse(s) {
            Some(b @ (Backend::Cpu | Backend::Analytic)) => Reference::Backend(b),
            _ => Reference::File(PathBuf::from(s)),
        }
    }

    /// The name the report gives the reference.
    pub fn name(&self) -> String {
        match self {
            Reference::Backend(b) => b.name().to_string(),
            Reference::File(p) => p.display().to_string(),
        }
    }

    /// The reference image for `scene`: rendered by the reference's backend with `options`
    /// otherwise unchanged (size, shading, supersampling), or loaded from the file.
    pub fn image(&self, options: &RenderOptions, scene: &Scene, format: Format) -> Result<Image> {
        match self {
            Reference::Backend(backend) => {
                // Colour is compared: the reference renders no layers.
                let options = RenderOptions {
                    backend: *backend,
                    layers: Some(Vec::new()),
                    ..options.clone()
                };
                Ok(Renderer::new(&options)?.render(scene, format)?.image)
            }
            Reference::File(path) => Image::load(path),
        }
    }
}

/// The JSON `sheen compare --report` writes: both paths (`b` the reference), both metric
/// blocks, the coverage mismatch over all pixels and over the interior, and the verdict of
/// the thresholds (a [`golden::Verdict`](crate::golden::Verdict)), if any were given. Any
/// serializable verdict is taken, so that this module, which `golden` builds on, does not
/// depend on `golden`.
pub fn comparison_json(
    a: &Path,
    b: &Path,
    c: &Comparison,
    verdict: Option<&impl Serialize>,
) -> serde_json::Value {
    serde_json::json!({
        "a": a, "b": b, "all": c.all, "interior": c.interior,
        "coverage_mismatch": c.coverage_mismatch,
        "coverage_mismatch_interior": c.coverage_mismatch_interior, "verdict": verdict,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Encoding;

    #[test]
    fn metrics_match_hand_computation() {
        // 3x3 image fully covered; one channel of the centre differs by 0.3.
        let a = [0.5f32, 0.5, 0.5, 1.0].repeat(9);
        let mut b = a.clone();
        b[4 * 4] += 0.3;
        let c = compare(
            &Image::from_f32(3, 3, a, Encoding::Linear),
            &Image::from_f32(3, 3, b, Encoding::Linear),
        )
        .unwrap();
        let mse = (0.3f64 * 0.3) / 27.0;
        assert!((c.all.max_abs - 0.3).abs() < 1e-6);
        assert!((c.all.rmse - mse.sqrt()).abs() < 1e-6);
        assert!((c.all.psnr_db.unwrap() - 10.0 * (1.0 / mse).log10()).abs() < 1e-4);
        // Only the centre has a fully covered 3x3 neighbourhood.
        assert_eq!(c.interior.pixels, 1);
        assert!((c.interior.rmse - (0.09f64 / 3.0).sqrt()).abs() < 1e-6);
        assert!((c.all.mean_abs - 0.3 / 27.0).abs() < 1e-7);
        assert!((c.interior.mean_abs - 0.1).abs() < 1e-7);
        assert!(c.all.flip_mean > 0.0 && c.interior.flip_mean > c.all.flip_mean);
        assert_eq!(c.coverage_mismatch, 0);
    }

    /// An 8x8 image covering the square `lo..=hi` in grey 0.6, background black elsewhere.
    fn square(lo: u32, hi: u32) -> Image {
        let mut px = Vec::new();
        for y in 0..8 {
            for x in 0..8 {
                let inside = (lo..=hi).contains(&x) && (lo..=hi).contains(&y);
                px.extend_from_slice(&if inside {
                    [0.6, 0.6, 0.6, 1.0]
                } else {
                    [0.0, 0.0, 0.0, 0.0]
                });
            }
        }
        Image::from_f32(8, 8, px, Encoding::Linear)
    }

    #[test]
    fn the_interior_is_the_references_and_what_the_other_leaves_empty_counts() {
        // The reference covers 6x6 (interior 4x4); the approximation falls one pixel short
        // all round, as a coarse silhouette does, covering just the reference's interior.
        // Interior to both images would be the approximation's inner 2x2 only.
        let (reference, short) = (square(1, 6), square(2, 5));
        let c = compare(&short, &reference).unwrap();
        assert_eq!(c.interior.pixels, 16);
        // The approximation covers the whole interior: no error there, nothing missing.
        assert_eq!((c.interior.max_abs, c.coverage_mismatch_interior), (0.0, 0));
        assert_eq!(c.coverage_mismatch, 36 - 16);
        // The other way round: the reference is the 4x4 square, interior 2x2; the larger
        // image's extra ring is outside it, counted in the all-pixel figures only.
        let c = compare(&reference, &short).unwrap();
        assert_eq!((c.interior.pixels, c.interior.max_abs), (4, 0.0));
        assert_eq!((c.coverage_mismatch, c.coverage_mismatch_interior), (20, 0));
        // One pixel short of the 4x4 again: against the 6x6 reference the approximation
        // leaves 16 - 4 = 12 interior pixels empty, each with its full error 0.6.
        let shorter = square(3, 4);
        let c = compare(&shorter, &reference).unwrap();
        assert_eq!(c.interior.pixels, 16);
        assert_eq!(c.coverage_mismatch_interior, 12);
        assert!((c.interior.max_abs - 0.6).abs() < 1e-6);
        let mse = 12.0 * 0.36 / 16.0;
        assert!((c.interior.rmse - f64::sqrt(mse)).abs() < 1e-6, "{c:?}");
        assert!((c.interior.mean_abs - 12.0 * 0.6 / 16.0).abs() < 1e-6);
        assert!(c.interior.flip_mean > 0.0);
        assert_eq!(c.coverage_mismatch, 36 - 4);
    }
}
