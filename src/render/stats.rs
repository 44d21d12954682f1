//! What a renderer holds now, in one call, so that a long run can watch itself: the kept
//! scenes and their bytes, the kept pipelines and how many were ever built, the device's
//! live Vulkan objects, and the process's resident memory and heap in use. `sheen soak` prints it block by
//! block; the Python package's `Renderer.stats()` returns it as a dict.

#![forbid(unsafe_code)]

use crate::gpu::host::{heap_in_use_kib, resident_kib};
use crate::gpu::LiveObjects;
use serde::Serialize;

/// A renderer's holdings at one moment ([`super::Renderer::stats`]). The GPU's figures are
/// `None` for the CPU backends, which hold nothing between renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct RendererStats {
    /// Scenes kept prepared for their next render ([`super::KEPT_SCENES`] at most).
    pub kept_scenes: usize,
    /// The bytes they hold: device memory and in-memory meshes ([`super::KEPT_SCENE_BYTES`]
    /// at most).
    pub kept_scene_bytes: u64,
    /// Pipelines kept for later scenes ([`crate::gpu::KEPT_PIPELINES`] at most).
    pub kept_pipelines: Option<usize>,
    /// Pipelines the device has built since it was opened. Nothing rebuilds a pipeline
    /// that is kept, so once every kind of scene of a run is kept this stays put; it grows
    /// only where scenes or pipelines are let go beyond their bounds and built again.
    pub pipelines_built: Option<u64>,
    /// The device's Vulkan objects alive, by kind, and its allocator's bytes.
    pub live: Option<LiveObjects>,
    /// The process's resident memory, KiB (`None` where `/proc` is not there).
    pub resident_kib: Option<u64>,
    /// The heap its allocations hold, KiB (glibc's `mallinfo2`; `None` elsewhere): resident
    /// memory without the freed heap kept for reuse, so without fragmentation's share.
    pub heap_kib: Option<u64>,
    /// Whether the device's shaders hide the values their branches test from the driver:
    /// on lavapipe alone, whose inlining of them would otherwise compile and keep a new
    /// shader variant at every frame (docs/reliability.md).
    pub hides_uniform_branches: Option<bool>,
}

impl super::Renderer {
    /// What this renderer holds now ([`RendererStats`]): one call for a long run to log.
    pub fn stats(&self) -> RendererStats {
        let (kept_scenes, kept_scene_bytes) = self.kept_scenes();
        let gpu = self.gpu();
        RendererStats {
            kept_scenes,
            kept_scene_bytes,
            kept_pipelines: gpu.as_ref().map(|g| g.kept_pipelines()),
            pipelines_built: gpu.as_ref().map(|g| g.pipelines_built()),
            live: gpu.as_ref().map(|g| g.live_objects()),
            resident_kib: resident_kib(),
            heap_kib: heap_in_use_kib(),
            hides_uniform_branches: gpu.as_ref().map(|g| g.hides_uniform_branches()),
        }
    }
}
