//! `[test]`: golden-image thresholds for `sheen test` (see `crate::golden`).

use serde::{Deserialize, Serialize};

/// Pass/fail thresholds; `None` means "not checked". Also the `[test]` table of a scene.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Thresholds {
    /// Largest absolute error of any channel allowed.
    pub max_abs: Option<f64>,
    /// Largest RMSE allowed.
    pub max_rmse: Option<f64>,
    /// Smallest PSNR (dB) allowed.
    pub min_psnr: Option<f64>,
    /// Largest mean FLIP allowed.
    pub flip_mean: Option<f64>,
    /// `[P, T]`: the P-th percentile of FLIP must be at most T.
    pub flip_percentile: Option<[f64; 2]>,
    /// Leave out pixels that are not interior (3x3 neighbourhood covered) in both images.
    pub ignore_edges: bool,
    /// A pixel passes if a pixel of the other image within this many pixels matches.
    pub tolerance_px: u32,
}
