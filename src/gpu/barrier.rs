//! Synchronization2 barriers and the readback sequences an offscreen pass ends with: a copy
//! into a readback buffer, or (for a host-readable target) a barrier to host reads.

use super::buffer::Buffer;
use super::context::Device;
use super::image::Image;
use ash::vk;

/// A whole-image layout transition (every mip level) with its two synchronization scopes.
pub(crate) fn image_barrier(
    img: &Image,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(img.raw())
        .subresource_range(Image::range(&img.desc))
}

/// Records one `vkCmdPipelineBarrier2` with the given barriers.
pub(crate) fn pipeline_barrier(
    device: &Device,
    cb: vk::CommandBuffer,
    images: &[vk::ImageMemoryBarrier2<'_>],
    buffers: &[vk::BufferMemoryBarrier2<'_>],
) {
    let dep = vk::DependencyInfo::default()
        .image_memory_barriers(images)
        .buffer_memory_barriers(buffers);
    // SAFETY: cb is recording outside a rendering scope; the barriers name live resources.
    unsafe { device.raw.cmd_pipeline_barrier2(cb, &dep) };
}

/// After rendering into `target` (in `COLOR_ATTACHMENT_OPTIMAL`): transition it for transfer,
/// copy it into `readback` with tight rows (row 0 at the top), and make the copy visible to
/// host reads once the submission's fence has been waited for.
pub(crate) fn record_readback(
    device: &Device,
    cb: vk::CommandBuffer,
    target: &Image,
    readback: &Buffer,
) {
    let to_transfer = image_barrier(
        target,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        vk::PipelineStageFlags2::COPY,
        vk::AccessFlags2::TRANSFER_READ,
    );
    pipeline_barrier(device, cb, &[to_transfer], &[]);
    let region = vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: target.desc.width,
            height: target.desc.height,
            depth: 1,
        },
    };
    // SAFETY: the image is in TRANSFER_SRC_OPTIMAL (barrier above); the buffer was sized for
    // the image with tight rows.
    unsafe {
        device.raw.cmd_copy_image_to_buffer(
            cb,
            target.raw(),
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            readback.raw(),
            &[region],
        )
    };
    let to_host = vk::BufferMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .buffer(readback.raw())
        .offset(0)
        .size(vk::WHOLE_SIZE);
    pipeline_barrier(device, cb, &[], &[to_host]);
}

/// After rendering into a host-readable (linear, host-visible) `target`: make the attachment
/// writes visible to host reads, in the `GENERAL` layout host access needs.
pub(crate) fn record_host_read(device: &Device, cb: vk::CommandBuffer, target: &Image) {
    let to_host = image_barrier(
        target,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        vk::ImageLayout::GENERAL,
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        vk::PipelineStageFlags2::HOST,
        vk::AccessFlags2::HOST_READ,
    );
    pipeline_barrier(device, cb, &[to_host], &[]);
}
