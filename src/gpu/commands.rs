//! Command buffers with their pool and fence, one-off submissions, and timestamp queries.
//!
//! Ownership and threads: a command pool, and every command buffer allocated from it, is
//! externally synchronized (Vulkan spec, "Threading Behavior"). sheen gives each pool exactly
//! one command buffer and one owner, [`Commands`], whose every method takes `&mut self`, so
//! the borrow checker is the lock: two threads can never record into one pool. A frame slot
//! owns its `Commands`; one-off work (uploads, `gpu::core` passes) takes a `Commands` from a
//! free list ([`OneShots`]) for the length of one submission and gives it back.
//!
//! A recording is a guard, [`Recording`]: dropped without being submitted (an error inside
//! the recording code, a failed `vkEndCommandBuffer` or `vkQueueSubmit`), it resets the
//! command buffer, so the owner is reusable and nothing is left half-recorded. A `Commands`
//! dropped while its submission is pending waits for it first, then frees the buffer.

use super::context::Device;
use super::error::VkResultExt;
use super::live::Kind;
use crate::Result;
use ash::vk;
use std::sync::{Arc, Mutex};

/// A command pool for one command buffer.
struct CommandPool {
    raw: vk::CommandPool,
    device: Arc<Device>,
}

impl CommandPool {
    fn new(device: &Arc<Device>) -> Result<Self> {
        device.fault("vkCreateCommandPool")?;
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(
                vk::CommandPoolCreateFlags::TRANSIENT
                    | vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER,
            );
        // SAFETY: valid create info; wrapped at once.
        let raw =
            unsafe { device.raw.create_command_pool(&info, None) }.ctx("vkCreateCommandPool")?;
        device.live.made(Kind::CommandPool);
        Ok(CommandPool {
            raw,
            device: device.clone(),
        })
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: the one command buffer from this pool is not pending (Commands waits).
        unsafe { self.device.raw.destroy_command_pool(self.raw, None) };
        self.device.live.freed(Kind::CommandPool);
    }
}

/// One primary command buffer, the pool it was allocated from, and the fence its
/// submission signals.
pub(crate) struct Commands {
    cb: vk::CommandBuffer,
    /// A submission of `cb` has not been waited for yet.
    pending: bool,
    fence: Fence,
    // Declared last: `Drop` frees `cb` back into the pool before the pool is destroyed.
    pool: CommandPool,
}

impl Commands {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        let pool = CommandPool::new(device)?;
        let fence = Fence::new(device)?;
        device.fault("vkAllocateCommandBuffers")?;
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live and owned here; the buffer is wrapped at once below.
        let cb = unsafe { device.raw.allocate_command_buffers(&info) }
            .ctx("vkAllocateCommandBuffers")?[0];
        Ok(Commands {
            cb,
            pending: false,
            fence,
            pool,
        })
    }

    /// Waits for the last submission (if any) and begins a new recording.
    pub fn begin(&mut self) -> Result<Recording<'_>> {
        self.wait()?;
        let device = &self.pool.device;
        device.fault("vkBeginCommandBuffer")?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: cb is not pending (waited for above); its pool allows implicit resets.
        unsafe { device.raw.begin_command_buffer(self.cb, &begin) }.ctx("vkBeginCommandBuffer")?;
        Ok(Recording {
            commands: self,
            submitted: false,
        })
    }

    /// Waits for the last submission, if one is pending.
    pub fn wait(&mut self) -> Result<()> {
        if self.pending {
            self.fence.wait()?;
            self.pending = false;
        }
        Ok(())
    }

    pub fn is_pending(&self) -> bool {
        self.pending
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        if self.pool.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        if self.pending {
            // One more wait, as long as the first: a lost device returns at once and a
            // slow frame finishes; a frame still running after it is on a hung device,
            // which is then left whole (`Device::abandon`), this buffer and pool included.
            if self.fence.wait_for(self.pool.device.wait_ns) == Err(vk::Result::TIMEOUT) {
                self.pool.device.abandon();
                return;
            }
        }
        let cbs = [self.cb];
        // SAFETY: cb came from this pool and is not pending (waited for above).
        unsafe {
            self.pool
                .device
                .raw
                .free_command_buffers(self.pool.raw, &cbs)
        };
    }
}

/// A command buffer being recorded. Submit it, or drop it to discard what was recorded.
pub(crate) struct Recording<'a> {
    commands: &'a mut Commands,
    submitted: bool,
}

impl Recording<'_> {
    pub fn raw(&self) -> vk::CommandBuffer {
        self.commands.cb
    }

    /// Ends the recording and submits it, signalling the owner's fence; does not wait
    /// (the owner's `wait` or next `begin` does).
    pub fn submit(mut self) -> Result<()> {
        let cb = self.commands.cb;
        let device = &self.commands.pool.device;
        device.fault("vkEndCommandBuffer")?;
        // SAFETY: cb is in the recording state.
        unsafe { device.raw.end_command_buffer(cb) }.ctx("vkEndCommandBuffer")?;
        device.fault("vkQueueSubmit")?;
        device.submit(cb, self.commands.fence.raw)?;
        self.commands.pending = true;
        self.submitted = true;
        Ok(())
    }
}

