//! Golden-image testing: thresholds, verdicts, failure artifacts and blessing.
//!
//! A comparison passes when every threshold that is set holds. Thresholds are in the style
//! of the tools CI users know: absolute and RMS error on linear values, PSNR, and FLIP (mean
//! and a percentile, as wgpu's image tests do), optionally ignoring silhouette pixels, with a
//! position tolerance in the spirit of the Vulkan CTS: a pixel passes if a pixel of the other
//! image within `tolerance_px` (Chebyshev distance) matches it.

#![forbid(unsafe_code)]

use crate::compare::interior_mask;
use crate::image::{Format, Image};
pub use crate::scene::Thresholds;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What was measured, over the pixels that count.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Measured {
    /// Pixels compared.
    pub pixels: usize,
    /// Largest absolute channel error (after the position tolerance).
    pub max_abs: f64,
    /// RMS of the per-pixel error (after the position tolerance).
    pub rmse: f64,
    /// `10 log10(1 / mse)`; `None` for identical images.
    pub psnr_db: Option<f64>,
    /// Mean FLIP, when a FLIP threshold was asked for.
    pub flip_mean: Option<f64>,
    /// The asked FLIP percentile, when asked for.
    pub flip_percentile: Option<f64>,
}

/// A verdict: pass, or the thresholds that failed and by how much.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Verdict {
    /// Whether every threshold holds.
    pub pass: bool,
    /// One message per failed threshold: which, the measured value and the limit.
    pub failures: Vec<String>,
    /// The measurements.
    pub measured: Measured,
}

impl Verdict {
    /// The one line CI logs show.
    pub fn line(&self) -> String {
        let m = &self.measured;
        let psnr = m.psnr_db.map_or("inf".to_string(), |p| format!("{p:.2}"));
        if self.pass {
            format!(
                "pass: max_abs {:.6} rmse {:.6} psnr {psnr} dB over {} px",
                m.max_abs, m.rmse, m.pixels
            )
        } else {
            format!("FAIL: {}", self.failures.join("; "))
        }
    }
}

