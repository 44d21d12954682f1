//! One offscreen pass, described once and recorded from the description: the layout
//! transitions into it, dynamic rendering with its attachments, the viewport and scissor,
//! the draws, and the readback it ends with. Every place that draws (a scene's frames,
//! `gpu::core`'s passes) records through here, so the barriers are derived in one place.
//!
//! Not a render graph: sheen draws one pass per frame, and the frame's fence (waited for
//! before its resources are touched again) orders it against the next. On a CPU device a
//! big scene's first frame is recorded as several render passes in a row ([`Renderings`]).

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

/// One output layer's attachment in a pass (`gpu::layer_targets`): drawn, resolved by
/// sample 0 where multisampled, and read back like the colour target.
pub(crate) struct LayerPass<'a> {
    /// The single-sampled image that is read back.
    pub target: &'a Image,
    /// A multisampled image drawn into and resolved into `target` by sample 0.
    pub msaa: Option<&'a Image>,
    /// The raw bits every pixel starts as: the layer's background.
    pub clear: [u32; 4],
    pub readback: Readback<'a>,
}

impl LayerPass<'_> {
    /// The image drawn into.
    fn drawn(&self) -> &Image {
        self.msaa.unwrap_or(self.target)
    }
}

/// The attachments of a pass and what happens to them.
pub(crate) struct Pass<'a> {
    /// The single-sampled colour image that is read back.
    pub target: &'a Image,
    /// The output layers' attachments, at colour locations 1 and on (empty: colour alone).
    pub layers: &'a [LayerPass<'a>],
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
    /// The render passes the draws are split over ([`Renderings`]; 0 counts as 1).
    pub passes: u32,
    /// Work the frame does before its pass, inside its timing: the shadow maps
    /// ([`super::shadow`]).
    pub before: Option<&'a dyn Fn(vk::CommandBuffer)>,
}

/// The render passes of one [`Pass`], recorded one after another: the first clears the
/// attachments, each later one loads what the one before stored, and only the last
/// resolves the multisampled image and discards depth.
///
/// A frame split this way draws the same triangles in the same order into the same
/// attachments, so its image is the same bit for bit. Why split: lavapipe bins a whole
/// pass before it rasterizes any of it, into frame storage it takes fresh, page by page, for
/// a scene's first frame. Each of several passes needs only its share of that storage (most
/// of the gain, and of the peak it saves), and its tiles are rasterized while the next
/// pass is binned (docs/performance.md, "A frame in several render passes").
pub(crate) struct Renderings<'a> {
    pass: &'a Pass<'a>,
    device: &'a Device,
    cb: vk::CommandBuffer,
    at: u32,
}

impl Renderings<'_> {
    /// Ends this render pass and begins the next, if the pass has one left.
    pub fn next(&mut self) {
        if self.at + 1 >= self.pass.passes.max(1) {
            return;
        }
        let raw = &self.device.raw;
        // SAFETY: matches the cmd_begin_rendering of `begin`.
        unsafe { raw.cmd_end_rendering(self.cb) };
        let pass = self.pass;
        let depth_stage = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let depth_access = vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ;
        let color_access = COLOR_WRITE | vk::AccessFlags2::COLOR_ATTACHMENT_READ;
        let color = pass.msaa.unwrap_or(pass.target);
        let layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let mut barriers: Vec<_> = std::iter::once(color)
            .chain(pass.layers.iter().map(LayerPass::drawn))
            .map(|image| {
                image_barrier(
                    image,
                    layout,
                    layout,
                    COLOR_STAGE,
                    COLOR_WRITE,
                    COLOR_STAGE,
                    color_access,
                )
            })
            .collect();
        if let Some(d) = pass.depth {
            let layout = vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL;
            barriers.push(image_barrier(
                d,
                layout,
                layout,
                depth_stage,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                depth_stage,
                depth_access,
            ));
        }
        pipeline_barrier(self.device, self.cb, &barriers, &[]);
        self.at += 1;
        self.begin();
    }

    /// Begins render pass `self.at`, with the viewport and scissor over the target.
    fn begin(&self) {
        let (pass, raw, cb) = (self.pass, &self.device.raw, self.cb);
        let ops = Ops::of(self.at, pass.passes, pass.msaa.is_some());
        let clear = vk::ClearValue {
            color: vk::ClearColorValue {
                float32: pass.clear,
            },
        };
        let color = vk::RenderingAttachmentInfo::default()
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(ops.load)
            .store_op(ops.color_store)
            .clear_value(clear);
        let color = match pass.msaa {
            Some(m) if ops.resolve => color
                .image_view(m.view())
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(pass.target.view())
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            Some(m) => color.image_view(m.view()),
            None => color.image_view(pass.target.view()),
        };
        let mut colors = vec![color];
        for layer in pass.layers {
            let info = vk::RenderingAttachmentInfo::default()
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(ops.load)
                .store_op(ops.color_store)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue {
                        uint32: layer.clear,
                    },
                });
            colors.push(match layer.msaa {
                // Integer attachments resolve by sample 0: ids are never averaged.
                Some(m) if ops.resolve => info
                    .image_view(m.view())
                    .resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                    .resolve_image_view(layer.target.view())
                    .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
                Some(m) => info.image_view(m.view()),
                None => info.image_view(layer.target.view()),
            });
        }
        let depth = pass.depth.map(|d| {
            vk::RenderingAttachmentInfo::default()
                .image_view(d.view())
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(ops.load)
                .store_op(ops.depth_store)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0,
                    },
                })
        });
        let (w, h) = (pass.target.desc.width, pass.target.desc.height);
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
    }
}

