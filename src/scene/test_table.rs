//! `[test]`: golden-image thresholds for `sheen test` (see `crate::golden`).

use super::Layer;
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;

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
    /// Leave out pixels that are not interior to the expected image (its 3x3 neighbourhood
    /// covered there); a pixel the render leaves empty inside that interior is compared.
    pub ignore_edges: bool,
    /// A pixel passes if a pixel of the other image within this many pixels matches.
    pub tolerance_px: u32,
    /// `[test.layers.LAYER]`: the limits of each output layer's golden, for `sheen test`
    /// only (the keys above are colour's). A layer the scene's `output.layers` asks for
    /// without a table gets `crate::suite::default_layer_thresholds`. Left out of the
    /// serialized scene when empty, so that the content hash of a scene without layer
    /// tables is what it was before they existed.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub layers: BTreeMap<Layer, LayerThresholds>,
}

/// Pass/fail limits of a layer comparison; each unset one is not checked. Also a scene's
/// `[test.layers.LAYER]` table (`sheen test`), hence the serde attributes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LayerThresholds {
    /// Value layers: the largest allowed absolute difference (scene units for depth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs: Option<f64>,
    /// Value layers: the largest allowed RMSE.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_rmse: Option<f64>,
    /// Value layers: the largest allowed relative error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_rel: Option<f64>,
    /// The most pixels allowed to disagree (`crate::layers::compare::LayerComparison::mismatch`); 0 where any
    /// other limit is set, so that a surface missing from one image fails.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "pixel_count"
    )]
    pub max_mismatch: Option<usize>,
}

/// `max_mismatch` from a scene file: a negative count is refused with a message naming the
/// key, where serde's own would only say "expected usize".
fn pixel_count<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<usize>, D::Error> {
    let n = i64::deserialize(d)?;
    usize::try_from(n).map(Some).map_err(|_| {
        serde::de::Error::custom(format!("max_mismatch: {n} is not a pixel count (>= 0)"))
    })
}

impl LayerThresholds {
    /// Whether any limit is set.
    pub fn any(&self) -> bool {
        self.max_abs.is_some()
            || self.max_rmse.is_some()
            || self.max_rel.is_some()
            || self.max_mismatch.is_some()
    }
}
