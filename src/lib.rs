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

pub mod compare;
pub mod cpu;
mod error;
pub mod gpu;
pub mod image;
pub mod report;
pub mod scene;
pub mod shading;

pub use error::{Error, Result};
pub use scene::Scene;

use crate::image::{Format, Image};
use crate::report::{Report, Timings};
use crate::scene::Shading;
use crate::shading::Prepared;
use std::time::Instant;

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
}

impl Renderer {
    /// Sets up the backend (for `Gpu`, the Vulkan instance and device).
    pub fn new(options: &RenderOptions) -> Result<Self> {
        let t = Instant::now();
        let gpu = match options.backend {
            Backend::Gpu => Some(gpu::GpuRenderer::new(&gpu::ContextOptions {
                validate: options.validation_enabled(),
                device: options.device.clone(),
            })?),
            Backend::Cpu => None,
            Backend::Analytic => {
                return Err(Error::Usage("the analytic backend is not available in this version of sheen; use --backend gpu or cpu".into()))
            }
        };
        Ok(Renderer {
            gpu,
            options: options.clone(),
            setup_ms: t.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// The name of the device that renders.
    pub fn device_name(&self) -> String {
        match &self.gpu {
            Some(g) => g.device_info().name.clone(),
            None => "cpu reference (f64)".to_string(),
        }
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
        let prepared = Prepared::new(&scene, self.options.shading)?;
        let mut timings = Timings {
            setup: self.setup_ms,
            ..Timings::default()
        };
        let (image, pipelines) = match &self.gpu {
            Some(g) => {
                let frame = g.render(&prepared, format)?;
                timings.pipelines = frame.timings.pipelines;
                timings.upload = frame.timings.upload;
                timings.gpu = frame.timings.gpu;
                timings.draw = frame.timings.draw;
                timings.readback = frame.timings.readback;
                (frame.image, frame.pipelines)
            }
            None => {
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
            error: None,
        };
        Ok(Rendered { image, report })
    }
}
