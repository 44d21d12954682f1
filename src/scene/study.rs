//! The optional `[study]` table: which axes `sheen study` sweeps, and over what ranges.
//!
//! Every key has a default, so an empty `[study]` (or none) sweeps the full grid:
//! the three techniques, subdivisions doubling from 8 to 128, distributed-light samples
//! 1 to 256 (by factors of 4), and MSAA 1 and 4.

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
    /// Timed frames per point; the median is reported (1 ..= 1000).
    pub frames: u32,
    /// Untimed frames before them (0 ..= 100).
    pub warmup: u32,
    /// Ground truth supersampling: `ss x ss` samples per pixel (1 ..= 64).
    pub ss: u32,
    /// The summary's target: the cheapest point per technique reaching this PSNR (dB).
    pub target_psnr_db: f64,
    /// The summary's budget: the smallest error per technique within this GPU time (ms).
    pub budget_ms: f64,
}

impl Default for Study {
    fn default() -> Self {
        Study {
            shading: Shading::ALL.to_vec(),
            subdivisions: vec![8, 16, 32, 64, 128],
            samples: vec![1, 4, 16, 64, 256],
            msaa: vec![1, 4],
            frames: 5,
            warmup: 2,
            ss: 4,
            target_psnr_db: 40.0,
            budget_ms: 1.0,
        }
    }
}

impl Study {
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
