//! The JSON report of `--report FILE` (spec section 5).

#![forbid(unsafe_code)]

use crate::compare::{Comparison, Stats};
use crate::gpu::PipelineInfo;
use serde::Serialize;

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    /// Instance and device creation (0 for the CPU backend).
    pub setup: f64,
    /// Pipeline creation.
    pub pipelines: f64,
    /// Buffer creation and upload through the staging buffer.
    pub upload: f64,
    /// GPU time of the draws, from timestamp queries; `null` without them.
    pub gpu: Option<f64>,
    /// Wall time of the draw submission (or the CPU rasterization).
    pub draw: f64,
    /// Copy to host memory and row conversion.
    pub readback: f64,
    /// Encoding and writing the image file.
    pub write: f64,
    /// Everything above, from the start of set-up to the file on disk.
    pub total: f64,
}

/// The `error` block: errors against a reference on linear values in [0, 1].
#[derive(Clone, Debug, Serialize)]
pub struct ErrorReport {
    /// The reference: an image path, `cpu` or `analytic`.
    pub reference: String,
    /// RMSE over all pixels and RGB channels.
    pub rmse: f64,
    /// Largest absolute difference over all pixels and RGB channels.
    pub max_abs: f64,
    /// PSNR in dB over all pixels (`null` when the images are identical).
    pub psnr_db: Option<f64>,
    /// The same over interior pixels (3x3 neighbourhood covered in both).
    pub interior: Stats,
    /// Pixels covered in one image only.
    pub coverage_mismatch: usize,
}

impl ErrorReport {
    /// The block for a comparison against `reference`.
    pub fn new(reference: &str, c: &Comparison) -> Self {
        ErrorReport {
            reference: reference.to_string(),
            rmse: c.all.rmse,
            max_abs: c.all.max_abs,
            psnr_db: c.all.psnr_db,
            interior: c.interior,
            coverage_mismatch: c.coverage_mismatch,
        }
    }
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The device's name (or the CPU reference).
    pub device: String,
    /// "gpu", "cpu" or "analytic".
    pub backend: &'static str,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Triangles drawn.
    pub triangles: usize,
    /// Timings in milliseconds.
    pub timings_ms: Timings,
    /// The pipelines built, with their specialization constants.
    pub pipelines: Vec<PipelineInfo>,
    /// Present when a comparison was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorReport>,
}
