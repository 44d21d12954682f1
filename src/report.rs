//! The JSON report of `--report FILE` (spec section 5).

#![forbid(unsafe_code)]

use crate::gpu::{ObjectCulling, PipelineInfo, Plan, ResourceInfo};
use serde::{Deserialize, Serialize};

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    /// Instance and device creation (0 for the CPU backend).
    pub setup: f64,
    /// Reading the scene: the scene file (when `sheen` read one) and every mesh file,
    /// parsed, checked and resolved into triangles (0 for the analytic backend, which
    /// reads no mesh).
    pub load: f64,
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

/// Error statistics over a set of pixels.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Stats {
    /// Pixels counted.
    pub pixels: usize,
    /// Largest absolute difference of any channel.
    pub max_abs: f64,
    /// Root mean square difference over channels.
    pub rmse: f64,
    /// `10 log10(1 / mse)`; `null` in JSON (infinite) for identical images.
    pub psnr_db: Option<f64>,
    /// Mean absolute difference over channels.
    pub mean_abs: f64,
    /// Mean FLIP error ([`crate::flip::flip_map`], 67 pixels per degree, the second image as
    /// the reference); 0 where no pixel is counted.
    pub flip_mean: f64,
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
    /// The same over the reference's interior pixels (3x3 neighbourhood covered in the
    /// reference), pixels the render leaves empty there included.
    pub interior: Stats,
    /// Pixels covered in one image only.
    pub coverage_mismatch: usize,
    /// Of those, the ones in the reference's interior: pixels the render leaves empty where
    /// the reference covers a whole 3x3 neighbourhood (extension).
    pub coverage_mismatch_interior: usize,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The device's name (or the CPU reference).
    pub device: String,
    /// "gpu", "cpu" or "analytic".
    pub backend: &'static str,
    /// GPU only: the memory path that ran, "staged" or "host" (extension; see
    /// `--memory`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub memory: Option<&'static str>,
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
    /// What loading the meshes let through, one line each (a missing MTL library, an
    /// unknown material name); also printed as `sheen: warning: ...`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// What loading changed or ignored: clamped MTL values, `illum` above 2, MTL keys
    /// outside the classic model (also under `--explain`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// GPU only: every resource created and what was left out.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub explain: Option<Explain>,
    /// Present when a comparison was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorReport>,
    /// The layers rendered besides colour, in the order asked (extension; see
    /// docs/layers.md).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<&'static str>,
    /// With an id layer: what each object and material id names (extension).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ids: Option<crate::layers::IdTable>,
    /// `--target`'s choice: the settings, the predicted error and time with their intervals,
    /// the achieved error and its reference (extension; see `tools::target`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<serde_json::Value>,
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
    /// Per object: the triangles the first frame left out as hidden back faces, or why it
    /// drew them all (extension; see docs/specialization.md).
    pub culling: Vec<ObjectCulling>,
    /// Per light with shadows: the maps the last frame read (extension; see
    /// docs/shadows.md). Absent where it drew without shadows.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub shadow_maps: Vec<crate::gpu::ShadowMapInfo>,
    /// The memory path: "staged" or "host". Serialized as the report's `memory` key.
    #[serde(skip)]
    pub memory: &'static str,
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
            culling: p.culling.clone(),
            shadow_maps: p.shadow_maps.clone(),
            memory: p.memory,
        }
    }
}

impl Explain {
    /// The text `--explain` prints.
    pub fn text(&self, pipelines: &[PipelineInfo]) -> String {
        let mut out = format!("memory path: {}\n", memory_line(self.memory));
        out += "pipelines:\n";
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
        out += "culling:\n";
        for c in &self.culling {
            out += &format!("  {}\n", c.text());
        }
        if !self.shadow_maps.is_empty() {
            out += "shadow maps:\n";
            for m in &self.shadow_maps {
                out += &format!(
                    "  light[{}]: {} map(s) of {}x{} ({} point source(s) as cube faces)\n",
                    m.light, m.maps, m.resolution, m.resolution, m.cubes
                );
            }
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

impl Report {
    /// The `--explain` lines about the scene's files: what loading changed or ignored.
    pub fn notes_text(&self) -> String {
        if self.notes.is_empty() {
            return String::new();
        }
        let mut out = "mesh files:\n".to_string();
        for n in &self.notes {
            out += &format!("  {n}\n");
        }
        out
    }
}

/// What a memory path does, for `--explain`.
fn memory_line(memory: &str) -> String {
    match memory {
        "host" => "host (vertices written in place in host-visible memory; single-sampled targets rendered linear and read in place)".into(),
        "staged" => "staged (vertices copied through a staging buffer into device-local memory; an optimal-tiled target copied out to a readback buffer)".into(),
        other => other.to_string(),
    }
}
