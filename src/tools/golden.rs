//! Golden-image testing: thresholds, verdicts, failure artifacts and blessing.
//!
//! A comparison passes when every threshold that is set holds. Thresholds are in the style
//! of the tools CI users know: absolute and RMS error on linear values, PSNR, and FLIP (mean
//! and a percentile, as wgpu's image tests do), optionally ignoring silhouette pixels, with a
//! position tolerance in the spirit of the Vulkan CTS: a pixel passes if a pixel of the other
//! image within `tolerance_px` (Chebyshev distance) matches it.
//!
//! Output layers have goldens of their own ([`check_layer_golden`]): one file per layer,
//! compared by [`crate::layers::compare`]'s measures under a scene's `[test.layers.LAYER]`
//! limits, with failures named by those keys.

#![forbid(unsafe_code)]

use crate::compare::interior_mask;
use crate::image::{write_atomic, Format, Image};
use crate::layers::compare::{compare_layers, LayerComparison, LayerThresholds};
use crate::layers::files::{
    decode_png, encode_layer_exr, encode_png, load_layer, DEFAULT_DEPTH_SCALE,
};
use crate::layers::{Layer, LayerData, LayerImage};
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
    /// Pixels covered in one image only, over every pixel.
    #[serde(default)]
    pub coverage_mismatch: usize,
    /// Of those, the ones in the expected image's interior (its 3x3 neighbourhood covered
    /// there): pixels the render leaves empty where the golden has surface all around.
    #[serde(default)]
    pub coverage_mismatch_interior: usize,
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
                "pass: max_abs {:.6} rmse {:.6} psnr {psnr} dB over {} px, coverage mismatch {} px ({} in the interior)",
                m.max_abs, m.rmse, m.pixels, m.coverage_mismatch, m.coverage_mismatch_interior
            )
        } else {
            format!("FAIL: {}", self.failures.join("; "))
        }
    }
}

/// Compares `actual` with `expected` under `t`. `ignore_edges` leaves out the pixels that
/// are not interior to the expected image ([`interior_mask`]): the choice is made on the
/// golden alone, so a pixel the render leaves empty where the golden has surface all round
/// is compared, and fails by its error, rather than dropping out.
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
    let interior = interior_mask(&e, expected.width, expected.height);
    let counted: Vec<bool> = if t.ignore_edges {
        interior.clone()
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
    for (i, inside) in interior.iter().enumerate() {
        if (a[i * 4 + 3] > 0.0) != (e[i * 4 + 3] > 0.0) {
            m.coverage_mismatch += 1;
            m.coverage_mismatch_interior += usize::from(*inside);
        }
    }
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

/// What `sheen compare A B` finds for colour: the metrics, the verdict where limits were
/// given, and the artifacts written for a failing verdict.
#[derive(Clone, Debug)]
pub struct FileCheck {
    /// The metrics, `b` the reference.
    pub comparison: crate::compare::Comparison,
    /// Under the limits, where there were any.
    pub verdict: Option<Verdict>,
    /// `NAME-actual.png`, `-expected.png` and `-diff.png` of a failure.
    pub artifacts: Vec<PathBuf>,
    /// The JSON `--report` writes.
    pub json: serde_json::Value,
}

impl FileCheck {
    /// Whether the verdict, if any, failed.
    pub fn failed(&self) -> bool {
        self.verdict.as_ref().is_some_and(|v| !v.pass)
    }
}

/// Compares the images at `a` and `b` (`b` the reference) as `sheen compare` does: the
/// metrics; the verdict under `limits` where given; a heatmap of the difference at `diff`
/// where asked; and, for a failing verdict, the three artifacts in `artifacts`.
pub fn check_files(
    a: &Path,
    b: &Path,
    limits: Option<&Thresholds>,
    diff: Option<&Path>,
    artifacts: &Path,
) -> Result<FileCheck> {
    let (ia, ib) = (Image::load(a)?, Image::load(b)?);
    let comparison = crate::compare::compare(&ia, &ib)?;
    let verdict = limits.map(|t| evaluate(&ia, &ib, t)).transpose()?;
    if let Some(d) = diff {
        crate::heatmap::heatmap_with_legend(&ia, &ib)?.save(d)?;
    }
    let json = crate::compare::comparison_json(a, b, &comparison, verdict.as_ref());
    let mut check = FileCheck {
        comparison,
        verdict,
        artifacts: Vec::new(),
        json,
    };
    if check.failed() {
        let name = a
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "image".into());
        check.artifacts = write_artifacts(artifacts, &name, &ia, &ib)?;
    }
    Ok(check)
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

/// `--flip-percentile P:T`: fail if the P-th percentile of FLIP exceeds T; `[P, T]`, or an
/// error naming the value (P is 0 to 100).
pub fn parse_flip_percentile(s: &str) -> Result<[f64; 2]> {
    let bad = || {
        Error::Usage(format!(
            "--flip-percentile {s:?}: expected P:T, e.g. 99:0.1"
        ))
    };
    let (p, t) = s.split_once(':').ok_or_else(bad)?;
    let (p, t): (f64, f64) = (
        p.trim().parse().map_err(|_| bad())?,
        t.trim().parse().map_err(|_| bad())?,
    );
    if !(0.0..=100.0).contains(&p) {
        return Err(bad());
    }
    Ok([p, t])
}

/// Which goldens blessing writes (`sheen test --bless [MODE]`, `SHEEN_BLESS`).
///
/// | golden | `Off` | `Missing` | `Changed` | `MissingAndChanged` (bare `--bless`) | `All` |
/// |---|---|---|---|---|---|
/// | absent | missing | written | missing | written | written |
/// | failing | fail | fail | rewritten | rewritten | rewritten |
/// | passing | pass | pass | pass | pass | rewritten |
///
/// Layer goldens (`NAME.LAYER.exr`) follow the same mode; a rewritten layer golden is EXR.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BlessMode {
    /// Write nothing: a missing golden fails, a failing one writes artifacts.
    #[default]
    Off,
    /// Write only goldens that are absent.
    Missing,
    /// Rewrite only goldens that exist and fail; never create one.
    Changed,
    /// Write absent goldens and rewrite failing ones: the bare `--bless` and `SHEEN_BLESS=1`.
    MissingAndChanged,
    /// Rewrite every golden, passing or not, and write the absent ones.
    All,
}

