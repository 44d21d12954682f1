//! Buffers and their memory.

use super::context::Device;
use super::error::{allocation, VkResultExt};
use super::live::Kind;
use crate::Result;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// A `VkBuffer` with its own allocation.
pub(crate) struct Buffer {
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: vk::DeviceSize,
    // Declared last: the device must outlive the buffer.
    device: Arc<Device>,
}

impl Buffer {
    /// A buffer of `size` bytes (at least 1) in `location`.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        size: vk::DeviceSize,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        let size = size.max(1);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        device.fault("vkCreateBuffer")?;
        // SAFETY: valid create info; the handle is wrapped at once so any later `?` frees it.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.ctx("vkCreateBuffer")?;
        device.live.made(Kind::Buffer);
        let mut buffer = Buffer {
            raw,
            allocation: None,
            size,
            device: device.clone(),
        };
        // SAFETY: raw is a live buffer of this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        device.fault("allocate buffer memory")?;
        let alloc = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| allocation(name, e))?;
        buffer.allocation = Some(alloc);
        device.fault("vkBindBufferMemory")?;
        let alloc = buffer.allocation.as_ref().expect("invariant: set above");
        // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
        let bound = unsafe {
            device
                .raw
                .bind_buffer_memory(raw, alloc.memory(), alloc.offset())
        };
        bound.ctx("vkBindBufferMemory")?;
        Ok(buffer)
    }

    /// A host-visible buffer holding `data`. The memory is host-coherent, so the bytes are
    /// visible to every submission made after this returns.
    pub fn with_data(
        device: &Arc<Device>,
        name: &str,
        usage: vk::BufferUsageFlags,
        data: &[u8],
    ) -> Result<Self> {
        let mut b = Buffer::new(
            device,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        b.mapped_mut()[..data.len()].copy_from_slice(data);
        Ok(b)
    }

    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// Size in bytes.
    pub fn len(&self) -> vk::DeviceSize {
        self.size
    }

    /// The mapped bytes of a host-visible buffer. gpu-allocator only hands out host-visible
    /// memory that is also host-coherent, so no flush or invalidate is needed.
    pub fn mapped(&self) -> &[u8] {
        self.allocation
            .as_ref()
            .and_then(Allocation::mapped_slice)
            .expect("invariant: mapped() is only called on host-visible buffers")
    }

    pub fn mapped_mut(&mut self) -> &mut [u8] {
        self.allocation
            .as_mut()
            .and_then(Allocation::mapped_slice_mut)
            .expect("invariant: mapped_mut() is only called on host-visible buffers")
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: the buffer is not in use: every submission that used it was waited for.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        self.device.live.freed(Kind::Buffer);
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}
