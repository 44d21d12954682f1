//! One frame slot: everything a frame in flight owns, so two frames can be in flight at once.

use super::buffer::Buffer;
use super::commands::{Commands, Timestamps};
use super::context::Device;
use super::culling::{Culling, SlotIndices};
use super::features::ResourceInfo;
use super::image::{Image, ImageDesc};
use super::layer_targets::{LayerOutputs, LayerTarget};
use super::layout::{FrameLayers, FrameUniforms, GpuLight, GpuObject};
use super::pipeline::{Descriptors, Layout};
use super::shadow::SlotShadows;
use crate::shading::Prepared;
use crate::{Error, Result};
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use std::mem::size_of;
use std::sync::Arc;
use std::time::Instant;

/// The formats and sizes every slot of a scene shares.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TargetDesc {
    pub width: u32,
    pub height: u32,
    pub color_format: vk::Format,
    pub depth_format: Option<vk::Format>,
    pub samples: vk::SampleCountFlags,
    pub texel_bytes: u64,
    /// The output layers besides colour, each with targets of its own.
    pub layers: LayerOutputs,
}

impl TargetDesc {
    /// The device memory one frame slot's targets and readback take, bytes: the
    /// multisampled colour, depth and layer images, their single-sampled resolves, and the
    /// readback of colour and layers (an upper bound: the host path reads some in place).
    pub fn slot_bytes(&self) -> u64 {
        let pixels = u64::from(self.width) * u64::from(self.height);
        let samples = u64::from(self.samples.as_raw());
        let layer_bytes: u64 = self.layers.formats().iter().map(|f| texel_bytes(*f)).sum();
        let per_sample =
            self.texel_bytes + layer_bytes + if self.depth_format.is_some() { 4 } else { 0 };
        let resolved = if samples > 1 {
            self.texel_bytes + layer_bytes
        } else {
            0
        };
        let readback = self.texel_bytes + layer_bytes;
        pixels * (samples * per_sample + resolved + readback)
    }
}

/// Bytes per texel of the layer formats.
fn texel_bytes(f: vk::Format) -> u64 {
    match f {
        vk::Format::R32_UINT | vk::Format::R32_SFLOAT => 4,
        _ => 16,
    }
}

/// Targets, uniforms, readback buffer, command buffer and fence of one frame in flight.
/// Fields drop top to bottom: the command buffer first (its drop waits for a pending
/// submission), then the descriptor set before the buffers it points at.
pub(crate) struct FrameSlot {
    pub commands: Commands,
    /// The shadow maps this frame reads, its views and set 2; `None` where no light has
    /// shadows.
    pub shadows: Option<SlotShadows>,
    /// The triangles this frame draws of objects whose hidden back faces are left out.
    pub culled: Option<SlotIndices>,
    pub descriptors: Descriptors,
    pub frame: Buffer,
    pub lights: Buffer,
    pub objects: Buffer,
    pub target: Image,
    pub msaa: Option<Image>,
    pub depth: Option<Image>,
    /// One per output layer, in location order; none for colour alone.
    pub layers: Vec<LayerTarget>,
    /// `None` where the target itself is host-readable.
    pub readback: Option<Buffer>,
    pub timestamps: Option<Timestamps>,
    /// The frame index in flight on this slot, when it was submitted and whether it is timed.
    pub in_flight: Option<(usize, Instant, bool)>,
    /// The eye the light and object buffers were last written for: they are relative to
    /// it, so they change only when the eye moves.
    written_eye: Option<DVec3>,
}

