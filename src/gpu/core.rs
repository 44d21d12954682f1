//! The Vulkan layer on its own, for engines that want sheen's core but not its scene model.
//!
//! Ownership model: a [`Context`] owns the instance, device, queue and allocator behind an
//! `Arc`; every object made from it ([`HostBuffer`], [`Target`], [`ShaderPipeline`]) holds
//! a clone of that `Arc`, so objects may be dropped in any order and the device is destroyed
//! only after the last of them. Each object frees its Vulkan handles and memory in `Drop`.
//! All work is recorded, submitted and waited for inside [`Context::draw`], so nothing an
//! object owns is ever in use when it is dropped.
//!
//! The layer is deliberately small: host-visible buffers, colour targets with readback,
//! graphics pipelines from your SPIR-V with push constants, and one offscreen pass. `vk`
//! (ash's Vulkan types) is re-exported here, and only here, for formats and vertex layouts.

use super::buffer::Buffer;
use super::commands::OneShots;
use super::context::{ContextOptions, Device, DeviceInfo};
use super::error::VkResultExt;
use super::image::{Image, ImageDesc};
use super::pass::{Pass, Readback};
use super::pipeline::{create_graphics_pipeline, GraphicsState, ShaderModule};
use super::shaders;
use crate::image::{Image as OutImage, Pixels};
use crate::{Error, Result};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// ash's Vulkan types, for formats, usages and vertex layouts.
pub use ash::vk;

/// A Vulkan device with its queue and allocator.
///
/// `Send + Sync`: share it between threads freely. Each [`Context::draw`] records into a
/// command buffer of its own and submits under the queue's lock.
pub struct Context {
    one_shots: OneShots,
    device: Arc<Device>,
}

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Context>();
    shared::<HostBuffer>();
    shared::<Target>();
    shared::<ShaderPipeline>();
};

impl Context {
    /// Creates the instance and device (validation and device choice as for rendering).
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let device = Device::new(options)?;
        Ok(Context {
            one_shots: OneShots::new(&device),
            device,
        })
    }

    /// The device in use.
    pub fn info(&self) -> &DeviceInfo {
        &self.device.info
    }

    /// Builds the least pipeline (one triangle of one colour over the whole target, no
    /// vertex buffer, no descriptors), draws it once into an 8x8 target and waits: the
    /// least any first image costs above creating the device, which `sheen devices --open
    /// --draw` measures. On lavapipe a first draw compiles, whatever the shaders.
    pub fn draw_least(&self) -> Result<OutImage> {
        let format = vk::Format::R8G8B8A8_UNORM;
        let pipeline = ShaderPipeline::new(
            self,
            &PipelineSpec {
                vertex: shaders::LEAST_VERT,
                fragment: shaders::LEAST_FRAG,
                color_format: format,
                vertex_stride: 0,
                attributes: vec![],
                push_constant_bytes: 0,
            },
        )?;
        let mut target = Target::new(self, 8, 8, format)?;
        let draw = DrawCall {
            pipeline: &pipeline,
            vertices: None,
            vertex_count: 3,
            push_constants: &[],
        };
        self.draw(&mut target, [0.0; 4], &[draw])
    }

    /// Validation messages since the last call (empty without validation).
    pub fn take_messages(&self) -> Vec<String> {
        self.device.take_messages()
    }
}

/// A host-visible buffer (vertex data, say), written from the CPU.
pub struct HostBuffer {
    buffer: Buffer,
}

impl HostBuffer {
    /// A buffer holding `data`, usable as `usage`.
    pub fn new(
        ctx: &Context,
        name: &str,
        usage: vk::BufferUsageFlags,
        data: &[u8],
    ) -> Result<Self> {
        Ok(HostBuffer {
            buffer: Buffer::with_data(&ctx.device, name, usage, data)?,
        })
    }
}

/// An offscreen colour target with its readback buffer.
pub struct Target {
    readback: Buffer,
    image: Image,
    format: vk::Format,
}