impl Drop for Recording<'_> {
    fn drop(&mut self) {
        if !self.submitted {
            let device = &self.commands.pool.device;
            // SAFETY: cb is recording or executable (end or submit failed), never pending;
            // its pool allows resetting single buffers.
            let _ = unsafe {
                device
                    .raw
                    .reset_command_buffer(self.commands.cb, vk::CommandBufferResetFlags::empty())
            };
        }
    }
}

/// Command buffers for one-off submissions, each taken by one caller for one submission
/// and given back: threads that upload or draw at once each get their own.
pub(crate) struct OneShots {
    free: Mutex<Vec<Commands>>,
    device: Arc<Device>,
}

/// Idle command buffers kept for reuse; more are made when more threads submit at once.
const KEEP_ONE_SHOTS: usize = 4;

impl OneShots {
    pub fn new(device: &Arc<Device>) -> Self {
        OneShots {
            free: Mutex::new(Vec::new()),
            device: device.clone(),
        }
    }

    fn free(&self) -> std::sync::MutexGuard<'_, Vec<Commands>> {
        // A panic while the lock was held leaves a valid list (push and pop are whole).
        self.free.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// How many command buffers are idle in the list now.
    pub fn idle(&self) -> usize {
        self.free().len()
    }

    /// Records with `record`, submits, and waits.
    pub fn run(&self, record: impl FnOnce(vk::CommandBuffer) -> Result<()>) -> Result<()> {
        let taken = self.free().pop();
        let mut commands = match taken {
            Some(c) => c,
            None => Commands::new(&self.device)?,
        };
        let result = (|| {
            let recording = commands.begin()?;
            record(recording.raw())?;
            recording.submit()?;
            commands.wait()
        })();
        // A buffer whose wait failed is still pending: dropping it waits again and frees it.
        if !commands.is_pending() {
            let mut free = self.free();
            if free.len() < KEEP_ONE_SHOTS {
                free.push(commands);
            }
        }
        result
    }
}

/// A fence, reset after every wait.
pub(crate) struct Fence {
    raw: vk::Fence,
    device: Arc<Device>,
}

impl Fence {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        device.fault("vkCreateFence")?;
        // SAFETY: default create info; wrapped at once.
        let raw = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .ctx("vkCreateFence")?;
        device.live.made(Kind::Fence);
        Ok(Fence {
            raw,
            device: device.clone(),
        })
    }

    /// Waits for the fence, at most the device's GPU timeout, then resets it for the next
    /// submission. A wait that times out or finds the device lost marks it lost: the
    /// renderer opens another, and the frame's objects go when their owner lets them go
    /// ([`Commands`]' `Drop` decides whether they can).
    pub fn wait(&self) -> Result<()> {
        let d = &self.device;
        let waited = d
            .fault("vkWaitForFences")
            .and_then(|()| match self.wait_for(d.wait_ns) {
                Err(vk::Result::TIMEOUT) => Err(crate::Error::GpuTimeout {
                    call: "vkWaitForFences",
                    seconds: d.wait_seconds(),
                }),
                other => other.ctx("vkWaitForFences"),
            });
        if waited.as_ref().is_err_and(crate::Error::loses_device) {
            d.mark_lost();
        }
        waited?;
        let fences = [self.raw];
        // SAFETY: the fence is signalled and no longer used by any pending submission.
        unsafe { d.raw.reset_fences(&fences) }.ctx("vkResetFences")
    }

    /// `vkWaitForFences` for at most `ns`, with no failure point.
    fn wait_for(&self, ns: u64) -> std::result::Result<(), vk::Result> {
        let fences = [self.raw];
        // SAFETY: the fence belongs to this device.
        unsafe { self.device.raw.wait_for_fences(&fences, true, ns) }
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pending submission signals this fence (every one was waited for).
        unsafe { self.device.raw.destroy_fence(self.raw, None) };
        self.device.live.freed(Kind::Fence);
    }
}

/// A pair of timestamp queries around GPU work.
pub(crate) struct Timestamps {
    raw: vk::QueryPool,
    device: Arc<Device>,
}

impl Timestamps {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        device.fault("vkCreateQueryPool")?;
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(2);
        // SAFETY: valid create info; wrapped at once.
        let raw = unsafe { device.raw.create_query_pool(&info, None) }.ctx("vkCreateQueryPool")?;
        device.live.made(Kind::QueryPool);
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
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pending submission uses the pool.
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
        self.device.live.freed(Kind::QueryPool);
    }
}
