//! How to render: the backend and the overrides a render applies to a scene.

use crate::gpu::{self, MemoryPath};
use crate::layers::Layer;
use crate::scene::{Scene, Shading};
use crate::{Error, Result};

/// The most memory the CPU reference may use for one image (8 GiB).
pub const CPU_MEMORY_LIMIT: u64 = 8 << 30;

/// Which renderer draws the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// The Vulkan engine.
    #[default]
    Gpu,
    /// The f64 reference rasterizer.
    Cpu,
    /// Ray casting of the exact shapes (ground truth).
    Analytic,
}

impl Backend {
    /// Every backend, in the order the command line lists them.
    pub const ALL: [Backend; 3] = [Backend::Gpu, Backend::Cpu, Backend::Analytic];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::Analytic => "analytic",
        }
    }

    /// The backend of a name (`gpu`, `cpu`, `analytic`).
    pub fn parse(s: &str) -> Option<Self> {
        Backend::ALL.into_iter().find(|b| b.name() == s)
    }
}

/// How to render.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// The renderer.
    pub backend: Backend,
    /// Overrides every object's shading technique.
    pub shading: Option<Shading>,
    /// Overrides `output.width`.
    pub width: Option<u32>,
    /// Overrides `output.height`.
    pub height: Option<u32>,
    /// Vulkan validation on (also with `SHEEN_VALIDATE=1`).
    pub validate: bool,
    /// Device name filter (also `SHEEN_DEVICE`).
    pub device: Option<String>,
    /// Build the generic, everything-on pipelines instead of scene-specialized ones
    /// (`--no-specialize`), to measure what specialization gains; images are identical.
    pub no_specialize: bool,
    /// Do not read or write the on-disk pipeline cache (`--no-cache`).
    pub no_cache: bool,
    /// GPU backend: draw every triangle (`--no-cull`), the back faces that cannot be seen
    /// included, to check or measure what leaving them out does; images are identical.
    pub no_cull: bool,
    /// Analytic backend: `n x n` stratified samples per pixel (`--ss`); 0 and 1 both mean
    /// one sample at the pixel centre. Lets silhouette error be measured apart from shading.
    pub supersample: u32,
    /// GPU backend: which memory path runs (`--memory`); `None` reads `SHEEN_MEMORY`, and
    /// without it chooses by device type.
    pub memory: Option<MemoryPath>,
    /// Overrides `output.layers` (`--layers`): the layers rendered besides colour.
    pub layers: Option<Vec<Layer>>,
    /// GPU backend: how many prepared scenes are kept for the next render of the same
    /// scene ([`crate::Renderer::kept_scenes`]); `None` for [`super::KEPT_SCENES`], `Some(0)`
    /// to prepare every scene afresh.
    pub keep_scenes: Option<usize>,
    /// GPU backend: how long a wait on the GPU may take before the render fails and the
    /// device is opened again (`--gpu-timeout`); `None` reads `SHEEN_GPU_TIMEOUT` (seconds),
    /// and without it [`gpu::DEFAULT_GPU_TIMEOUT`]; zero waits for ever.
    pub gpu_timeout: Option<std::time::Duration>,
}

impl RenderOptions {
    /// Whether validation is asked for here or by `SHEEN_VALIDATE=1`.
    pub fn validation_enabled(&self) -> bool {
        self.validate
            || std::env::var("SHEEN_VALIDATE")
                .is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
    }

    /// The memory path: `memory` if set, else `SHEEN_MEMORY`, else `auto`.
    pub fn memory_path(&self) -> Result<MemoryPath> {
        if let Some(m) = self.memory {
            return Ok(m);
        }
        match std::env::var("SHEEN_MEMORY") {
            Ok(v) if !v.is_empty() => MemoryPath::parse(&v).ok_or_else(|| {
                Error::Usage(format!("SHEEN_MEMORY={v:?}: expected auto, staged or host"))
            }),
            _ => Ok(MemoryPath::Auto),
        }
    }

    /// The Vulkan set-up these options ask for.
    pub fn context_options(&self) -> Result<gpu::ContextOptions> {
        Ok(gpu::ContextOptions {
            validate: self.validation_enabled(),
            device: self.device.clone(),
            pipeline_cache: !self.no_cache,
            memory: self.memory_path()?,
            gpu_timeout: self.gpu_timeout_or_env()?,
        })
    }

    /// `gpu_timeout` if set, else `SHEEN_GPU_TIMEOUT`'s seconds.
    fn gpu_timeout_or_env(&self) -> Result<Option<std::time::Duration>> {
        if self.gpu_timeout.is_some() {
            return Ok(self.gpu_timeout);
        }
        match std::env::var("SHEEN_GPU_TIMEOUT") {
            Ok(v) if !v.is_empty() => parse_seconds(&v).map(Some).ok_or_else(|| {
                Error::Usage(format!(
                    "SHEEN_GPU_TIMEOUT={v:?}: expected seconds, at least 0 (0: wait for ever)"
                ))
            }),
            _ => Ok(None),
        }
    }

    /// `scene` with the size overrides applied.
    pub(super) fn sized(&self, scene: &Scene) -> Scene {
        let mut scene = scene.clone();
        if let Some(w) = self.width {
            scene.output.width = w;
        }
        if let Some(h) = self.height {
            scene.output.height = h;
        }
        scene
    }
}

/// Seconds written out, at least 0 and finite, as a duration.
pub fn parse_seconds(s: &str) -> Option<std::time::Duration> {
    seconds(s.trim().parse().ok()?)
}

/// Seconds, at least 0 and finite, as a duration (`gpu_timeout` from a front end).
pub fn seconds(v: f64) -> Option<std::time::Duration> {
    (v.is_finite() && v >= 0.0).then(|| std::time::Duration::from_secs_f64(v))
}