impl Target {
    /// A `width x height` target of `format` (`R8G8B8A8_UNORM` or `R32G32B32A32_SFLOAT`).
    pub fn new(ctx: &Context, width: u32, height: u32, format: vk::Format) -> Result<Self> {
        let texel = match format {
            vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => 4,
            vk::Format::R32G32B32A32_SFLOAT => 16,
            other => {
                return Err(Error::Usage(format!(
                "target format {other:?}: use R8G8B8A8_UNORM, R8G8B8A8_SRGB or R32G32B32A32_SFLOAT"
            )))
            }
        };
        let desc = ImageDesc {
            mip_levels: 1,
            width,
            height,
            format,
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            host_readable: false,
            array_layers: None,
        };
        let image = Image::new(&ctx.device, "target", desc)?;
        let readback = Buffer::new(
            &ctx.device,
            "target readback",
            u64::from(width) * u64::from(height) * texel,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Target {
            readback,
            image,
            format,
        })
    }
}

/// What a [`ShaderPipeline`] is made of.
pub struct PipelineSpec<'a> {
    /// Vertex shader SPIR-V.
    pub vertex: &'a [u32],
    /// Fragment shader SPIR-V.
    pub fragment: &'a [u32],
    /// The colour target's format.
    pub color_format: vk::Format,
    /// Bytes per vertex of binding 0 (0: no vertex buffer).
    pub vertex_stride: u32,
    /// Attributes of binding 0.
    pub attributes: Vec<vk::VertexInputAttributeDescription>,
    /// Bytes of push constants visible to both stages (0 ..= 128).
    pub push_constant_bytes: u32,
}

/// A graphics pipeline built from your shaders: triangle lists, no depth, no blending.
pub struct ShaderPipeline {
    raw: vk::Pipeline,
    layout: vk::PipelineLayout,
    push_bytes: u32,
    device: Arc<Device>,
}

impl ShaderPipeline {
    /// Builds the pipeline.
    pub fn new(ctx: &Context, spec: &PipelineSpec<'_>) -> Result<Self> {
        let device = &ctx.device;
        if spec.push_constant_bytes > device.properties.limits.max_push_constants_size {
            return Err(Error::Usage(format!(
                "{} push-constant bytes exceed the device's {}",
                spec.push_constant_bytes, device.properties.limits.max_push_constants_size
            )));
        }
        let stages_flags = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(stages_flags)
            .offset(0)
            .size(spec.push_constant_bytes)];
        let layout_info = if spec.push_constant_bytes > 0 {
            vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&ranges)
        } else {
            vk::PipelineLayoutCreateInfo::default()
        };
        device.fault("vkCreatePipelineLayout")?;
        // SAFETY: valid create info; wrapped at once into `pipeline` below, whose Drop frees it.
        let layout = unsafe { device.raw.create_pipeline_layout(&layout_info, None) }
            .ctx("vkCreatePipelineLayout")?;
        let mut pipeline = ShaderPipeline {
            raw: vk::Pipeline::null(),
            layout,
            push_bytes: spec.push_constant_bytes,
            device: device.clone(),
        };
        let vs = ShaderModule::new(device, spec.vertex)?;
        let fs = ShaderModule::new(device, spec.fragment)?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.raw)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.raw)
                .name(c"main"),
        ];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: spec.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let vertex_input = if spec.vertex_stride > 0 {
            vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&bindings)
                .vertex_attribute_descriptions(&spec.attributes)
        } else {
            vk::PipelineVertexInputStateCreateInfo::default()
        };
        pipeline.raw = create_graphics_pipeline(
            device,
            &GraphicsState {
                stages: &stages,
                vertex_input: &vertex_input,
                samples: vk::SampleCountFlags::TYPE_1,
                color_format: Some(spec.color_format),
                layer_formats: &[],
                depth_format: None,
                layout,
                cache: vk::PipelineCache::null(),
            },
        )?;
        device.live.made(super::live::Kind::Pipeline);
        Ok(pipeline)
    }
}