/// Compares `actual` with `expected` under `t`.
pub fn evaluate(actual: &Image, expected: &Image, t: &Thresholds) -> Result<Verdict> {
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Ok(Verdict {
            pass: false,
            failures: vec![format!(
                "size {}x{} differs from the golden's {}x{}",
                actual.width, actual.height, expected.width, expected.height
            )],
            measured: Measured::default(),
        });
    }
    let (a, e) = (actual.linear(), expected.linear());
    let (w, h) = (actual.width as i64, actual.height as i64);
    let counted: Vec<bool> = if t.ignore_edges {
        let (ia, ie) = (
            interior_mask(&a, actual.width, actual.height),
            interior_mask(&e, expected.width, expected.height),
        );
        ia.iter().zip(&ie).map(|(x, y)| *x && *y).collect()
    } else {
        vec![true; (w * h) as usize]
    };
    let r = i64::from(t.tolerance_px);
    let px_err = |x: i64, y: i64, qx: i64, qy: i64| -> (f64, f64) {
        let (i, j) = (((y * w + x) * 4) as usize, ((qy * w + qx) * 4) as usize);
        let mut max = 0.0f64;
        let mut sq = 0.0f64;
        for c in 0..3 {
            let d = f64::from(a[i + c]) - f64::from(e[j + c]);
            max = max.max(d.abs());
            sq += d * d;
        }
        (max, sq)
    };
    let mut m = Measured::default();
    let mut sum_sq = 0.0;
    for y in 0..h {
        for x in 0..w {
            if !counted[(y * w + x) as usize] {
                continue;
            }
            // The best match within the tolerance window (the pixel itself when r = 0).
            let mut best = (f64::INFINITY, f64::INFINITY);
            for qy in (y - r).max(0)..=(y + r).min(h - 1) {
                for qx in (x - r).max(0)..=(x + r).min(w - 1) {
                    let e = px_err(x, y, qx, qy);
                    if e.0 < best.0 {
                        best = e;
                    }
                }
            }
            m.pixels += 1;
            m.max_abs = m.max_abs.max(best.0);
            sum_sq += best.1;
        }
    }
    let mse = if m.pixels == 0 {
        0.0
    } else {
        sum_sq / (3 * m.pixels) as f64
    };
    m.rmse = mse.sqrt();
    m.psnr_db = (mse > 0.0).then(|| 10.0 * (1.0 / mse).log10());
    if t.flip_mean.is_some() || t.flip_percentile.is_some() {
        let flip = crate::flip::flip_map(expected, actual)?;
        let mut values: Vec<f64> = flip
            .iter()
            .zip(&counted)
            .filter(|(_, c)| **c)
            .map(|(f, _)| f64::from(*f))
            .collect();
        m.flip_mean = Some(if values.is_empty() {
            0.0
        } else {
            values.iter().sum::<f64>() / values.len() as f64
        });
        if let Some([p, _]) = t.flip_percentile {
            values.sort_by(f64::total_cmp);
            let rank = ((p / 100.0).clamp(0.0, 1.0) * (values.len().saturating_sub(1)) as f64)
                .round() as usize;
            m.flip_percentile = Some(values.get(rank).copied().unwrap_or(0.0));
        }
    }
    let mut failures = Vec::new();
    let mut over = |name: &str, value: f64, limit: f64| {
        if value > limit {
            failures.push(format!(
                "{name} {value:.6} exceeds {limit} by {:.6}",
                value - limit
            ));
        }
    };
    if let Some(l) = t.max_abs {
        over("max_abs", m.max_abs, l);
    }
    if let Some(l) = t.max_rmse {
        over("rmse", m.rmse, l);
    }
    if let (Some(l), Some(v)) = (t.flip_mean, m.flip_mean) {
        over("flip_mean", v, l);
    }
    if let (Some([p, l]), Some(v)) = (t.flip_percentile, m.flip_percentile) {
        over(&format!("flip p{p}"), v, l);
    }
    if let Some(l) = t.min_psnr {
        let v = m.psnr_db.unwrap_or(f64::INFINITY);
        if v < l {
            failures.push(format!("psnr {v:.3} dB is below {l} dB by {:.3} dB", l - v));
        }
    }
    Ok(Verdict {
        pass: failures.is_empty(),
        failures,
        measured: m,
    })
}

/// Writes `NAME-actual.png`, `NAME-expected.png` and `NAME-diff.png` (a heatmap with a
/// legend) into `dir`, and returns their paths.
pub fn write_artifacts(
    dir: &Path,
    name: &str,
    actual: &Image,
    expected: &Image,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let paths = [
        dir.join(format!("{name}-actual.png")),
        dir.join(format!("{name}-expected.png")),
        dir.join(format!("{name}-diff.png")),
    ];
    actual.save(&paths[0])?;
    expected.save(&paths[1])?;
    if (actual.width, actual.height) == (expected.width, expected.height) {
        crate::heatmap::heatmap_with_legend(actual, expected)?.save(&paths[2])?;
        Ok(paths.to_vec())
    } else {
        Ok(paths[..2].to_vec())
    }
}

/// Whether blessing is on: `SHEEN_BLESS=1`.
pub fn bless_from_env() -> bool {
    std::env::var("SHEEN_BLESS").is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
}

/// What happened to one golden comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum Outcome {
    /// Within the thresholds.
    Pass(Verdict),
    /// Outside them; artifacts were written.
    Fail(Verdict, Vec<PathBuf>),
    /// The golden was missing or changed and was (re)written.
    Blessed(Option<Verdict>),
    /// The golden is missing and blessing is off.
    Missing,
}

