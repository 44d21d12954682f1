//! The JSON report of `--report FILE` (spec section 5).

#![forbid(unsafe_code)]

use crate::compare::{Comparison, Stats};
use crate::gpu::{PipelineInfo, Plan, ResourceInfo};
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
    /// Mean absolute difference over all pixels and RGB channels (extension).
    pub mean_abs: f64,
    /// Mean FLIP over all pixels, the reference as FLIP's reference (extension).
    pub flip_mean: f64,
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
            mean_abs: c.all.mean_abs,
            flip_mean: c.all.flip_mean,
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
    /// GPU only: every resource created and what was left out.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub explain: Option<Explain>,
    /// Present when a comparison was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorReport>,
}

/// What the GPU made for a scene and what it left out (`--explain`).
#[derive(Clone, Debug, Serialize)]
pub struct Explain {
    /// Every buffer and image created.
    pub resources: Vec<ResourceInfo>,
    /// What the scene does not need, and why it was not made.
    pub left_out: Vec<String>,
    /// The persistent pipeline cache file and the bytes of it that were valid at start
    /// (`null` with `--no-cache`).
    pub pipeline_cache: Option<PipelineCacheInfo>,
}

/// The pipeline cache as the report shows it.
#[derive(Clone, Debug, Serialize)]
pub struct PipelineCacheInfo {
    /// The cache file.
    pub path: String,
    /// Bytes of valid cache data found at start (0: a cold start).
    pub loaded_bytes: usize,
}

impl From<&Plan> for Explain {
    fn from(p: &Plan) -> Self {
        Explain {
            resources: p.resources.clone(),
            left_out: p.left_out.clone(),
            pipeline_cache: p.pipeline_cache.as_ref().map(|(path, loaded_bytes)| {
                PipelineCacheInfo {
                    path: path.clone(),
                    loaded_bytes: *loaded_bytes,
                }
            }),
        }
    }
}

impl Explain {
    /// The text `--explain` prints.
    pub fn text(&self, pipelines: &[PipelineInfo]) -> String {
        let mut out = String::from("pipelines:\n");
        for p in pipelines {
            out += &format!(
                "  {} ({}): {}\n",
                p.shading, p.interpolation, p.specialization
            );
        }
        out += "resources:\n";
        for r in &self.resources {
            out += &format!("  {} {}: {}\n", r.kind, r.name, r.size);
        }
        out += "left out:\n";
        for l in &self.left_out {
            out += &format!("  {l}\n");
        }
        if let Some(c) = &self.pipeline_cache {
            out += &format!(
                "pipeline cache: {} ({} bytes valid at start)\n",
                c.path, c.loaded_bytes
            );
        }
        out
    }
}