/// What render pass `at` of a [`Pass`] does with its attachments: the first clears them
/// and each later one loads what the one before stored; the last resolves a multisampled
/// image into the target, and discards depth and the multisampled image, which nothing
/// reads after it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Ops {
    load: vk::AttachmentLoadOp,
    /// For the image drawn into: the multisampled one, or else the target.
    color_store: vk::AttachmentStoreOp,
    resolve: bool,
    depth_store: vk::AttachmentStoreOp,
}

impl Ops {
    fn of(at: u32, passes: u32, msaa: bool) -> Ops {
        let last = at + 1 >= passes.max(1);
        let keep = |kept| {
            if kept {
                vk::AttachmentStoreOp::STORE
            } else {
                vk::AttachmentStoreOp::DONT_CARE
            }
        };
        Ops {
            load: if at == 0 {
                vk::AttachmentLoadOp::CLEAR
            } else {
                vk::AttachmentLoadOp::LOAD
            },
            // A single-sampled target is read back after the last pass.
            color_store: keep(!last || !msaa),
            resolve: msaa && last,
            depth_store: keep(!last),
        }
    }
}

/// A stretch of one draw's triangles in a frame split over render passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Piece {
    /// Which draw.
    pub draw: usize,
    /// Its first triangle, counted from the draw's first.
    pub start: u32,
    pub count: u32,
    /// Whether the piece begins the next render pass.
    pub new_pass: bool,
}

/// Draws of `triangles[i]` triangles each, in order, cut into pieces over at most
/// `passes` render passes of equal triangle counts (the last may have fewer). Draws without
/// triangles have no piece.
pub(crate) fn split_draws(triangles: &[u32], passes: u32) -> Vec<Piece> {
    let total: u64 = triangles.iter().map(|&t| u64::from(t)).sum();
    let per = total.div_ceil(u64::from(passes.max(1))).max(1);
    let mut pieces = Vec::with_capacity(triangles.len() + passes as usize);
    let (mut left, mut new_pass) = (per, false);
    for (draw, &count) in triangles.iter().enumerate() {
        let mut start = 0;
        while start < count {
            let n = (u64::from(count - start)).min(left) as u32;
            pieces.push(Piece {
                draw,
                start,
                count: n,
                new_pass,
            });
            new_pass = false;
            start += n;
            left -= u64::from(n);
            if left == 0 {
                (left, new_pass) = (per, true);
            }
        }
    }
    pieces
}

const COLOR_STAGE: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
const COLOR_WRITE: vk::AccessFlags2 = vk::AccessFlags2::COLOR_ATTACHMENT_WRITE;

