//! The Vulkan engine: a thin layer over ash, one module per kind of object.
//!
//! | module | owns |
//! |---|---|
//! | `context` | loader, instance, debug messenger, physical-device choice, device, queue, allocator |
//! | `buffer` | `VkBuffer` + its gpu-allocator allocation |
//! | `image` | `VkImage` + allocation + its one `VkImageView` |
//! | `pipeline` | set layout, pipeline layout, descriptor pool/set, graphics pipelines |
//! | `commands` | a command buffer with its own pool and fence, its recording guard, one-off submissions, timestamp queries |
//! | `culling` | per frame slot, the indices of the triangles drawn: back faces that cannot be seen left out |
//! | `pass` | one offscreen pass described once: barriers, attachments, viewport, readback |
//! | `fault` | failure points that tests arm to walk every error path |
//! | `cache` | the persistent `VkPipelineCache` |
//! | `features` | what a scene needs: pipelines, specialization, depth (pure logic) |
//! | `geometry` | vertex/index data, uploaded once (staged, or written in place) |
//! | `frame` | one frame slot: targets, uniforms, readback buffer, command buffer, fence |
//! | `layout` | `#[repr(C)]` structs the shaders read |
//! | `pixel_pool` | pixel buffers given back after use, reused by later readbacks |
//! | `host` | what a CPU device shares with the process: heap policy, thread priority |
//! | `quirks` | what sheen does differently on one driver (by `VkDriverId`), and why |
//! | `core` | the public, standalone layer: `Context`, buffers, targets, your own pipelines |
//! | `shadow` | the shadow pass: depth-only pipelines, each frame slot's shadow maps, their views and set 2 |
//! | `renderer` | `GpuRenderer` (per device) and `GpuScene` (per scene): record, submit, read back |
//!
//! Each wrapper holds its handle privately with an `Arc<Device>`, wraps the handle the moment
//! it exists (so a later `?` frees it) and destroys it in `Drop`; fields are declared so that
//! dependents drop first. There is no deletion queue: every submission is waited for before
//! anything it uses can be dropped, so RAII is enough. Frames in flight each own a
//! `FrameSlot` whose fence is waited for before the slot is reused or dropped, so even with
//! two frames in flight nothing needs deferred release.
//!
//! Only this module uses `unsafe`; each block makes one Vulkan call (or, in `host`, one libc
//! call) and says why it is sound.

#![deny(unsafe_op_in_unsafe_fn)]

mod barrier;
mod bindings;
mod buffer;
mod cache;
mod commands;
mod context;
pub mod core;
mod culling;
mod debug;
mod error;
mod fault;
mod features;
mod frame;
mod geometry;
pub mod host;
mod image;
mod kept_pipelines;
mod layer_targets;
mod layout;
mod live;
mod pass;
mod pipeline;
mod pixel_pool;
mod quirks;
mod renderer;
mod shaders;
mod shadow;
mod textures;

pub(crate) use buffer::Buffer;
pub(crate) use cache::cache_dir;
pub use context::{list_devices, ContextOptions, DeviceInfo, MemoryPath, DEFAULT_GPU_TIMEOUT};
pub use culling::ObjectCulling;
pub use fault::{FaultKind, STEPS as FAULT_STEPS};
pub use features::ResourceInfo;
pub use kept_pipelines::KEPT_PIPELINES;
pub use live::LiveObjects;
pub use pixel_pool::PixelPool;
pub use renderer::{
    FrameTimings, GpuFrame, GpuRenderer, GpuScene, PipelineInfo, Plan, PrepareOptions,
    SceneTimings, ShadowMapInfo,
};
