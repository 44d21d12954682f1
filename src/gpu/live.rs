//! Counts of the Vulkan objects a device has alive, by kind, and of the device memory its
//! allocator holds: what a long run reads to show that nothing accumulates in sheen (a
//! driver's own memory is another matter; see docs/reliability.md).
//!
//! Every wrapper that creates a handle counts it when the creation succeeds and uncounts
//! it in its `Drop`, beside the destroy call, so the counts are the handles alive.

#![forbid(unsafe_code)]

use serde::Serialize;
use std::sync::atomic::{AtomicI64, Ordering};

/// A kind of Vulkan object counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Buffer,
    Image,
    ImageView,
    Pipeline,
    ShaderModule,
    DescriptorPool,
    CommandPool,
    Fence,
    QueryPool,
    Sampler,
}

const KINDS: usize = 10;

/// The live objects of each kind, and the allocator's device memory, at one moment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LiveObjects {
    /// `VkBuffer`s.
    pub buffers: i64,
    /// `VkImage`s.
    pub images: i64,
    /// `VkImageView`s.
    pub image_views: i64,
    /// `VkPipeline`s (kept ones included).
    pub pipelines: i64,
    /// `VkShaderModule`s (alive only while pipelines are built).
    pub shader_modules: i64,
    /// `VkDescriptorPool`s, one per frame slot of a prepared scene (each holds one set).
    pub descriptor_pools: i64,
    /// `VkCommandPool`s.
    pub command_pools: i64,
    /// `VkFence`s.
    pub fences: i64,
    /// `VkQueryPool`s (timestamps).
    pub query_pools: i64,
    /// `VkSampler`s (a textured scene's, one per distinct way its maps are sampled).
    pub samplers: i64,
    /// Of the command pools and fences, those of one-off command buffers (uploads on the
    /// staged memory path) kept idle for reuse: at most 4, each one pool and one fence. How
    /// many depends on how many threads uploaded at once, not on how many renders ran.
    pub idle_commands: i64,
    /// Bytes the allocator has handed out.
    pub allocated_bytes: u64,
    /// Bytes of device memory the allocator holds: its blocks, free space included.
    pub device_memory_bytes: u64,
}

/// One counter per kind.
#[derive(Default)]
pub(crate) struct LiveCounters([AtomicI64; KINDS]);

impl LiveCounters {
    pub fn made(&self, k: Kind) {
        self.0[k as usize].fetch_add(1, Ordering::Relaxed);
    }

    pub fn freed(&self, k: Kind) {
        self.0[k as usize].fetch_sub(1, Ordering::Relaxed);
    }

    /// The counts now, with the allocator's two figures (`idle_commands` is the caller's).
    pub fn snapshot(&self, allocated_bytes: u64, device_memory_bytes: u64) -> LiveObjects {
        let n = |k: Kind| self.0[k as usize].load(Ordering::Relaxed);
        LiveObjects {
            buffers: n(Kind::Buffer),
            images: n(Kind::Image),
            image_views: n(Kind::ImageView),
            pipelines: n(Kind::Pipeline),
            shader_modules: n(Kind::ShaderModule),
            descriptor_pools: n(Kind::DescriptorPool),
            command_pools: n(Kind::CommandPool),
            fences: n(Kind::Fence),
            query_pools: n(Kind::QueryPool),
            samplers: n(Kind::Sampler),
            idle_commands: 0,
            allocated_bytes,
            device_memory_bytes,
        }
    }
}