impl Pass<'_> {
    /// Records the whole pass into `cb`, with `draw` recording the draws inside it, over
    /// `self.passes` render passes that it moves through with [`Renderings::next`].
    pub fn record(
        &self,
        device: &Device,
        cb: vk::CommandBuffer,
        draw: impl FnOnce(&mut Renderings<'_>),
    ) {
        if let Some(ts) = self.timestamps {
            ts.reset(cb);
            // Before the barrier: lavapipe records a timestamp when it rasterizes the batch
            // it was binned into, and its barriers close a batch, so here the start is taken
            // before the draws' vertex processing and binning rather than after.
            ts.write(cb, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        if let Some(before) = self.before {
            before(cb);
        }
        pipeline_barrier(device, cb, &self.barriers(), &[]);
        let mut renderings = Renderings {
            pass: self,
            device,
            cb,
            at: 0,
        };
        renderings.begin();
        draw(&mut renderings);
        while renderings.at + 1 < self.passes.max(1) {
            renderings.next();
        }
        // SAFETY: matches the last cmd_begin_rendering of `renderings`.
        unsafe { device.raw.cmd_end_rendering(cb) };
        if let Some(ts) = self.timestamps {
            ts.write(cb, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
        }
        let readbacks = std::iter::once((self.target, &self.readback))
            .chain(self.layers.iter().map(|l| (l.target, &l.readback)));
        for (target, readback) in readbacks {
            match readback {
                Readback::Copy(buffer) => record_readback(device, cb, target, buffer),
                Readback::InPlace => record_host_read(device, cb, target),
            }
        }
    }

    /// Every attachment from `UNDEFINED` (its contents are discarded) into its attachment
    /// layout. The source scopes order this pass after the previous pass on the same
    /// images: its attachment writes and the copy out of the target.
    fn barriers(&self) -> Vec<vk::ImageMemoryBarrier2<'static>> {
        let depth_stage = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let targets = std::iter::once(self.target).chain(self.layers.iter().map(|l| l.target));
        let mut barriers: Vec<_> = targets
            .map(|target| {
                image_barrier(
                    target,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::PipelineStageFlags2::COPY | COLOR_STAGE,
                    COLOR_WRITE,
                    COLOR_STAGE,
                    COLOR_WRITE,
                )
            })
            .collect();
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
        let multisampled = self
            .msaa
            .into_iter()
            .chain(self.layers.iter().filter_map(|l| l.msaa));
        for m in multisampled {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_pass_stores_what_the_next_loads_and_the_last_leaves_the_image() {
        use vk::{AttachmentLoadOp as Load, AttachmentStoreOp as Store};
        for passes in 1..6 {
            for msaa in [false, true] {
                let ops: Vec<Ops> = (0..passes).map(|at| Ops::of(at, passes, msaa)).collect();
                let case = format!("{passes} passes, msaa {msaa}: {ops:?}");
                assert_eq!(ops[0].load, Load::CLEAR, "{case}");
                for w in ops.windows(2) {
                    assert_eq!(w[1].load, Load::LOAD, "{case}");
                    assert_eq!(w[0].color_store, Store::STORE, "{case}");
                    assert_eq!(w[0].depth_store, Store::STORE, "{case}");
                    assert!(!w[0].resolve, "{case}");
                }
                let last = ops[ops.len() - 1];
                assert_eq!(last.depth_store, Store::DONT_CARE, "{case}");
                // The target holds the image: resolved into, or drawn into and stored.
                if msaa {
                    assert!(
                        last.resolve && last.color_store == Store::DONT_CARE,
                        "{case}"
                    );
                } else {
                    assert!(!last.resolve && last.color_store == Store::STORE, "{case}");
                }
            }
        }
        // Passes counted as 0 are one.
        assert_eq!(Ops::of(0, 0, true), Ops::of(0, 1, true));
    }

    #[test]
    fn draws_split_into_equal_passes_in_order() {
        for (triangles, passes) in [
            (vec![10u32], 1u32),
            (vec![10], 3),
            (vec![10], 10),
            (vec![10], 50),
            (vec![3, 0, 7, 1, 9], 4),
            (vec![0, 0], 3),
            (vec![1, 1, 1, 1], 2),
            (vec![100_000, 250_000, 1], 8),
        ] {
            let pieces = split_draws(&triangles, passes);
            let case = format!("{triangles:?} over {passes}");
            // Every triangle once, in draw order and in order within a draw.
            let mut next = vec![0u32; triangles.len()];
            let mut last_draw = 0;
            for p in &pieces {
                assert!(p.count > 0, "{case}: {p:?}");
                assert!(p.draw >= last_draw, "{case}: {p:?}");
                assert_eq!(p.start, next[p.draw], "{case}: {p:?}");
                next[p.draw] += p.count;
                last_draw = p.draw;
            }
            assert_eq!(next, triangles, "{case}");
            // Passes of equal size but the last, never more than asked for.
            let total: u32 = triangles.iter().sum();
            let mut sizes = vec![];
            for p in &pieces {
                if p.new_pass || sizes.is_empty() {
                    sizes.push(0);
                }
                *sizes.last_mut().unwrap() += p.count;
            }
            assert!(!pieces.first().is_some_and(|p| p.new_pass), "{case}");
            assert!(sizes.len() as u32 <= passes.max(1), "{case}: {sizes:?}");
            let per = total.div_ceil(passes.max(1));
            if let Some((last, full)) = sizes.split_last() {
                assert!(full.iter().all(|&s| s == per), "{case}: {sizes:?}");
                assert!(*last <= per && *last > 0, "{case}: {sizes:?}");
            }
        }
    }
}