impl BlessMode {
    /// The mode a word names: `missing`, `changed`, `all`; `1`, `true` or `bless` for
    /// [`BlessMode::MissingAndChanged`]; `0`, `false`, `off` or nothing for
    /// [`BlessMode::Off`] (case-insensitive). `None` for any other word.
    pub fn parse(word: &str) -> Option<Self> {
        match word.trim().to_ascii_lowercase().as_str() {
            "missing" => Some(Self::Missing),
            "changed" => Some(Self::Changed),
            "all" => Some(Self::All),
            "1" | "true" | "bless" => Some(Self::MissingAndChanged),
            "" | "0" | "false" | "off" => Some(Self::Off),
            _ => None,
        }
    }

    /// The mode `SHEEN_BLESS` names ([`BlessMode::parse`]); unset or any other word is
    /// [`BlessMode::Off`], as it always was.
    pub fn from_env() -> Self {
        std::env::var("SHEEN_BLESS")
            .ok()
            .and_then(|v| Self::parse(&v))
            .unwrap_or(Self::Off)
    }

    /// The stronger of two modes asked for (a flag and the environment): `Off` yields to
    /// the other; two different non-`Off` modes give their union.
    pub fn or(self, other: Self) -> Self {
        use BlessMode::*;
        match (self, other) {
            (Off, m) | (m, Off) => m,
            (All, _) | (_, All) => All,
            (a, b) if a == b => a,
            _ => MissingAndChanged,
        }
    }

    /// Whether any golden may be written.
    pub fn is_on(self) -> bool {
        self != Self::Off
    }

    /// Whether an absent golden is written.
    pub fn writes_missing(self) -> bool {
        matches!(self, Self::Missing | Self::MissingAndChanged | Self::All)
    }

    /// Whether an existing golden that fails is rewritten.
    pub fn rewrites_failing(self) -> bool {
        matches!(self, Self::Changed | Self::MissingAndChanged | Self::All)
    }

    /// Whether an existing golden that passes is rewritten.
    pub fn rewrites_passing(self) -> bool {
        self == Self::All
    }

    /// A byte naming the mode in a shard's case hash: `0` off and `1` for the bare mode, as
    /// the boolean was, so manifests written before modes existed still match.
    pub fn hash_byte(self) -> u8 {
        match self {
            Self::Off => 0,
            Self::MissingAndChanged => 1,
            Self::Missing => 2,
            Self::Changed => 3,
            Self::All => 4,
        }
    }
}

impl From<bool> for BlessMode {
    /// `true` is the bare `--bless` ([`BlessMode::MissingAndChanged`]), `false` is `Off`.
    fn from(bless: bool) -> Self {
        if bless {
            Self::MissingAndChanged
        } else {
            Self::Off
        }
    }
}

