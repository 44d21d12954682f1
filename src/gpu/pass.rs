//! One offscreen pass, described once and recorded from the description: the layout
//! transitions into it, dynamic rendering with its attachments, the viewport and scissor,
//! the draws, and the readback it ends with. Every place that draws (a scene's frames,
//! `gpu::core`'s passes) records through here, so the barriers are derived in one place.
//!
//! Not a render graph: sheen draws one pass per frame, and the frame's fence (waited for
//! before its resources are touched again) orders it against the next.

use super::barrier::{image_barrier, pipeline_barrier, record_host_read, record_readback};
use super::buffer::Buffer;
use super::commands::Timestamps;
use super::context::Device;
use super::image::Image;
use ash::vk;

/// How the host gets the pixels of the pass.
pub(crate) enum Readback<'a> {
    /// Copy the target into this host-visible buffer with tight rows (the GPU path).
    Copy(&'a Buffer),
    /// The target is linear and host-visible: make it readable where it is.
    InPlace,
}

/// The attachments of a pass and what happens to them.
pub(crate) struct Pass<'a> {
    /// The single-sampled colour image that is read back.
    pub target: &'a Image,
    /// A multisampled colour image rendered into and resolved (averaged) into `target`.
    pub msaa: Option<&'a Image>,
    /// A depth image, cleared to 0 (reverse-Z) and discarded after the pass.
    pub depth: Option<&'a Image>,
    /// The colour every pixel starts as.
    pub clear: [f32; 4],
    pub readback: Readback<'a>,
    /// Timestamps around the pass: the start before the first barrier, the end after
    /// rendering and before the readback.
    pub timestamps: Option<&'a Timestamps>,
}

const COLOR_STAGE: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
const COLOR_WRITE: vk::AccessFlags2 = vk::AccessFlags2::COLOR_ATTACHMENT_WRITE;

impl Pass<'_> {
    /// Records the whole pass into `cb`, with `draw` recording the draws inside it.
    pub fn record(&self, device: &Device, cb: vk::CommandBuffer, draw: impl FnOnce()) {
        let raw = &device.raw;
        if let Some(ts) = self.timestamps {
            ts.reset(cb);
            // Before the barrier: lavapipe records a timestamp when it rasterizes the batch
            // it was binned into, and its barriers close a batch, so here the start is taken
            // before the draws' vertex processing and binning rather than after.
            ts.write(cb, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        pipeline_barrier(device, cb, &self.barriers(), &[]);
        let clear = vk::ClearValue {
            color: vk::ClearColorValue {
                float32: self.clear,
            },
        };
        let color = vk::RenderingAttachmentInfo::default()
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(clear);
        let color = match self.msaa {
            Some(m) => color
                .image_view(m.view())
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(self.target.view())
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            None => color.image_view(self.target.view()),
        };
        let colors = [color];
        let depth = self.depth.map(|d| {
            vk::RenderingAttachmentInfo::default()
                .image_view(d.view())
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0,
                    },
                })
        });
        let (w, h) = (self.target.desc.width, self.target.desc.height);
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D {
                width: w,
                height: h,
            },
        };
        let mut rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colors);
        if let Some(d) = &depth {
            rendering = rendering.depth_attachment(d);
        }
        // SAFETY: cb is recording; the attachments are in the layouts the barriers set.
        unsafe { raw.cmd_begin_rendering(cb, &rendering) };
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: w as f32,
            height: h as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: every pipeline sheen builds declares a dynamic viewport.
        unsafe { raw.cmd_set_viewport(cb, 0, &[viewport]) };
        // SAFETY: as above, for the scissor.
        unsafe { raw.cmd_set_scissor(cb, 0, &[area]) };
        draw();
        // SAFETY: matches cmd_begin_rendering above.
        unsafe { raw.cmd_end_rendering(cb) };
        if let Some(ts) = self.timestamps {
            ts.write(cb, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
        }
        match self.readback {
            Readback::Copy(buffer) => record_readback(device, cb, self.target, buffer),
            Readback::InPlace => record_host_read(device, cb, self.target),
        }
    }

    /// Every attachment from `UNDEFINED` (its contents are discarded) into its attachment
    /// layout. The source scopes order this pass after the previous pass on the same
    /// images: its attachment writes and the copy out of the target.
    fn barriers(&self) -> Vec<vk::ImageMemoryBarrier2<'static>> {
        let depth_stage = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let mut barriers = vec![image_barrier(
            self.target,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::PipelineStageFlags2::COPY | COLOR_STAGE,
            COLOR_WRITE,
            COLOR_STAGE,
            COLOR_WRITE,
        )];
        if let Some(d) = self.depth {
            barriers.push(image_barrier(
                d,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                depth_stage,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                depth_stage,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
            ));
        }
        if let Some(m) = self.msaa {
            barriers.push(image_barrier(
                m,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                COLOR_STAGE,
                COLOR_WRITE,
                COLOR_STAGE,
                COLOR_WRITE,
            ));
        }
        barriers
    }
}
