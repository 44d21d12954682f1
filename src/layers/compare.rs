//! Comparing one layer of two renders (`sheen compare A B --layer LAYER`).
//!
//! Value layers (`depth`, `distance`, `normal`, `position`) are compared where both hold a
//! surface: max abs error, RMSE over the channels, and the error relative to the second
//! file's value (vector lengths for normals and positions). A pixel drawn in one and
//! background in the other has no error to measure and is counted instead. Background is
//! what [`super::files`] and the backends write there: a non-finite or non-positive
//! `depth`/`distance` (a PNG's 0 reads as `+inf`), an all-zero normal or position, or any
//! non-finite channel. Id layers are compared for equality: the count of pixels whose ids
//! differ. Both counts are a layer comparison's `mismatch`.

#![forbid(unsafe_code)]

use super::{Layer, LayerData, LayerImage};
pub use crate::scene::LayerThresholds;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The comparison of one layer of two images.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerComparison {
    /// The layer compared.
    pub layer: Layer,
    /// Pixels in each image.
    pub pixels: usize,
    /// Pixels that disagree on what is there: ids that differ (id layers), or a surface in
    /// one and background in the other (value layers).
    pub mismatch: usize,
    /// `mismatch / pixels`.
    pub mismatch_fraction: f64,
    /// Value layers: the errors where both hold a surface.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<ValueStats>,
}

/// The errors of a value layer over the pixels where both images hold a surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValueStats {
    /// Pixels compared.
    pub compared: usize,
    /// The largest absolute difference of any channel.
    pub max_abs: f64,
    /// Root mean square difference over every channel compared.
    pub rmse: f64,
    /// The largest `|a - b| / |b|` (vector lengths), over pixels with `|b| > 0`.
    pub max_rel: f64,
    /// The mean of the same.
    pub mean_rel: f64,
}

/// The outcome of [`LayerComparison::check`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayerVerdict {
    /// Whether every limit holds.
    pub pass: bool,
    /// One message per failed limit: which, the measured value and the limit.
    pub failures: Vec<String>,
}

impl LayerVerdict {
    /// The one line CI logs show.
    pub fn line(&self) -> String {
        if self.pass {
            "pass".to_string()
        } else {
            format!("FAIL: {}", self.failures.join("; "))
        }
    }
}

/// Compares `a` with `b`: the same layer, the same size.
pub fn compare_layers(a: &LayerImage, b: &LayerImage) -> Result<LayerComparison> {
    if a.layer != b.layer {
        return Err(Error::Usage(format!(
            "cannot compare the {} layer with the {} layer",
            a.layer.name(),
            b.layer.name()
        )));
    }
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Usage(format!(
            "the {} layers differ in size: {}x{} and {}x{}",
            a.layer.name(),
            a.width,
            a.height,
            b.width,
            b.height
        )));
    }
    let pixels = a.width as usize * a.height as usize;
    let n = a.channels();
    let (mismatch, values) = match (&a.data, &b.data) {
        (LayerData::U32(x), LayerData::U32(y)) => {
            let differ = x
                .chunks_exact(n)
                .zip(y.chunks_exact(n))
                .filter(|(p, q)| p != q)
                .count();
            (differ, None)
        }
        (LayerData::F32(x), LayerData::F32(y)) => {
            let (mut compared, mut mismatch) = (0usize, 0usize);
            let (mut max_abs, mut sq) = (0f64, 0f64);
            let (mut max_rel, mut rel_sum, mut rel_n) = (0f64, 0f64, 0usize);
            for (p, q) in x.chunks_exact(n).zip(y.chunks_exact(n)) {
                match (is_background(a.layer, p), is_background(a.layer, q)) {
                    (true, true) => continue,
                    (false, false) => {}
                    _ => {
                        mismatch += 1;
                        continue;
                    }
                }
                compared += 1;
                let (mut diff2, mut len2) = (0f64, 0f64);
                for (&u, &v) in p.iter().zip(q) {
                    let d = f64::from(u) - f64::from(v);
                    max_abs = max_abs.max(d.abs());
                    sq += d * d;
                    diff2 += d * d;
                    len2 += f64::from(v) * f64::from(v);
                }
                if len2 > 0.0 {
                    let r = (diff2 / len2).sqrt();
                    max_rel = max_rel.max(r);
                    rel_sum += r;
                    rel_n += 1;
                }
            }
            let stats = ValueStats {
                compared,
                max_abs,
                rmse: if compared == 0 {
                    0.0
                } else {
                    (sq / (compared * n) as f64).sqrt()
                },
                max_rel,
                mean_rel: if rel_n == 0 {
                    0.0
                } else {
                    rel_sum / rel_n as f64
                },
            };
            (mismatch, Some(stats))
        }
        _ => {
            return Err(Error::Usage(format!(
                "the {} layers hold different value types",
                a.layer.name()
            )))
        }
    };
    Ok(LayerComparison {
        layer: a.layer,
        pixels,
        mismatch,
        mismatch_fraction: if pixels == 0 {
            0.0
        } else {
            mismatch as f64 / pixels as f64
        },
        values,
    })
}