/// Whether blessing is on: `SHEEN_BLESS` names a mode other than off (see
/// [`BlessMode::from_env`]).
pub fn bless_from_env() -> bool {
    BlessMode::from_env().is_on()
}

/// What happened to one golden comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum Outcome {
    /// Within the thresholds.
    Pass(Verdict),
    /// Outside them; artifacts were written.
    Fail(Verdict, Vec<PathBuf>),
    /// The golden was (re)written: `None` for a new one, else the verdict against the old
    /// one (failing, or passing under [`BlessMode::All`]).
    Blessed(Option<Verdict>),
    /// The golden is missing and blessing is off.
    Missing,
}

/// Compares `actual` with the golden at `golden` (PNG or EXR by extension). Blessing
/// (`bless`: a [`BlessMode`], or `true` for the bare mode) (re)writes the goldens its mode
/// covers instead; a failure it does not cover writes the three artifacts into `artifacts`.
pub fn check_golden(
    actual: &Image,
    golden: &Path,
    t: &Thresholds,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
) -> Result<Outcome> {
    let bless: BlessMode = bless.into();
    Format::of(golden)?;
    if !golden.exists() {
        if bless.writes_missing() {
            actual.save(golden)?;
            return Ok(Outcome::Blessed(None));
        }
        return Ok(Outcome::Missing);
    }
    let expected = Image::load(golden)?;
    let v = evaluate(actual, &expected, t)?;
    if v.pass && !bless.rewrites_passing() {
        return Ok(Outcome::Pass(v));
    }
    if bless.rewrites_failing() {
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

/// The failures of the layer comparison `c` under `t`, one message per limit missed, named
/// by the `[test.layers.LAYER]` keys: which, the measured value, the limit and by how much.
/// As [`LayerComparison::check`] has it, `max_mismatch` is 0 where another limit is set.
pub fn layer_failures(c: &LayerComparison, t: &LayerThresholds) -> Vec<String> {
    c.failures(t, "max_mismatch")
}

/// Compares the layer `actual` with `expected` under `t`: the comparison (none when the
/// sizes differ) and the failures, empty on a pass.
pub fn evaluate_layer(
    actual: &LayerImage,
    expected: &LayerImage,
    t: &LayerThresholds,
) -> Result<(Option<LayerComparison>, Vec<String>)> {
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Ok((
            None,
            vec![format!(
                "size {}x{} differs from the golden's {}x{}",
                actual.width, actual.height, expected.width, expected.height
            )],
        ));
    }
    let c = compare_layers(actual, expected)?;
    let failures = layer_failures(&c, t);
    Ok((Some(c), failures))
}

/// One layer's golden check in a case of `sheen test`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct LayerCheck {
    /// The layer checked.
    pub layer: Layer,
    /// Its golden: the file compared with, or the one blessing wrote.
    pub golden: PathBuf,
    /// What happened.
    pub outcome: LayerOutcome,
}

/// What happened to one layer's golden comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum LayerOutcome {
    /// Within the limits.
    Pass(LayerComparison),
    /// Outside them; artifacts were written.
    Fail {
        /// One message per limit missed.
        failures: Vec<String>,
        /// The measures; `None` when the sizes differ.
        comparison: Option<LayerComparison>,
        /// The artifacts written.
        artifacts: Vec<PathBuf>,
    },
    /// The golden was (re)written as EXR.
    Blessed {
        /// The failures that made it rewrite (empty where it passed and
        /// [`BlessMode::All`] rewrote it anyway); `None` for a new golden.
        failures: Option<Vec<String>>,
        /// The PNG golden that failed, which the new EXR now takes precedence over.
        superseded: Option<PathBuf>,
    },
    /// The golden is missing and blessing is off.
    Missing,
}

impl LayerCheck {
    /// Whether the layer counts as passed (blessing counts as passed).
    pub fn passed(&self) -> bool {
        matches!(
            self.outcome,
            LayerOutcome::Pass(_) | LayerOutcome::Blessed { .. }
        )
    }

    /// Whether its golden was (re)written.
    pub fn blessed(&self) -> bool {
        matches!(self.outcome, LayerOutcome::Blessed { .. })
    }

