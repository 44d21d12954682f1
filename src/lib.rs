//! sheen: an offscreen Vulkan renderer of the classic illumination model.
//!
//! Flat, Gouraud and Phong shading, each an explicit Vulkan pipeline, with an f64 reference
//! rasterizer that follows the same rules so every GPU image can be checked pixel by pixel.
//!
//! ```no_run
//! use sheen::{Backend, Renderer, RenderOptions, Scene};
//! use sheen::image::Format;
//! let scene = Scene::default_scene();
//! let renderer = Renderer::new(&RenderOptions::default())?;
//! let out = renderer.render(&scene, Format::Png)?;
//! out.image.save("sheen.png".as_ref())?;
//! # Ok::<(), sheen::Error>(())
//! ```
//!
//! Dependencies point one way: `scene` → `shading` → { `cpu`, `gpu` } → this module. Only
//! `gpu` touches Vulkan (and `unsafe`).

#![deny(missing_docs)]

pub mod analytic;
pub mod batch;
pub mod bench;
pub mod compare;
pub mod cpu;
mod error;
pub mod flip;
pub mod golden;
pub mod gpu;
pub mod heatmap;
pub mod image;
pub mod report;
pub mod scene;
pub mod shading;
pub mod study;
pub mod suite;
pub mod testing;
pub mod writer;

pub use error::{Error, Result, VkCode};
pub use scene::Scene;

use crate::image::{Format, Image};
use crate::report::{Report, Timings};
use crate::scene::Shading;
use crate::shading::Prepared;
use std::time::Instant;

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
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::Analytic => "analytic",
        }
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
    /// Analytic backend: `n x n` stratified samples per pixel (`--ss`); 0 and 1 both mean
    /// one sample at the pixel centre. Lets silhouette error be measured apart from shading.
    pub supersample: u32,
}

impl RenderOptions {
    /// Whether validation is asked for here or by `SHEEN_VALIDATE=1`.
    pub fn validation_enabled(&self) -> bool {
        self.validate
            || std::env::var("SHEEN_VALIDATE")
                .is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
    }
}

/// A rendered image and its report.
pub struct Rendered {
    /// The image, row 0 at the top, alpha = coverage.
    pub image: Image,
    /// What was rendered, how, and how long it took.
    pub report: Report,
}

/// A renderer: for the GPU backend it holds the Vulkan device, so create it once and render
/// many scenes with it.
pub struct Renderer {
    gpu: Option<gpu::GpuRenderer>,
    options: RenderOptions,
    setup_ms: f64,
    /// Analytic backend: samples per pixel side (`--ss`).
    supersample: u32,
}

impl Renderer {
    /// Sets up the backend (for `Gpu`, the Vulkan instance and device).
    pub fn new(options: &RenderOptions) -> Result<Self> {
        let t = Instant::now();
        let gpu = match options.backend {
            Backend::Gpu => Some(gpu::GpuRenderer::new(&gpu::ContextOptions {
                validate: options.validation_enabled(),
                device: options.device.clone(),
                pipeline_cache: !options.no_cache,
            })?),
            Backend::Cpu | Backend::Analytic => None,
        };
        Ok(Renderer {
            gpu,
            options: options.clone(),
            setup_ms: t.elapsed().as_secs_f64() * 1e3,
            supersample: options.supersample.max(1),
        })
    }

    /// The GPU renderer, for callers that batch frames (`None` for the other backends).
    pub fn gpu(&self) -> Option<&gpu::GpuRenderer> {
        self.gpu.as_ref()
    }

    /// The name of the device that renders.
    pub fn device_name(&self) -> String {
        match &self.gpu {
            Some(g) => g.device_info().name.clone(),
            None if self.options.backend == Backend::Analytic => {
                "analytic ray caster (f64)".to_string()
            }
            None => "cpu reference (f64)".to_string(),
        }
    }