impl FrameSlot {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &Arc<Device>,
        layout: &Layout,
        t: &TargetDesc,
        lights: usize,
        objects: usize,
        culling: &Culling,
        shadows: bool,
        resources: &mut Vec<ResourceInfo>,
    ) -> Result<Self> {
        // The layers' camera follows the frame block only where there are layers.
        let frame_bytes = (size_of::<FrameUniforms>()
            + if t.layers.count > 0 {
                size_of::<FrameLayers>()
            } else {
                0
            }) as u64;
        // Sized to the scene (one element at least, so that an empty scene still binds a
        // buffer); the uniform-block bindings cover what the buffer holds, up to the block's
        // size (see `Descriptors::new`), and the shaders read only the first `count`.
        let light_bytes = (lights.max(1) * std::mem::size_of::<GpuLight>()) as u64;
        let object_bytes = (objects.max(1) * std::mem::size_of::<GpuObject>()) as u64;
        let readback_bytes = u64::from(t.width) * u64::from(t.height) * t.texel_bytes;
        note_buffer(resources, "frame uniforms", frame_bytes);
        note_buffer(resources, "light samples", light_bytes);
        note_buffer(resources, "objects", object_bytes);
        let frame = Buffer::new(
            device,
            "frame uniforms",
            frame_bytes,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let light_buf = Buffer::new(
            device,
            "light samples",
            light_bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let object_buf = Buffer::new(
            device,
            "objects",
            object_bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let descriptors = Descriptors::new(device, layout, &frame, &light_buf, &object_buf)?;
        // Single-sampled on a CPU device: render into host memory and read it in place.
        let host_readable = t.samples == vk::SampleCountFlags::TYPE_1
            && device
                .renders_into_host_memory(t.color_format, vk::ImageUsageFlags::COLOR_ATTACHMENT);
        let (name, color_usage) = if host_readable {
            (
                "colour target (linear, host-visible: read in place)",
                vk::ImageUsageFlags::COLOR_ATTACHMENT,
            )
        } else {
            (
                "colour target",
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            )
        };
        note_image(
            resources,
            t,
            name,
            t.color_format,
            vk::SampleCountFlags::TYPE_1,
        );
        let target = Image::new(
            device,
            "colour target",
            ImageDesc {
                mip_levels: 1,
                width: t.width,
                height: t.height,
                format: t.color_format,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: color_usage,
                aspect: vk::ImageAspectFlags::COLOR,
                host_readable,
                array_layers: None,
            },
        )?;
        let msaa = if t.samples != vk::SampleCountFlags::TYPE_1 {
            note_image(
                resources,
                t,
                "multisampled colour",
                t.color_format,
                t.samples,
            );
            Some(Image::new(
                device,
                "multisampled colour",
                ImageDesc {
                    mip_levels: 1,
                    width: t.width,
                    height: t.height,
                    format: t.color_format,
                    samples: t.samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    aspect: vk::ImageAspectFlags::COLOR,
                    host_readable: false,
                    array_layers: None,
                },
            )?)
        } else {
            None
        };
        let depth = match t.depth_format {
            Some(format) => {
                note_image(resources, t, "depth", format, t.samples);
                Some(Image::new(
                    device,
                    "depth",
                    ImageDesc {
                        mip_levels: 1,
                        width: t.width,
                        height: t.height,
                        format,
                        samples: t.samples,
                        usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                        aspect: vk::ImageAspectFlags::DEPTH,
                        host_readable: false,
                        array_layers: None,
                    },
                )?)
            }
            None => None,
        };
        let readback = if host_readable {
            None
        } else {
            note_buffer(
                resources,
                "readback (host-visible, cached where available)",
                readback_bytes,
            );
            Some(Buffer::new(
                device,
                "readback",
                readback_bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?)
        };
        let timestamps = if device.timestamps {
            Some(Timestamps::new(device)?)
        } else {
            None
        };
        let layers = t
            .layers
            .iter()
            .map(|l| {
                let channels = match l {
                    crate::layers::Layer::Shadow => t.layers.shadow_lights as usize,
                    _ => l.channels(),
                };
                LayerTarget::new(
                    device,
                    (t.width, t.height),
                    t.samples,
                    l,
                    channels,
                    resources,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let culled = SlotIndices::new(device, culling, resources)?;
        let shadows = if shadows {
            Some(SlotShadows::new(device, layout, lights, resources)?)
        } else {
            None
        };
        Ok(FrameSlot {
            commands: Commands::new(device)?,
            shadows,
            culled,
            descriptors,
            frame,
            lights: light_buf,
            objects: object_buf,
            target,
            msaa,
            depth,
            layers,
            readback,
            timestamps,
            in_flight: None,
            written_eye: None,
        })
    }

    /// The finished frame's texels (the slot's fence waited for) and their row pitch; rows
    /// of the readback buffer are `row_bytes` apart.
    pub fn texels(&self, row_bytes: usize) -> Option<(&[u8], usize)> {
        match &self.readback {
            Some(b) => Some((b.mapped(), row_bytes)),
            None => self.target.mapped_texels(),
        }
    }

    /// Writes the uniforms of a frame of `p`; the slot must not be in flight. Lights and
    /// objects are converted straight into the mapped buffers, and only when the eye moved
    /// since this slot last wrote them (they are eye-relative and otherwise fixed).
    pub fn write_uniforms(&mut self, p: &Prepared) -> Result<()> {
        let light_bytes = p.lights.len() * size_of::<GpuLight>();
        let object_bytes = p.objects.len() * size_of::<GpuObject>();
        if light_bytes > self.lights.mapped().len() || object_bytes > self.objects.mapped().len() {
            return Err(Error::Usage(
                "a frame may move the camera, not add lights or objects".into(),
            ));
        }
        let frame = FrameUniforms::new(p);
        let f = bytemuck::bytes_of(&frame);
        self.frame.mapped_mut()[..f.len()].copy_from_slice(f);
        if !self.layers.is_empty() {
            let l = FrameLayers::new(p);
            let l = bytemuck::bytes_of(&l);
            self.frame.mapped_mut()[f.len()..f.len() + l.len()].copy_from_slice(l);
        }
        if self.written_eye != Some(p.camera.eye) {
            write_each(
                &mut self.lights.mapped_mut()[..light_bytes],
                p.lights.iter().map(GpuLight::new),
            );
            write_each(
                &mut self.objects.mapped_mut()[..object_bytes],
                p.objects.iter().map(GpuObject::new),
            );
            self.written_eye = Some(p.camera.eye);
        }
        Ok(())
    }
}

/// Writes each item of `items` after the other into `dst`, which holds exactly as many.
fn write_each<T: bytemuck::Pod>(dst: &mut [u8], items: impl Iterator<Item = T>) {
    for (chunk, item) in dst.chunks_exact_mut(size_of::<T>()).zip(items) {
        chunk.copy_from_slice(bytemuck::bytes_of(&item));
    }
}

fn note_buffer(resources: &mut Vec<ResourceInfo>, name: &str, bytes: u64) {
    resources.push(ResourceInfo {
        kind: "buffer",
        name: name.to_string(),
        size: format!("{bytes} bytes"),
    })
}

fn note_image(
    resources: &mut Vec<ResourceInfo>,
    t: &TargetDesc,
    name: &str,
    format: vk::Format,
    samples: vk::SampleCountFlags,
) {
    resources.push(ResourceInfo {
        kind: "image",
        name: name.to_string(),
        size: format!("{}x{} {format:?} x{}", t.width, t.height, samples.as_raw()),
    })
}