    /// The layer's part of a case's line, led by the layer's name.
    pub fn line(&self) -> String {
        let name = self.layer.name();
        let golden = self.golden.display();
        match &self.outcome {
            LayerOutcome::Pass(c) => match &c.values {
                Some(v) => format!(
                    "{name} pass: max_abs {:.3e} rmse {:.3e} max_rel {:.3e} over {} px, background in one only at {} px",
                    v.max_abs, v.rmse, v.max_rel, v.compared, c.mismatch
                ),
                None => format!("{name} pass: ids differ at {} of {} px", c.mismatch, c.pixels),
            },
            LayerOutcome::Fail {
                failures,
                artifacts,
                ..
            } => {
                let names: Vec<String> = artifacts.iter().map(|f| f.display().to_string()).collect();
                format!(
                    "{name} FAIL: {} (artifacts: {})",
                    failures.join("; "),
                    names.join(", ")
                )
            }
            LayerOutcome::Blessed {
                failures: None,
                ..
            } => format!("{name} blessed: wrote new golden {golden}"),
            LayerOutcome::Blessed {
                failures: Some(f),
                superseded,
            } => {
                let over = superseded.as_ref().map_or(String::new(), |p| {
                    format!(", which now takes precedence over {}", p.display())
                });
                if f.is_empty() {
                    format!("{name} blessed: rewrote {golden}{over} (pass)")
                } else {
                    format!("{name} blessed: rewrote {golden}{over} (FAIL: {})", f.join("; "))
                }
            }
            LayerOutcome::Missing => format!(
                "{name} FAIL: golden {golden} is missing (run with --bless to write it)"
            ),
        }
    }
}