/// Whether the values `p` of one pixel of `layer` are the background's (see the module
/// docs).
fn is_background(layer: Layer, p: &[f32]) -> bool {
    if p.iter().any(|c| !c.is_finite()) {
        return true;
    }
    match layer {
        Layer::Depth | Layer::Distance => p[0] <= 0.0,
        _ => p.iter().all(|&c| c == 0.0),
    }
}

impl LayerComparison {
    /// The one line `sheen compare --layer` prints.
    pub fn line(&self, reference: &str) -> String {
        let name = self.layer.name();
        match &self.values {
            Some(v) => format!(
                "{name} vs {reference}: max_abs {:.6} rmse {:.6} max_rel {:.6} mean_rel {:.6} over {} px | background in one only {} px ({:.4}%)",
                v.max_abs,
                v.rmse,
                v.max_rel,
                v.mean_rel,
                v.compared,
                self.mismatch,
                100.0 * self.mismatch_fraction
            ),
            None => format!(
                "{name} vs {reference}: ids differ at {} of {} px ({:.4}%)",
                self.mismatch,
                self.pixels,
                100.0 * self.mismatch_fraction
            ),
        }
    }

    /// The limits of `t` this comparison misses, one message each: which, the measured
    /// value, the limit and by how much; the mismatch limit named `mismatch_name` (the
    /// flag, or the scene key). As everywhere, `max_mismatch` is 0 where another limit is
    /// set. Value limits on an id layer are not looked at here ([`Self::check`] refuses
    /// them).
    pub fn failures(&self, t: &LayerThresholds, mismatch_name: &str) -> Vec<String> {
        let mut failures = Vec::new();
        if let Some(v) = &self.values {
            for (name, measured, limit) in [
                ("max_abs", v.max_abs, t.max_abs),
                ("rmse", v.rmse, t.max_rmse),
                ("max_rel", v.max_rel, t.max_rel),
            ] {
                if let Some(limit) = limit {
                    if measured.is_nan() || measured > limit {
                        failures.push(format!(
                            "{name} {measured:.3e} exceeds {limit} by {:.3e}",
                            measured - limit
                        ));
                    }
                }
            }
        }
        if t.any() {
            let limit = t.max_mismatch.unwrap_or(0);
            if self.mismatch > limit {
                let what = if self.values.is_some() {
                    "background in one only at"
                } else {
                    "ids differ at"
                };
                failures.push(format!(
                    "{what} {} px exceeds {mismatch_name} {limit} by {}",
                    self.mismatch,
                    self.mismatch - limit
                ));
            }
        }
        failures
    }

    /// Checks the limits of `t`; a value limit on an id layer is an error naming it.
    pub fn check(&self, t: &LayerThresholds) -> Result<LayerVerdict> {
        if self.values.is_none() {
            for (flag, set) in [
                ("--max-abs", t.max_abs.is_some()),
                ("--max-rmse", t.max_rmse.is_some()),
                ("--max-rel", t.max_rel.is_some()),
            ] {
                if set {
                    return Err(Error::Usage(format!(
                        "{flag}: the {} layer holds ids; use --max-mismatch N",
                        self.layer.name()
                    )));
                }
            }
        }
        let failures = self.failures(t, "--max-mismatch");
        Ok(LayerVerdict {
            pass: failures.is_empty(),
            failures,
        })
    }
}

/// What `sheen compare A B --layer LAYER` finds: the comparison and the verdict where
/// limits were given.
#[derive(Clone, Debug)]
pub struct LayerFileCheck {
    /// The comparison, `b` the reference.
    pub comparison: LayerComparison,
    /// Under the limits, where any was set.
    pub verdict: Option<LayerVerdict>,
    /// The JSON `--report` writes.
    pub json: serde_json::Value,
}