/// Compares `actual` with the golden at `golden` (PNG or EXR by extension). With `bless`,
/// a missing or failing golden is (re)written instead; otherwise a failure writes the three
/// artifacts into `artifacts`.
pub fn check_golden(
    actual: &Image,
    golden: &Path,
    t: &Thresholds,
    bless: bool,
    artifacts: &Path,
) -> Result<Outcome> {
    Format::of(golden)?;
    if !golden.exists() {
        if bless {
            actual.save(golden)?;
            return Ok(Outcome::Blessed(None));
        }
        return Ok(Outcome::Missing);
    }
    let expected = Image::load(golden)?;
    let v = evaluate(actual, &expected, t)?;
    if v.pass {
        return Ok(Outcome::Pass(v));
    }
    if bless {
        actual.save(golden)?;
        return Ok(Outcome::Blessed(Some(v)));
    }
    let name = golden
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    let files = write_artifacts(artifacts, &name, actual, &expected)?;
    Ok(Outcome::Fail(v, files))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Encoding;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Image {
        let mut px = Vec::new();
        for y in 0..h {
            for x in 0..w {
                px.extend_from_slice(&f(x, y));
            }
        }
        Image::from_f32(w, h, px, Encoding::Linear)
    }

    #[test]
    fn thresholds_just_inside_pass_and_just_outside_fail() {
        let a = img(8, 8, |_, _| [0.5, 0.5, 0.5, 1.0]);
        let b = img(8, 8, |x, y| {
            if (x, y) == (3, 3) {
                [0.6, 0.5, 0.5, 1.0]
            } else {
                [0.5, 0.5, 0.5, 1.0]
            }
        });
        let d = 0.6f32 - 0.5f32;
        let err = f64::from(d);
        let pass = evaluate(
            &b,
            &a,
            &Thresholds {
                max_abs: Some(err + 1e-9),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(pass.pass, "{pass:?}");
        let fail = evaluate(
            &b,
            &a,
            &Thresholds {
                max_abs: Some(err - 1e-9),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            !fail.pass && fail.failures[0].starts_with("max_abs"),
            "{fail:?}"
        );
        let rmse = (err * err / (3.0 * 64.0)).sqrt();
        let passes = |t: Thresholds| evaluate(&b, &a, &t).unwrap().pass;
        assert!(passes(Thresholds {
            max_rmse: Some(rmse * 1.0001),
            ..Default::default()
        }));
        assert!(!passes(Thresholds {
            max_rmse: Some(rmse * 0.9999),
            ..Default::default()
        }));
        let psnr = 10.0 * (1.0 / (rmse * rmse)).log10();
        assert!(passes(Thresholds {
            min_psnr: Some(psnr - 1e-6),
            ..Default::default()
        }));
        assert!(!passes(Thresholds {
            min_psnr: Some(psnr + 1e-6),
            ..Default::default()
        }));
    }

    #[test]
    fn position_tolerance_forgives_a_one_pixel_shift() {
        // A vertical edge at x = 4 in one image and x = 5 in the other.
        let a = img(10, 6, |x, _| {
            if x < 4 {
                [1.0, 1.0, 1.0, 1.0]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            }
        });
        let b = img(10, 6, |x, _| {
            if x < 5 {
                [1.0, 1.0, 1.0, 1.0]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            }
        });
        let strict = Thresholds {
            max_abs: Some(0.01),
            ..Default::default()
        };
        assert!(!evaluate(&a, &b, &strict).unwrap().pass);
        assert!(
            evaluate(
                &a,
                &b,
                &Thresholds {
                    tolerance_px: 1,
                    ..strict
                }
            )
            .unwrap()
            .pass
        );
    }

    #[test]
    fn ignore_edges_leaves_out_silhouettes() {
        // Coverage differs on the border ring only.
        let a = img(6, 6, |_, _| [0.2, 0.2, 0.2, 1.0]);
        let b = img(6, 6, |x, y| {
            if x == 0 || y == 0 || x == 5 || y == 5 {
                [0.9, 0.0, 0.0, 0.0]
            } else {
                [0.2, 0.2, 0.2, 1.0]
            }
        });
        let t = Thresholds {
            max_abs: Some(1e-6),
            ..Default::default()
        };
        assert!(!evaluate(&a, &b, &t).unwrap().pass);
        let v = evaluate(
            &a,
            &b,
            &Thresholds {
                ignore_edges: true,
                ..t
            },
        )
        .unwrap();
        assert!(v.pass && v.measured.pixels == 4, "{v:?}");
    }
}