/// Compares the layer `actual` with the golden at `golden`: an EXR of the layer's channels,
/// or a layer PNG (read at [`DEFAULT_DEPTH_SCALE`]). Against a PNG the actual layer is
/// compared as that PNG would hold it, as colour is rendered in its golden's format, so a
/// render that has not changed matches it exactly. Blessing (`bless`, as in [`check_golden`])
/// writes the goldens its mode covers as EXR (lossless: `golden` with the extension `.exr`)
/// instead; a failure it does not cover writes `STEM-actual.exr`,
/// `STEM-expected.exr` and, for depth and distance, `STEM-diff.png` into `artifacts`
/// (`STEM` is the golden's file stem, `NAME.LAYER`).
pub fn check_layer_golden(
    actual: &LayerImage,
    golden: &Path,
    t: &LayerThresholds,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
) -> Result<LayerCheck> {
    let bless: BlessMode = bless.into();
    let format = Format::of(golden)?;
    let layer = actual.layer;
    let done = |golden: &Path, outcome| {
        Ok(LayerCheck {
            layer,
            golden: golden.to_path_buf(),
            outcome,
        })
    };
    let exr = golden.with_extension("exr");
    if !golden.exists() {
        if bless.writes_missing() {
            write_atomic(&exr, &encode_layer_exr(actual)?)?;
            return done(
                &exr,
                LayerOutcome::Blessed {
                    failures: None,
                    superseded: None,
                },
            );
        }
        return done(golden, LayerOutcome::Missing);
    }
    let expected = load_layer(golden, layer, DEFAULT_DEPTH_SCALE)?;
    let as_png;
    let compared = match format {
        Format::Exr => actual,
        Format::Png => {
            let named = |e: Error| match e {
                Error::Usage(message) => Error::Image {
                    path: golden.to_path_buf(),
                    message,
                },
                e => e,
            };
            let bytes = encode_png(actual, DEFAULT_DEPTH_SCALE).map_err(named)?;
            as_png = decode_png(&bytes, layer, DEFAULT_DEPTH_SCALE).map_err(named)?;
            &as_png
        }
    };
    let (comparison, failures) = evaluate_layer(compared, &expected, t)?;
    if failures.is_empty() && !bless.rewrites_passing() {
        let c = comparison
            .expect("invariant: only a size difference leaves no comparison, and it fails");
        return done(golden, LayerOutcome::Pass(c));
    }
    if bless.rewrites_failing() {
        write_atomic(&exr, &encode_layer_exr(actual)?)?;
        let superseded = (exr != golden).then(|| golden.to_path_buf());
        return done(
            &exr,
            LayerOutcome::Blessed {
                failures: Some(failures),
                superseded,
            },
        );
    }
    let stem = golden.file_stem().map_or_else(
        || layer.name().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let files = write_layer_artifacts(artifacts, &stem, compared, &expected)?;
    done(
        golden,
        LayerOutcome::Fail {
            failures,
            comparison,
            artifacts: files,
        },
    )
}

/// Writes `STEM-actual.exr`, `STEM-expected.exr` and, for depth and distance of one size,
/// `STEM-diff.png` (see [`relative_error_heatmap`]) into `dir`, and returns their paths.
/// Every file is encoded before any is written.
pub fn write_layer_artifacts(
    dir: &Path,
    stem: &str,
    actual: &LayerImage,
    expected: &LayerImage,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut files = vec![
        (
            dir.join(format!("{stem}-actual.exr")),
            encode_layer_exr(actual)?,
        ),
        (
            dir.join(format!("{stem}-expected.exr")),
            encode_layer_exr(expected)?,
        ),
    ];
    if let Some(map) = relative_error_heatmap(actual, expected)? {
        let path = dir.join(format!("{stem}-diff.png"));
        let bytes = map.encode(Format::Png, &path)?;
        files.push((path, bytes));
    }
    for (path, bytes) in &files {
        write_atomic(path, bytes)?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// For a `depth` or `distance` layer pair of one size, the heatmap of `|a - e| / e` in
/// [`crate::heatmap`]'s style and legend (black at 0 to white at the largest error); a
/// pixel drawn in one and background in the other is white too, as the largest error. `None`
/// for other layers, whose relative error is not one number a pixel.
pub fn relative_error_heatmap(a: &LayerImage, e: &LayerImage) -> Result<Option<Image>> {
    if !matches!(a.layer, Layer::Depth | Layer::Distance)
        || a.layer != e.layer
        || (a.width, a.height) != (e.width, e.height)
    {
        return Ok(None);
    }
    let (LayerData::F32(x), LayerData::F32(y)) = (&a.data, &e.data) else {
        return Ok(None);
    };
    // Background as `crate::layers::compare` has it for depth: non-finite or non-positive.
    let surface = |d: f32| d.is_finite() && d > 0.0;
    let rel: Vec<Option<f32>> = x
        .iter()
        .zip(y)
        .map(|(&p, &q)| match (surface(p), surface(q)) {
            (true, true) => Some(((f64::from(p) - f64::from(q)).abs() / f64::from(q)) as f32),
            (false, false) => Some(0.0),
            _ => None,
        })
        .collect();
    let max = rel.iter().flatten().copied().fold(0.0f32, f32::max);
    let one_only = if max > 0.0 { max } else { 1.0 };
    let px: Vec<f32> = rel
        .iter()
        .flat_map(|r| {
            let v = r.unwrap_or(one_only);
            [v, v, v, 1.0]
        })
        .collect();
    let zeros = vec![0.0f32; px.len()];
    let enc = crate::scene::Encoding::Linear;
    let errors = Image::from_f32(a.width, a.height, px, enc);
    let none = Image::from_f32(a.width, a.height, zeros, enc);
    crate::heatmap::heatmap_with_legend(&errors, &none).map(Some)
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
    fn files_are_compared_judged_and_a_failure_leaves_its_artifacts() {
        let dir = std::env::temp_dir().join(format!("sheen-check-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.png"), dir.join("b.png"));
        img(4, 4, |x, _| [0.5 + 0.1 * f32::from(x == 0), 0.5, 0.5, 1.0])
            .save(&a)
            .unwrap();
        img(4, 4, |_, _| [0.5, 0.5, 0.5, 1.0]).save(&b).unwrap();
        let arts = dir.join("arts");
        // No limits: metrics only, nothing written.
        let c = check_files(&a, &b, None, None, &arts).unwrap();
        assert!(c.verdict.is_none() && c.artifacts.is_empty() && !c.failed());
        // Read back from 8-bit PNGs: the step between the two codes the values round to.
        let step = f64::from(crate::image::quantize(0.6) - crate::image::quantize(0.5)) / 255.0;
        assert!(
            (c.comparison.all.max_abs - step).abs() < 1e-6,
            "{:?}",
            c.comparison.all
        );
        assert_eq!(c.json["verdict"], serde_json::Value::Null);
        // A limit the 0.1 step breaks: a failed verdict, its three artifacts, and the diff.
        let t = Thresholds {
            max_abs: Some(0.05),
            ..Thresholds::default()
        };
        let diff = dir.join("diff.png");
        let c = check_files(&a, &b, Some(&t), Some(&diff), &arts).unwrap();
        assert!(c.failed(), "{:?}", c.verdict);
        assert_eq!(c.artifacts.len(), 3);
        assert!(c.artifacts.iter().all(|p| p.exists()) && diff.exists());
        // One that holds passes and writes no artifact.
        let t = Thresholds {
            max_abs: Some(0.2),
            ..Thresholds::default()
        };
        std::fs::remove_dir_all(&arts).unwrap();
        let c = check_files(&a, &b, Some(&t), None, &arts).unwrap();
        assert!(!c.failed() && c.artifacts.is_empty() && !arts.exists());
        std::fs::remove_dir_all(&dir).unwrap();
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
        assert_eq!(
            (
                v.measured.coverage_mismatch,
                v.measured.coverage_mismatch_interior
            ),
            (20, 0)
        );
    }

    #[test]
    fn ignore_edges_is_decided_on_the_golden_alone() {
        // The golden covers all of a 7x7 image in grey; its interior is the inner 5x5.
        let golden = img(7, 7, |_, _| [0.2, 0.2, 0.2, 1.0]);
        let t = Thresholds {
            max_abs: Some(1e-6),
            ignore_edges: true,
            ..Default::default()
        };
        // A render that leaves the centre pixel empty (background black): under the old
        // rule, interior to both images, the hole and its 8 neighbours dropped out and the
        // verdict passed; decided on the golden, the hole counts with its full error 0.2.
        let holed = img(7, 7, |x, y| {
            if (x, y) == (3, 3) {
                [0.0, 0.0, 0.0, 0.0]
            } else {
                [0.2, 0.2, 0.2, 1.0]
            }
        });
        let v = evaluate(&holed, &golden, &t).unwrap();
        assert!(!v.pass, "{v:?}");
        assert_eq!(v.measured.pixels, 25);
        assert!((v.measured.max_abs - 0.2).abs() < 1e-6, "{v:?}");
        let rmse = (0.04f64 / 25.0).sqrt();
        assert!((v.measured.rmse - rmse).abs() < 1e-7, "{v:?}");
        assert_eq!(
            (
                v.measured.coverage_mismatch,
                v.measured.coverage_mismatch_interior
            ),
            (1, 1)
        );
        // A render whose own rim is empty where the golden's is full: its rim is outside the
        // golden's interior, so the interior stays the golden's 5x5 and the verdict passes.
        let rimless = img(7, 7, |x, y| {
            if x == 0 || y == 0 || x == 6 || y == 6 {
                [0.0, 0.0, 0.0, 0.0]
            } else {
                [0.2, 0.2, 0.2, 1.0]
            }
        });
        let v = evaluate(&rimless, &golden, &t).unwrap();
        assert!(v.pass && v.measured.pixels == 25, "{v:?}");
        assert_eq!(v.measured.coverage_mismatch, 24);
        assert_eq!(v.measured.coverage_mismatch_interior, 0);
        // The other way round the golden's interior is 3x3 and the render's extra ring, which
        // the golden has as background, lies outside it.
        let v = evaluate(&golden, &rimless, &t).unwrap();
        assert!(v.pass && v.measured.pixels == 9, "{v:?}");
    }

    fn depth(w: u32, h: u32, v: Vec<f32>) -> LayerImage {
        LayerImage {
            layer: Layer::Depth,
            width: w,
            height: h,
            data: LayerData::F32(v),
        }
    }

    #[test]
    fn layer_failures_name_the_keys_and_agree_with_the_compare_check() {
        let inf = f32::INFINITY;
        let a = depth(5, 1, vec![4.0, 2.0, inf, inf, 3.0]);
        let b = depth(5, 1, vec![4.0, 2.5, inf, 1.0, inf]);
        let c = compare_layers(&a, &b).unwrap();
        let limits = [
            LayerThresholds::default(),
            LayerThresholds {
                max_rel: Some(0.3),
                max_mismatch: Some(2),
                ..Default::default()
            },
            LayerThresholds {
                max_rel: Some(0.1),
                max_mismatch: Some(2),
                ..Default::default()
            },
            LayerThresholds {
                max_abs: Some(1.0),
                ..Default::default()
            },
            LayerThresholds {
                max_rmse: Some(0.1),
                max_mismatch: Some(1),
                ..Default::default()
            },
        ];
        for t in &limits {
            let f = layer_failures(&c, t);
            assert_eq!(f.is_empty(), c.check(t).unwrap().pass, "{t:?}: {f:?}");
        }
        assert_eq!(
            layer_failures(&c, &limits[2]),
            ["max_rel 2.000e-1 exceeds 0.1 by 1.000e-1"]
        );
        assert_eq!(
            layer_failures(&c, &limits[3]),
            ["background in one only at 2 px exceeds max_mismatch 0 by 2"]
        );
        let ids = |v: Vec<u32>| LayerImage {
            layer: Layer::ObjectId,
            width: 2,
            height: 1,
            data: LayerData::U32(v),
        };
        let c = compare_layers(&ids(vec![1, 2]), &ids(vec![1, 1])).unwrap();
        let t = LayerThresholds {
            max_mismatch: Some(0),
            ..Default::default()
        };
        assert_eq!(
            layer_failures(&c, &t),
            ["ids differ at 1 px exceeds max_mismatch 0 by 1"]
        );
        let (none, f) = evaluate_layer(&depth(2, 1, vec![1.0; 2]), &a, &t).unwrap();
        assert!(none.is_none() && f[0].contains("size 2x1 differs"), "{f:?}");
    }

    #[test]
    fn a_layer_golden_is_blessed_then_passes_and_fails_with_its_artifacts() {
        let dir = std::env::temp_dir().join(format!("sheen-layer-golden-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (golden, art) = (dir.join("case.depth.exr"), dir.join("art"));
        let inf = f32::INFINITY;
        let actual = depth(3, 2, vec![2.0, 2.5, inf, 3.0, 3.5, 4.0]);
        let t = LayerThresholds {
            max_rel: Some(1e-4),
            ..Default::default()
        };
        let check =
            |a: &LayerImage, g: &Path, bless| check_layer_golden(a, g, &t, bless, &art).unwrap();
        assert_eq!(
            check(&actual, &golden, false).outcome,
            LayerOutcome::Missing
        );
        let blessed = check(&actual, &golden, true);
        assert!(blessed.passed() && blessed.blessed(), "{blessed:?}");
        assert!(blessed
            .line()
            .starts_with("depth blessed: wrote new golden"));
        let pass = check(&actual, &golden, false);
        assert!(matches!(pass.outcome, LayerOutcome::Pass(_)), "{pass:?}");
        let mut moved = actual.clone();
        if let LayerData::F32(v) = &mut moved.data {
            v[4] = 3.6;
        }
        let fail = check(&moved, &golden, false);
        assert!(!fail.passed(), "{fail:?}");
        let line = fail.line();
        assert!(
            line.starts_with("depth FAIL: max_rel 2.857e-2 exceeds 0.0001 by"),
            "{line}"
        );
        for f in [
            "case.depth-actual.exr",
            "case.depth-expected.exr",
            "case.depth-diff.png",
        ] {
            assert!(art.join(f).exists() && line.contains(f), "{f}: {line}");
        }
        let back = load_layer(&art.join("case.depth-actual.exr"), Layer::Depth, 1000.0).unwrap();
        assert_eq!(back, moved);

        // A PNG golden: compared as the PNG holds the actual layer, so an unchanged render
        // matches it; blessing a failure writes the EXR beside it.
        std::fs::remove_file(&golden).unwrap();
        let png = dir.join("case.depth.png");
        std::fs::write(&png, encode_png(&actual, DEFAULT_DEPTH_SCALE).unwrap()).unwrap();
        assert!(check(&actual, &png, false).passed());
        let rewrote = check(&moved, &png, true);
        assert_eq!(rewrote.golden, golden);
        assert!(
            rewrote.line().contains("which now takes precedence over"),
            "{}",
            rewrote.line()
        );
        assert!(golden.exists() && check(&moved, &golden, false).passed());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_relative_error_heatmap_is_for_depth_and_distance_only() {
        let inf = f32::INFINITY;
        let a = depth(40, 1, [vec![2.0, 2.2, inf], vec![1.0; 37]].concat());
        let e = depth(40, 1, [vec![2.0, 2.0, 1.0], vec![1.0; 37]].concat());
        let map = relative_error_heatmap(&a, &e).unwrap().unwrap();
        // The largest error (0.1, and the pixel drawn in one only) is white, none is black.
        assert_eq!(map.pixel(0, 0), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(map.pixel(1, 0), [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(map.pixel(2, 0), [1.0, 1.0, 1.0, 1.0]);
        let ids = LayerImage {
            layer: Layer::ObjectId,
            width: 1,
            height: 1,
            data: LayerData::U32(vec![1]),
        };
        assert!(relative_error_heatmap(&ids, &ids).unwrap().is_none());
    }

    /// Every mode against an absent, a passing and a failing golden, for colour and for a
    /// layer: which are written, and what each outcome says.
    #[test]
    fn each_bless_mode_writes_exactly_the_goldens_it_covers() {
        use BlessMode::*;
        let dir = std::env::temp_dir().join(format!("sheen-bless-modes-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let art = dir.join("art");
        // As PNG holds them, so that what is written reads back the same.
        let grey = |v: f32, name: &str| {
            let p = dir.join(name);
            img(4, 4, move |_, _| [v, v, v, 1.0]).save(&p).unwrap();
            Image::load(&p).unwrap()
        };
        let (actual, other) = (grey(0.5, "actual.png"), grey(0.9, "other.png"));
        let t = Thresholds {
            max_abs: Some(0.01),
            ..Default::default()
        };
        let lt = LayerThresholds {
            max_rel: Some(1e-4),
            ..Default::default()
        };
        let (la, lo) = (depth(2, 1, vec![2.0, 3.0]), depth(2, 1, vec![4.0, 5.0]));
        // (mode, absent written, failing rewritten, passing rewritten)
        let table = [
            (Off, false, false, false),
            (Missing, true, false, false),
            (Changed, false, true, false),
            (MissingAndChanged, true, true, false),
            (All, true, true, true),
        ];
        for (mode, absent, failing, passing) in table {
            for (state, golden_image, golden_layer, written) in [
                ("absent", None, None, absent),
                ("failing", Some(&other), Some(&lo), failing),
                ("passing", Some(&actual), Some(&la), passing),
            ] {
                let what = format!("{mode:?} on a {state} golden");
                let g = dir.join(format!("{mode:?}-{state}.png"));
                let lg = dir.join(format!("{mode:?}-{state}.depth.exr"));
                let _ = (std::fs::remove_file(&g), std::fs::remove_file(&lg));
                if let (Some(i), Some(l)) = (golden_image, golden_layer) {
                    i.save(&g).unwrap();
                    write_atomic(&lg, &encode_layer_exr(l).unwrap()).unwrap();
                }
                let o = check_golden(&actual, &g, &t, mode, &art).unwrap();
                assert_eq!(matches!(o, Outcome::Blessed(_)), written, "{what}: {o:?}");
                let l = check_layer_golden(&la, &lg, &lt, mode, &art).unwrap();
                assert_eq!(l.blessed(), written, "{what}: {l:?}");
                // Whatever was written now holds the actual render; what was not is as it was.
                let now = g.exists().then(|| Image::load(&g).unwrap());
                let expected = if written { Some(&actual) } else { golden_image };
                assert_eq!(
                    now.as_ref().map(|i| &i.pixels),
                    expected.map(|i| &i.pixels),
                    "{what}"
                );
                let layer_now = lg
                    .exists()
                    .then(|| load_layer(&lg, Layer::Depth, 1.0).unwrap());
                let expected = if written { Some(&la) } else { golden_layer };
                assert_eq!(layer_now.as_ref(), expected, "{what}");
                let expected_outcome = match (state, written) {
                    ("absent", true) => "Blessed(None)",
                    ("absent", false) => "Missing",
                    (_, true) => "Blessed(Some",
                    ("failing", false) => "Fail",
                    _ => "Pass",
                };
                assert!(
                    format!("{o:?}").starts_with(expected_outcome),
                    "{what}: {o:?}"
                );
                assert_eq!(l.passed(), state == "passing" || written, "{what}: {l:?}");
            }
        }
        // A passing layer rewritten under `All` says so without a failure.
        let lg = dir.join("all-pass.depth.exr");
        write_atomic(&lg, &encode_layer_exr(&la).unwrap()).unwrap();
        let l = check_layer_golden(&la, &lg, &lt, All, &art).unwrap();
        assert!(l.line().ends_with("(pass)"), "{}", l.line());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bless_words_parse_and_combine() {
        use BlessMode::*;
        for (w, m) in [
            ("missing", Some(Missing)),
            ("Changed", Some(Changed)),
            ("all", Some(All)),
            ("1", Some(MissingAndChanged)),
            ("true", Some(MissingAndChanged)),
            ("0", Some(Off)),
            ("", Some(Off)),
            ("everything", None),
        ] {
            assert_eq!(BlessMode::parse(w), m, "{w:?}");
        }
        assert_eq!(BlessMode::from(true), MissingAndChanged);
        assert_eq!(Off.or(Changed), Changed);
        assert_eq!(Missing.or(Changed), MissingAndChanged);
        assert_eq!(Changed.or(All), All);
        assert_eq!((Off.hash_byte(), MissingAndChanged.hash_byte()), (0, 1));
    }

    #[test]
    fn flip_percentiles_parse_or_name_the_value() {
        assert_eq!(parse_flip_percentile("99:0.1").unwrap(), [99.0, 0.1]);
        for bad in ["99", "101:0.1", "x:1"] {
            let e = parse_flip_percentile(bad).unwrap_err().to_string();
            assert!(e.contains("expected P:T"), "{e}");
        }
    }
}