/// Compares `layer` of the files `a` and `b` (EXR channels or layer PNGs, `depth_scale` PNG
/// counts per unit) under `limits`, as `sheen compare --layer` does.
pub fn check_layer_files(
    a: &std::path::Path,
    b: &std::path::Path,
    layer: Layer,
    depth_scale: f64,
    limits: &LayerThresholds,
) -> Result<LayerFileCheck> {
    let load = |p: &std::path::Path| super::files::load_layer(p, layer, depth_scale);
    let (la, lb) = (load(a)?, load(b)?);
    let comparison = compare_layers(&la, &lb)?;
    let verdict = if limits.any() {
        Some(comparison.check(limits)?)
    } else {
        None
    };
    let json = serde_json::json!({ "a": a, "b": b, "layer": comparison, "verdict": verdict });
    Ok(LayerFileCheck {
        comparison,
        verdict,
        json,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth(v: Vec<f32>) -> LayerImage {
        LayerImage {
            layer: Layer::Depth,
            width: v.len() as u32,
            height: 1,
            data: LayerData::F32(v),
        }
    }

    #[test]
    fn depth_errors_are_over_pixels_with_a_surface_in_both() {
        let inf = f32::INFINITY;
        let a = depth(vec![4.0, 2.0, inf, inf, 3.0]);
        let b = depth(vec![4.0, 2.5, inf, 1.0, inf]);
        let c = compare_layers(&a, &b).unwrap();
        let v = c.values.as_ref().unwrap();
        assert_eq!((v.compared, c.mismatch), (2, 2));
        assert_eq!(v.max_abs, 0.5);
        assert!((v.rmse - (0.25f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((v.max_rel - 0.2).abs() < 1e-12);
        let verdict = c
            .check(&LayerThresholds {
                max_abs: Some(1.0),
                ..Default::default()
            })
            .unwrap();
        assert!(!verdict.pass, "the mismatch fails at the default of 0");
        assert!(
            verdict.line().contains("background in one only at 2 px"),
            "{}",
            verdict.line()
        );
        let verdict = c
            .check(&LayerThresholds {
                max_abs: Some(0.4),
                max_mismatch: Some(2),
                ..Default::default()
            })
            .unwrap();
        assert_eq!(
            verdict.failures,
            ["max_abs 5.000e-1 exceeds 0.4 by 1.000e-1"]
        );
    }

    #[test]
    fn layer_files_are_read_compared_and_judged() {
        let dir = std::env::temp_dir().join(format!("sheen-layer-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
        let write = |p: &std::path::Path, v: Vec<f32>| {
            let bytes = super::super::files::encode_layer_exr(&depth(v)).unwrap();
            std::fs::write(p, bytes).unwrap();
        };
        write(&a, vec![1.0, 2.0, 3.0, f32::INFINITY]);
        write(&b, vec![1.0, 2.0, 3.3, f32::INFINITY]);
        let none = LayerThresholds::default();
        let c = check_layer_files(&a, &b, Layer::Depth, 1000.0, &none).unwrap();
        assert!(c.verdict.is_none());
        assert!((c.comparison.values.as_ref().unwrap().max_rel - 0.3 / 3.3).abs() < 1e-6);
        let strict = LayerThresholds {
            max_rel: Some(0.05),
            ..LayerThresholds::default()
        };
        let c = check_layer_files(&a, &b, Layer::Depth, 1000.0, &strict).unwrap();
        assert!(!c.verdict.as_ref().unwrap().pass);
        assert_eq!(c.json["layer"]["layer"], "depth");
        // A layer the files do not hold is an error, not a pass.
        assert!(check_layer_files(&a, &b, Layer::Normal, 1000.0, &none).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn ids_count_the_pixels_that_differ() {
        let ids = |v: Vec<u32>| LayerImage {
            layer: Layer::ObjectId,
            width: 2,
            height: 2,
            data: LayerData::U32(v),
        };
        let c = compare_layers(&ids(vec![0, 1, 2, 2]), &ids(vec![0, 1, 1, 0])).unwrap();
        assert_eq!((c.mismatch, c.mismatch_fraction), (2, 0.5));
        let t = LayerThresholds {
            max_mismatch: Some(2),
            ..Default::default()
        };
        assert!(c.check(&t).unwrap().pass);
        let e = c
            .check(&LayerThresholds {
                max_abs: Some(0.0),
                ..Default::default()
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("--max-abs") && e.contains("object_id"), "{e}");
        assert!(compare_layers(&ids(vec![0; 4]), &depth(vec![1.0; 4])).is_err());
    }
}
