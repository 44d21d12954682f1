//! The optional `[study]` table: which axes `sheen study` sweeps, and over what ranges.
//!
//! Every key has a default, so an empty `[study]` (or none) sweeps the full grid: the three
//! techniques, subdivisions doubling from 8 to 128, distributed-light samples 1 to 256 (by
//! factors of 4), MSAA 1 and 4, and for a scene with shadows shadow maps of 256 to 2048
//! texels, hard and pcf, timing 15 frames per point after 3 warm-up frames
//! (enough for a 96.5% interval of each median; see `tools::study::spread`).

use super::Shading;
use serde::{Deserialize, Serialize};

/// The `[study]` table.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Study {
    /// Techniques to sweep (applied to every object).
    pub shading: Vec<Shading>,
    /// Subdivisions of every built-in shape, coarse to fine (3 ..= 4096 each).
    pub subdivisions: Vec<u32>,
    /// Samples of every rect and tube light (1 ..= 65536 each); ignored without such lights.
    pub samples: Vec<u32>,
    /// MSAA sample counts (1, 2, 4 or 8 each, as the device supports).
    pub msaa: Vec<u32>,
    /// Filters of every map (`kd_texture`, `ks_texture`, `normal_texture`); ignored when no
    /// object has one.
    pub texture_filter: Vec<super::Filter>,
    /// Shadow map resolutions (`[shadows] resolution`, 1 ..= 65536 each); ignored when no
    /// light has shadows.
    pub shadow_resolution: Vec<u32>,
    /// Shadow map filters (`[shadows] filter`); ignored when no light has shadows.
    pub shadow_filter: Vec<super::ShadowFilter>,
    /// Timed frames per point; the median and its interval are reported (1 ..= 1000).
    pub frames: u32,
    /// Untimed frames before them (0 ..= 100).
    pub warmup: u32,
    /// Ground truth supersampling: `ss x ss` samples per pixel (1 ..= 64).
    pub ss: u32,
    /// The summary's target as a PSNR (dB), used for every metric when `target` is not given.
    pub target_psnr_db: f64,
    /// The summary's budget: the smallest error per technique within this GPU time (ms).
    pub budget_ms: f64,
    /// The error metric of the diagram's y axis, the Pareto front and the summary.
    pub metric: Metric,
    /// The summary's target in `metric`'s own unit (dB for the PSNRs); without it, the
    /// target follows from `target_psnr_db` (see [`Metric::default_target`]).
    pub target: Option<f64>,
}

/// An error metric of a study point against the ground truth.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// RMSE over all pixels and channels (silhouettes included).
    #[default]
    Rmse,
    /// RMSE over the ground truth's interior pixels (3x3 neighbourhood covered there): the
    /// shading error and the silhouette the approximation misses there.
    InteriorRmse,
    /// PSNR over all pixels, dB.
    Psnr,
    /// PSNR over interior pixels, dB.
    InteriorPsnr,
    /// Largest absolute difference of any channel.
    MaxAbs,
    /// Mean FLIP over all pixels.
    Flip,
    /// Mean FLIP over interior pixels.
    InteriorFlip,
}

impl Metric {
    /// Every metric, in the order `--metric all` draws them.
    pub const ALL: [Metric; 7] = [
        Metric::Rmse,
        Metric::InteriorRmse,
        Metric::Psnr,
        Metric::InteriorPsnr,
        Metric::MaxAbs,
        Metric::Flip,
        Metric::InteriorFlip,
    ];

    /// The name on the command line, in `[study]` and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "rmse",
            Metric::InteriorRmse => "interior_rmse",
            Metric::Psnr => "psnr",
            Metric::InteriorPsnr => "interior_psnr",
            Metric::MaxAbs => "max_abs",
            Metric::Flip => "flip",
            Metric::InteriorFlip => "interior_flip",
        }
    }

    /// The metric of a name.
    pub fn parse(s: &str) -> Option<Self> {
        Metric::ALL.into_iter().find(|m| m.name() == s)
    }

    /// PSNR grows as the image gets better; every other metric shrinks.
    pub fn higher_is_better(self) -> bool {
        matches!(self, Metric::Psnr | Metric::InteriorPsnr)
    }

    /// The target a PSNR in dB stands for in this metric: the PSNR itself, the RMSE of that
    /// PSNR (`10^(-dB/20)`) for RMSE and largest error, and for FLIP (whose scale is
    /// perceptual, not a signal ratio) 0.05 at 40 dB, scaled as the RMSE is.
    pub fn default_target(self, target_psnr_db: f64) -> f64 {
        let rmse = 10f64.powf(-target_psnr_db / 20.0);
        match self {
            Metric::Psnr | Metric::InteriorPsnr => target_psnr_db,
            Metric::Rmse | Metric::InteriorRmse | Metric::MaxAbs => rmse,
            Metric::Flip | Metric::InteriorFlip => 0.05 * rmse / 0.01,
        }
    }
}