    /// The options this renderer was made with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Resolves `scene` with this renderer's overrides (size, shading) applied.
    pub fn prepare_scene(&self, scene: &Scene) -> Result<Prepared> {
        let mut scene = scene.clone();
        if let Some(w) = self.options.width {
            scene.output.width = w;
        }
        if let Some(h) = self.options.height {
            scene.output.height = h;
        }
        Prepared::new(&scene, self.options.shading)
    }

    /// Renders `scene` for an output of `format`. Errors name the key, file or call at fault.
    pub fn render(&self, scene: &Scene, format: Format) -> Result<Rendered> {
        let t = Instant::now();
        let mut scene = scene.clone();
        if let Some(w) = self.options.width {
            scene.output.width = w;
        }
        if let Some(h) = self.options.height {
            scene.output.height = h;
        }
        if self.options.backend == Backend::Analytic {
            return self.render_analytic(&scene, t);
        }
        let prepared = Prepared::new(&scene, self.options.shading)?;
        let mut timings = Timings {
            setup: self.setup_ms,
            ..Timings::default()
        };
        let mut explain = None;
        let (image, pipelines) = match &self.gpu {
            Some(g) => {
                let mut gpu_scene = g.prepare(&prepared, format, !self.options.no_specialize, 1)?;
                let frame = gpu_scene.render(&prepared)?;
                timings.pipelines = gpu_scene.timings.pipelines;
                timings.upload = gpu_scene.timings.upload + gpu_scene.timings.targets;
                timings.gpu = frame.timings.gpu;
                timings.draw = frame.timings.frame - frame.timings.readback;
                timings.readback = frame.timings.readback;
                explain = Some(report::Explain::from(&gpu_scene.plan));
                (frame.image, gpu_scene.plan.pipelines.clone())
            }
            None => {
                // The reference keeps f64 colour and depth per sample: refuse what cannot fit
                // rather than abort on allocation.
                let bytes = u64::from(prepared.width)
                    * u64::from(prepared.height)
                    * (u64::from(prepared.msaa) * 40 + 16);
                if bytes > CPU_MEMORY_LIMIT {
                    return Err(Error::Usage(format!(
                        "{}x{} with msaa {} needs {} GiB in the CPU reference (limit {} GiB): lower the resolution or msaa",
                        prepared.width,
                        prepared.height,
                        prepared.msaa,
                        bytes >> 30,
                        CPU_MEMORY_LIMIT >> 30
                    )));
                }
                let t = Instant::now();
                let image = cpu::render(&prepared);
                timings.draw = t.elapsed().as_secs_f64() * 1e3;
                (image, Vec::new())
            }
        };
        timings.total = self.setup_ms + t.elapsed().as_secs_f64() * 1e3;
        let report = Report {
            device: self.device_name(),
            backend: self.options.backend.name(),
            width: prepared.width,
            height: prepared.height,
            triangles: prepared.triangle_count(),
            timings_ms: timings,
            pipelines,
            explain,
            error: None,
        };
        Ok(Rendered { image, report })
    }
}

impl Renderer {
    /// The analytic backend: no triangles, no pipelines; `timings_ms.draw` is the ray cast.
    fn render_analytic(&self, scene: &Scene, start: Instant) -> Result<Rendered> {
        let t = Instant::now();
        let image = analytic::render(scene, self.supersample)?;
        let timings = Timings {
            setup: self.setup_ms,
            draw: t.elapsed().as_secs_f64() * 1e3,
            total: self.setup_ms + start.elapsed().as_secs_f64() * 1e3,
            ..Timings::default()
        };
        let report = Report {
            device: self.device_name(),
            backend: self.options.backend.name(),
            width: scene.output.width,
            height: scene.output.height,
            triangles: 0,
            timings_ms: timings,
            pipelines: Vec::new(),
            explain: None,
            error: None,
        };
        Ok(Rendered { image, report })
    }
}
