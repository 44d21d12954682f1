//! The Vulkan engine: a thin layer over ash, one module per kind of object.
//!
//! | module | owns |
//! |---|---|
//! | `context` | loader, instance, debug messenger, physical-device choice, device, queue, allocator |
//! | `buffer` | `VkBuffer` + its gpu-allocator allocation |
//! | `image` | `VkImage` + allocation + its one `VkImageView` |
//! | `pipeline` | set layout, pipeline layout, descriptor pool/set, graphics pipelines |
//! | `commands` | command pool, fence, timestamp query pool |
//! | `layout` | `#[repr(C)]` structs the shaders read |
//! | `renderer` | one render: upload, draw, read back |
//!
//! Each wrapper holds its handle privately with an `Arc<Device>`, wraps the handle the moment
//! it exists (so a later `?` frees it) and destroys it in `Drop`; fields are declared so that
//! dependents drop first. There is no deletion queue: every submission is waited for before
//! anything it uses can be dropped, so RAII is enough. If frames in flight arrive, per-frame
//! release lists come with them.
//!
//! Only this module uses `unsafe`; each block makes one Vulkan call and says why it is sound.

#![deny(unsafe_op_in_unsafe_fn)]

mod bindings;
mod buffer;
mod commands;
mod context;
mod debug;
mod error;
mod image;
mod layout;
mod pipeline;
mod renderer;
mod shaders;

pub(crate) use buffer::Buffer;
pub use context::{list_devices, ContextOptions, DeviceInfo};
pub use renderer::{GpuFrame, GpuRenderer, GpuTimings, PipelineInfo};