impl Drop for ShaderPipeline {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        if self.raw != vk::Pipeline::null() {
            // SAFETY: no submission using it is pending (Context::draw waits).
            unsafe { self.device.raw.destroy_pipeline(self.raw, None) };
            self.device.live.freed(super::live::Kind::Pipeline);
        }
        // SAFETY: as above, for the layout.
        unsafe { self.device.raw.destroy_pipeline_layout(self.layout, None) };
    }
}

/// One draw of [`Context::draw`].
pub struct DrawCall<'a> {
    /// The pipeline.
    pub pipeline: &'a ShaderPipeline,
    /// Vertex buffer for binding 0, if the pipeline reads one.
    pub vertices: Option<&'a HostBuffer>,
    /// Vertices to draw.
    pub vertex_count: u32,
    /// Push-constant bytes (as many as the pipeline declared).
    pub push_constants: &'a [u8],
}

impl Context {
    /// Clears `target` to `clear`, runs `draws` in order, waits, and reads the target back.
    pub fn draw(
        &self,
        target: &mut Target,
        clear: [f32; 4],
        draws: &[DrawCall<'_>],
    ) -> Result<OutImage> {
        let device = &self.device;
        let raw = &device.raw;
        for d in draws {
            if d.push_constants.len() != d.pipeline.push_bytes as usize {
                return Err(Error::Usage(format!(
                    "{} push-constant bytes for a pipeline that declares {}",
                    d.push_constants.len(),
                    d.pipeline.push_bytes
                )));
            }
        }
        let (w, h) = (target.image.desc.width, target.image.desc.height);
        let pass = Pass {
            layers: &[],
            target: &target.image,
            msaa: None,
            depth: None,
            clear,
            readback: Readback::Copy(&target.readback),
            timestamps: None,
            passes: 1,
            before: None,
        };
        self.one_shots.run(|cb| {
            pass.record(device, cb, |_| {
                for d in draws {
                    // SAFETY: the pipeline renders to this target's format (the caller's spec).
                    unsafe {
                        raw.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, d.pipeline.raw)
                    };
                    if !d.push_constants.is_empty() {
                        // SAFETY: the length matches the declared range (checked above).
                        unsafe {
                            raw.cmd_push_constants(
                                cb,
                                d.pipeline.layout,
                                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                                0,
                                d.push_constants,
                            )
                        };
                    }
                    if let Some(v) = d.vertices {
                        // SAFETY: host writes before submission are visible to the device.
                        unsafe { raw.cmd_bind_vertex_buffers(cb, 0, &[v.buffer.raw()], &[0]) };
                    }
                    // SAFETY: the draw reads only the bound buffer.
                    unsafe { raw.cmd_draw(cb, d.vertex_count, 1, 0, 0) };
                }
            });
            Ok(())
        })?;
        let bytes = target.readback.mapped();
        let pixels = if target.format == vk::Format::R32G32B32A32_SFLOAT {
            Pixels::Rgba32F(bytemuck::pod_collect_to_vec(bytes))
        } else {
            Pixels::Rgba8(bytes.to_vec())
        };
        let encoding = if target.format == vk::Format::R8G8B8A8_SRGB {
            crate::scene::Encoding::Srgb
        } else {
            crate::scene::Encoding::Linear
        };
        Ok(OutImage {
            width: w,
            height: h,
            pixels,
            encoding,
        })
    }
}

#[cfg(test)]
mod least {
    use super::*;

