//! Images with their memory and one view.

use super::context::Device;
use super::error::{allocation, VkResultExt};
use super::live::Kind;
use crate::Result;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What to create: a 2D image, optimal-tiling in device memory unless `host_readable`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub samples: vk::SampleCountFlags,
    pub usage: vk::ImageUsageFlags,
    pub aspect: vk::ImageAspectFlags,
    /// Mip levels (1 for every target; a texture's chain).
    pub mip_levels: u32,
    /// Linear tiling in mapped host-visible memory, so the host reads the texels in place
    /// (see [`Device::renders_into_host_memory`]).
    pub host_readable: bool,
    /// `Some(n)`: an array of `n` layers, its view a 2D array (shadow maps); `None`: one
    /// layer and a 2D view.
    pub array_layers: Option<u32>,
}

/// A `VkImage`, its allocation and a view of the whole image.
pub(crate) struct Image {
    view: vk::ImageView,
    raw: vk::Image,
    allocation: Option<Allocation>,
    /// Where the texels lie in the allocation, for host-readable images.
    row_layout: Option<vk::SubresourceLayout>,
    pub desc: ImageDesc,
    // Declared last: the device must outlive the image.
    device: Arc<Device>,
}

impl Image {
    pub fn new(device: &Arc<Device>, name: &str, desc: ImageDesc) -> Result<Self> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(desc.mip_levels.max(1))
            .array_layers(desc.array_layers.unwrap_or(1).max(1))
            .samples(desc.samples)
            .tiling(if desc.host_readable {
                vk::ImageTiling::LINEAR
            } else {
                vk::ImageTiling::OPTIMAL
            })
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        device.fault("vkCreateImage")?;
        // SAFETY: valid create info; wrapped at once so a later `?` frees it.
        let raw =
            unsafe { device.raw.create_image(&info, None) }.map_err(|result| match result {
                vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
                    crate::Error::Allocation {
                        what: format!("{name} ({}x{})", desc.width, desc.height),
                        message: result.to_string(),
                    }
                }
                result => crate::Error::Vulkan {
                    call: "vkCreateImage",
                    result: result.into(),
                },
            })?;
        device.live.made(Kind::Image);
        let mut image = Image {
            view: vk::ImageView::null(),
            raw,
            allocation: None,
            row_layout: None,
            desc,
            device: device.clone(),
        };
        // SAFETY: raw is a live image of this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        device.fault("allocate image memory")?;
        let alloc = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: if desc.host_readable {
                    MemoryLocation::GpuToCpu
                } else {
                    MemoryLocation::GpuOnly
                },
                linear: desc.host_readable,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| allocation(&format!("{name} ({}x{})", desc.width, desc.height), e))?;
        image.allocation = Some(alloc);
        device.fault("vkBindImageMemory")?;
        let alloc = image.allocation.as_ref().expect("invariant: set above");
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        let bound = unsafe {
            device
                .raw
                .bind_image_memory(raw, alloc.memory(), alloc.offset())
        };
        bound.ctx("vkBindImageMemory")?;
        if desc.host_readable {
            let subresource = vk::ImageSubresource {
                aspect_mask: desc.aspect,
                mip_level: 0,
                array_layer: 0,
            };
            // SAFETY: the image is linear-tiled and bound; the subresource exists.
            image.row_layout =
                Some(unsafe { device.raw.get_image_subresource_layout(raw, subresource) });
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(if desc.array_layers.is_some() {
                vk::ImageViewType::TYPE_2D_ARRAY
            } else {
                vk::ImageViewType::TYPE_2D
            })
            .format(desc.format)
            .subresource_range(Self::range(&desc));
        device.fault("vkCreateImageView")?;
        // SAFETY: the image is bound to memory; the view is destroyed before it in Drop.
        image.view =
            unsafe { device.raw.create_image_view(&view_info, None) }.ctx("vkCreateImageView")?;
        device.live.made(Kind::ImageView);
        Ok(image)
    }

    /// The whole of an image of `desc`: every mip level of every layer.
    pub fn range(desc: &ImageDesc) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: desc.aspect,
            base_mip_level: 0,
            level_count: desc.mip_levels.max(1),
            base_array_layer: 0,
            layer_count: desc.array_layers.unwrap_or(1).max(1),
        }
    }

    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// A host-readable image's texels as mapped, and the bytes from one row to the next.
    pub fn mapped_texels(&self) -> Option<(&[u8], usize)> {
        let layout = self.row_layout?;
        let bytes = self.allocation.as_ref()?.mapped_slice()?;
        let start = usize::try_from(layout.offset).ok()?;
        let end = start.checked_add(usize::try_from(layout.size).ok()?)?;
        Some((
            bytes.get(start..end)?,
            usize::try_from(layout.row_pitch).ok()?,
        ))
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        if self.view != vk::ImageView::null() {
            // SAFETY: no submission using the view is pending; destroyed once.
            unsafe { self.device.raw.destroy_image_view(self.view, None) };
            self.device.live.freed(Kind::ImageView);
        }
        // SAFETY: as above, for the image.
        unsafe { self.device.raw.destroy_image(self.raw, None) };
        self.device.live.freed(Kind::Image);
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}
