//! sheen: an offscreen Vulkan renderer of the classic illumination model.
//!
//! Flat, Gouraud and Phong shading, each an explicit Vulkan pipeline, with an f64 reference
//! rasterizer that follows the same rules so every GPU image can be checked pixel by pixel.
//!
//! ```no_run
//! use sheen::{Renderer, RenderOptions, Scene};
//! use sheen::image::Format;
//! let scene = Scene::default_scene();
//! let renderer = Renderer::new(&RenderOptions::default())?;
//! let out = renderer.render(&scene, Format::Png)?;
//! out.image.save("sheen.png".as_ref())?;
//! # Ok::<(), sheen::Error>(())
//! ```
//!
//! Two floors. The engine: `scene` → `shading` → { `cpu`, `analytic`, `gpu` } → `render`
//! (the one module that chooses the backend), with `image`, `report` and `error` beside
//! them. The tools built on it live in [`tools`] and are re-exported here under their own
//! names. Only `gpu` touches Vulkan (and `unsafe`). This file only declares and re-exports;
//! see `docs/architecture.md` for the data flow.

#![deny(missing_docs)]

pub mod analytic;
pub mod cpu;
mod error;
pub mod gpu;
pub mod image;
pub mod layers;
pub mod render;
pub mod report;
pub mod scene;
pub mod shading;
pub mod tools;

pub use error::{Error, Result, VkCode};
pub use gpu::MemoryPath;
pub use layers::{Layer, LayerSpec, Layers};
pub use render::{
    Backend, RenderOptions, Rendered, Renderer, RendererStats, CPU_MEMORY_LIMIT, KEPT_SCENES,
    KEPT_SCENE_BYTES,
};
pub use scene::Scene;
pub use tools::{
    batch, bench, compare, flip, golden, heatmap, shard, single, soak, stop, study, suite, target,
    testing, writer,
};