impl Default for Study {
    fn default() -> Self {
        Study {
            shading: Shading::ALL.to_vec(),
            subdivisions: vec![8, 16, 32, 64, 128],
            samples: vec![1, 4, 16, 64, 256],
            msaa: vec![1, 4],
            texture_filter: vec![
                super::Filter::Nearest,
                super::Filter::Bilinear,
                super::Filter::Trilinear,
            ],
            shadow_resolution: vec![256, 512, 1024, 2048],
            shadow_filter: vec![super::ShadowFilter::Hard, super::ShadowFilter::Pcf],
            frames: 15,
            warmup: 3,
            ss: 4,
            target_psnr_db: 40.0,
            budget_ms: 1.0,
            metric: Metric::Rmse,
            target: None,
        }
    }
}

impl Study {
    /// The summary's target in the study's metric.
    pub fn target_value(&self) -> f64 {
        self.target
            .unwrap_or_else(|| self.metric.default_target(self.target_psnr_db))
    }

    /// Range checks; the error is `(key, message)` naming the value.
    pub fn check(&self) -> Result<(), (String, String)> {
        let fail = |k: &str, m: String| Err((format!("study.{k}"), m));
        if self.shading.is_empty() {
            return fail("shading", "must list at least one technique".into());
        }
        for (key, list, lo, hi) in [
            ("subdivisions", &self.subdivisions, 3, 4096),
            ("samples", &self.samples, 1, super::validate::MAX_SAMPLES),
        ] {
            if list.is_empty() {
                return fail(key, "must list at least one value".into());
            }
            if let Some(v) = list.iter().find(|v| !(lo..=hi).contains(*v)) {
                return fail(key, format!("{v} is out of range {lo} ..= {hi}"));
            }
        }
        if self.msaa.is_empty() {
            return fail("msaa", "must list at least one value".into());
        }
        if let Some(v) = self.msaa.iter().find(|v| ![1, 2, 4, 8].contains(*v)) {
            return fail("msaa", format!("{v} is not 1, 2, 4 or 8"));
        }
        if self.texture_filter.is_empty() {
            return fail("texture_filter", "must list at least one filter".into());
        }
        if self.shadow_filter.is_empty() {
            return fail("shadow_filter", "must list at least one filter".into());
        }
        if self.shadow_resolution.is_empty() {
            return fail("shadow_resolution", "must list at least one value".into());
        }
        if let Some(v) = self
            .shadow_resolution
            .iter()
            .find(|v| !(1..=super::MAX_SHADOW_RESOLUTION).contains(*v))
        {
            return fail(
                "shadow_resolution",
                format!("{v} is out of range 1 ..= {}", super::MAX_SHADOW_RESOLUTION),
            );
        }
        if !(1..=1000).contains(&self.frames) {
            return fail(
                "frames",
                format!("{} is out of range 1 ..= 1000", self.frames),
            );
        }
        if self.warmup > 100 {
            return fail(
                "warmup",
                format!("{} is out of range 0 ..= 100", self.warmup),
            );
        }
        if !(1..=64).contains(&self.ss) {
            return fail("ss", format!("{} is out of range 1 ..= 64", self.ss));
        }
        if !(self.target_psnr_db.is_finite() && self.target_psnr_db > 0.0) {
            return fail(
                "target_psnr_db",
                format!("{} must be a positive number", self.target_psnr_db),
            );
        }
        if let Some(t) = self.target {
            if !(t.is_finite() && t >= 0.0) {
                return fail("target", format!("{t} must be a number >= 0"));
            }
        }
        if !(self.budget_ms.is_finite() && self.budget_ms > 0.0) {
            return fail(
                "budget_ms",
                format!("{} must be a positive number", self.budget_ms),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_bad_values_are_named() {
        assert!(Study::default().check().is_ok());
        let s = Study {
            subdivisions: vec![8, 2],
            ..Study::default()
        };
        assert_eq!(
            s.check().unwrap_err(),
            (
                "study.subdivisions".into(),
                "2 is out of range 3 ..= 4096".into()
            )
        );
        let s = Study {
            msaa: vec![3],
            ..Study::default()
        };
        assert_eq!(s.check().unwrap_err().0, "study.msaa");
    }
}