    /// The least draw must really draw, or what `sheen devices --open --draw` times is not
    /// a draw: shaders/least.frag writes opaque black over the clear to transparent black.
    #[test]
    fn the_least_draw_covers_its_target_and_is_valid() {
        let ctx = Context::new(&ContextOptions {
            validate: true,
            ..ContextOptions::default()
        })
        .expect("a Vulkan device with validation");
        let image = ctx.draw_least().expect("the least draw");
        let Pixels::Rgba8(px) = &image.pixels else {
            panic!("an 8-bit target")
        };
        assert_eq!(px.len(), 8 * 8 * 4);
        for (i, p) in px.chunks(4).enumerate() {
            assert_eq!(p, [0, 0, 0, 255], "pixel {i}");
        }
        let messages = ctx.take_messages();
        assert!(messages.is_empty(), "{messages:?}");
    }
}

#[cfg(test)]
mod fault_walk {
    //! The standalone layer's error paths, walked as `renderer`'s are: every creation,
    //! recording, submit and wait step of building a pipeline, a vertex buffer and a target
    //! and drawing into it fails in turn; each failure is an error naming the step, the
    //! validation layer stays silent through the device's destruction, and the context
    //! draws the same image again.

    use super::*;

    mod spirv {
        #![allow(dead_code)]
        include!(concat!(env!("OUT_DIR"), "/example_shaders.rs"));
    }

    fn draw_once(ctx: &Context) -> Result<OutImage> {
        let format = vk::Format::R8G8B8A8_UNORM;
        let pipeline = ShaderPipeline::new(
            ctx,
            &PipelineSpec {
                vertex: spirv::GRADIENT_VERT,
                fragment: spirv::GRADIENT_FRAG,
                color_format: format,
                vertex_stride: 0,
                attributes: vec![],
                push_constant_bytes: 16,
            },
        )?;
        // Unused by the gradient shader, but made and bound like an engine's vertex buffer.
        let unused = HostBuffer::new(
            ctx,
            "vertices",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            &[0; 64],
        )?;
        let mut target = Target::new(ctx, 32, 16, format)?;
        let push = [0u8; 16];
        let draw = |vertices| DrawCall {
            pipeline: &pipeline,
            vertices,
            vertex_count: 3,
            push_constants: &push,
        };
        ctx.draw(&mut target, [0.0; 4], &[draw(None), draw(Some(&unused))])
    }

    #[test]
    fn every_failure_point_of_the_standalone_layer_is_clean() {
        let context = || {
            Context::new(&ContextOptions {
                validate: true,
                ..ContextOptions::default()
            })
            .expect("a Vulkan device with validation")
        };
        let expected = draw_once(&context()).expect("an unarmed draw");
        let mut steps = std::collections::BTreeSet::new();
        for n in 0.. {
            let ctx = context();
            let log = ctx.device.instance.log.clone();
            ctx.device.faults.arm(n);
            let result = draw_once(&ctx);
            let hit = ctx.device.faults.hit();
            ctx.device.faults.disarm();
            let Some(step) = hit else {
                assert!(result.is_ok(), "{:?}", result.err());
                break;
            };
            steps.insert(step);
            let err = result
                .err()
                .unwrap_or_else(|| panic!("step {n} ({step}) did not fail"));
            assert!(err.to_string().contains(step), "step {n} ({step}): {err}");
            let again = draw_once(&ctx).unwrap_or_else(|e| panic!("step {n} ({step}): {e}"));
            assert!(
                again.pixels == expected.pixels,
                "step {n} ({step}): image differs"
            );
            drop(ctx);
            let messages = log.take();
            assert!(messages.is_empty(), "step {n} ({step}): {messages:?}");
        }
        for needed in [
            "vkCreatePipelineLayout",
            "vkCreateShaderModule",
            "vkCreateGraphicsPipelines",
            "vkCreateBuffer",
            "vkCreateImage",
            "vkCreateCommandPool",
            "vkBeginCommandBuffer",
            "vkQueueSubmit",
            "vkWaitForFences",
        ] {
            assert!(
                steps.contains(needed),
                "no failure point at {needed}: {steps:?}"
            );
        }
    }
}
