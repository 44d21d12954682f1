//! Command pools and buffers, fences and timestamp queries.

use super::context::Device;
use super::error::VkResultExt;
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// A command pool; its command buffers are freed with it.
pub(crate) struct CommandPool {
    raw: vk::CommandPool,
    device: Arc<Device>,
}

impl CommandPool {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(
                vk::CommandPoolCreateFlags::TRANSIENT
                    | vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER,
            );
        // SAFETY: valid create info; wrapped at once.
        let raw =
            unsafe { device.raw.create_command_pool(&info, None) }.ctx("vkCreateCommandPool")?;
        Ok(CommandPool {
            raw,
            device: device.clone(),
        })
    }

    /// Allocates a primary command buffer, freed with the pool.
    pub fn allocate(&self) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; the buffer is freed with the pool (or by submit_and_wait).
        Ok(unsafe { self.device.raw.allocate_command_buffers(&info) }
            .ctx("vkAllocateCommandBuffers")?[0])
    }

    /// Begins recording `cb` for one submission (resetting what it held).
    pub fn record(&self, cb: vk::CommandBuffer) -> Result<()> {
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: cb is not pending (its fence was waited for); the pool allows resets.
        unsafe { self.device.raw.begin_command_buffer(cb, &begin) }.ctx("vkBeginCommandBuffer")
    }

    /// Allocates a command buffer and begins recording it for one submission.
    pub fn begin(&self) -> Result<vk::CommandBuffer> {
        let cb = self.allocate()?;
        self.record(cb)?;
        Ok(cb)
    }

    /// Ends `cb` and submits it, signalling `fence`; does not wait.
    pub fn submit(&self, cb: vk::CommandBuffer, fence: &Fence) -> Result<()> {
        // SAFETY: cb is in the recording state.
        unsafe { self.device.raw.end_command_buffer(cb) }.ctx("vkEndCommandBuffer")?;
        let cbs = [cb];
        let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
        // SAFETY: the fence is unsignalled (reset after every wait); cb is executable.
        unsafe {
            self.device
                .raw
                .queue_submit(self.device.queue, &submit, fence.raw)
        }
        .ctx("vkQueueSubmit")
    }

    /// Ends `cb`, submits it, waits for it on `fence` and frees it.
    pub fn submit_and_wait(&self, cb: vk::CommandBuffer, fence: &Fence) -> Result<()> {
        self.submit(cb, fence)?;
        fence.wait()?;
        let cbs = [cb];
        // SAFETY: the submission that used cb has completed (the fence was waited for).
        unsafe { self.device.raw.free_command_buffers(self.raw, &cbs) };
        Ok(())
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        // SAFETY: every submission from this pool was waited for.
        unsafe { self.device.raw.destroy_command_pool(self.raw, None) };
    }
}

/// A fence, reset after every wait.
pub(crate) struct Fence {
    raw: vk::Fence,
    device: Arc<Device>,
}

impl Fence {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        // SAFETY: default create info; wrapped at once.
        let raw = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .ctx("vkCreateFence")?;
        Ok(Fence {
            raw,
            device: device.clone(),
        })
    }

    /// Waits for the fence, then resets it for the next submission.
    pub fn wait(&self) -> Result<()> {
        let fences = [self.raw];
        // SAFETY: the fence belongs to this device.
        unsafe { self.device.raw.wait_for_fences(&fences, true, u64::MAX) }
            .ctx("vkWaitForFences")?;
        // SAFETY: the fence is signalled and no longer used by any pending submission.
        unsafe { self.device.raw.reset_fences(&fences) }.ctx("vkResetFences")
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        // SAFETY: no pending submission signals this fence (every one was waited for).
        unsafe { self.device.raw.destroy_fence(self.raw, None) };
    }
}

/// A pair of timestamp queries around GPU work.
pub(crate) struct Timestamps {
    raw: vk::QueryPool,
    device: Arc<Device>,
}

impl Timestamps {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(2);
        // SAFETY: valid create info; wrapped at once.
        let raw = unsafe { device.raw.create_query_pool(&info, None) }.ctx("vkCreateQueryPool")?;
        Ok(Timestamps {
            raw,
            device: device.clone(),
        })
    }

    /// Records a reset of both queries (before `begin`, outside any rendering).
    pub fn reset(&self, cb: vk::CommandBuffer) {
        // SAFETY: cb is recording; the range is within the pool.
        unsafe { self.device.raw.cmd_reset_query_pool(cb, self.raw, 0, 2) };
    }

    pub fn write(&self, cb: vk::CommandBuffer, stage: vk::PipelineStageFlags2, index: u32) {
        // SAFETY: cb is recording; the query was reset earlier in the same buffer.
        unsafe {
            self.device
                .raw
                .cmd_write_timestamp2(cb, stage, self.raw, index)
        };
    }

    /// Milliseconds between the two timestamps, after the work completed.
    pub fn elapsed_ms(&self) -> Result<f64> {
        let mut ticks = [0u64; 2];
        // SAFETY: both queries were written by a submission that was waited for.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .ctx("vkGetQueryPoolResults")?;
        let period = f64::from(self.device.properties.limits.timestamp_period);
        Ok(ticks[1].wrapping_sub(ticks[0]) as f64 * period / 1e6)
    }
}

impl Drop for Timestamps {
    fn drop(&mut self) {
        // SAFETY: no pending submission uses the pool.
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
    }
}
