//! The output layers of a scene on the GPU: which layer each extra colour location holds
//! ([`LayerOutputs`], part of a pipeline's description), and each frame slot's images and
//! readback for them ([`LayerTarget`]).
//!
//! Every layer is an integer attachment holding raw bits (`shaders/include/layers.glsl`):
//! a multisampled one resolves by taking sample 0, so ids are never averaged and every layer
//! of a pixel comes from the same sample, as the CPU reference takes them.

use super::bindings::{
    LAYER_CODE_DEPTH, LAYER_CODE_DISTANCE, LAYER_CODE_MATERIAL_ID, LAYER_CODE_NORMAL,
    LAYER_CODE_OBJECT_ID, LAYER_CODE_POSITION, LAYER_CODE_SHADOW, MAX_LAYER_OUTPUTS,
};
use super::buffer::Buffer;
use super::context::Device;
use super::features::ResourceInfo;
use super::image::{Image, ImageDesc};
use crate::layers::{Layer, LayerData, LayerImage, LayerSpec, NormalSpace};
use crate::{Error, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The most layers one scene renders besides colour.
pub(crate) const MAX_LAYERS: usize = MAX_LAYER_OUTPUTS as usize;

/// Which layer each colour location `1 ..= count` holds, and how: what a pipeline and a
/// scene's targets are built for. `count == 0`: colour alone, and nothing else is made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LayerOutputs {
    pub count: u32,
    pub layers: [Option<Layer>; MAX_LAYERS],
    pub normal_camera: bool,
    /// What `depth` and `distance` are cleared to, as f32 bits.
    pub background_depth_bits: u32,
    /// How many lights have shadows: the `shadow` layer's channels read back.
    pub shadow_lights: u32,
}

impl LayerOutputs {
    /// The outputs of `spec`; an error where it asks for more than the shaders have.
    pub fn of(spec: &LayerSpec) -> Result<Self> {
        if spec.layers.len() > MAX_LAYERS {
            return Err(Error::Usage(format!(
                "{} layers asked for besides colour; at most {MAX_LAYERS}",
                spec.layers.len()
            )));
        }
        let mut layers = [None; MAX_LAYERS];
        for (slot, &l) in layers.iter_mut().zip(&spec.layers) {
            *slot = Some(l);
        }
        Ok(LayerOutputs {
            count: spec.layers.len() as u32,
            layers,
            normal_camera: spec.normal_space == NormalSpace::Camera,
            background_depth_bits: spec.background_depth.to_bits(),
            shadow_lights: spec.shadow_lights as u32,
        })
    }

    /// The layers in location order.
    pub fn iter(&self) -> impl Iterator<Item = Layer> + '_ {
        self.layers
            .iter()
            .take(self.count as usize)
            .flatten()
            .copied()
    }

    /// The `LAYER_AT_k` specialization constants.
    pub fn codes(&self) -> [u32; MAX_LAYERS] {
        self.layers.map(|l| l.map_or(0, code))
    }

    /// The attachment formats, in location order.
    pub fn formats(&self) -> Vec<vk::Format> {
        self.iter().map(format).collect()
    }

    /// The clear value of `layer`'s attachment: the background of the layer's convention.
    pub fn clear(&self, layer: Layer) -> [u32; 4] {
        match layer {
            Layer::Depth | Layer::Distance => [self.background_depth_bits, 0, 0, 0],
            _ => [0; 4],
        }
    }
}

/// The shaders' code of `layer` (`LAYER_CODE_*`).
fn code(layer: Layer) -> u32 {
    match layer {
        Layer::Depth => LAYER_CODE_DEPTH,
        Layer::Distance => LAYER_CODE_DISTANCE,
        Layer::Normal => LAYER_CODE_NORMAL,
        Layer::Position => LAYER_CODE_POSITION,
        Layer::ObjectId => LAYER_CODE_OBJECT_ID,
        Layer::MaterialId => LAYER_CODE_MATERIAL_ID,
        Layer::Shadow => LAYER_CODE_SHADOW,
        Layer::Color => 0,
    }
}

/// One or four 32-bit words a pixel: a vec3 goes in four, since three-component formats are
/// seldom colour attachments.
fn format(layer: Layer) -> vk::Format {
    if layer.channels() == 1 {
        vk::Format::R32_UINT
    } else {
        vk::Format::R32G32B32A32_UINT
    }
}

fn texel_bytes(layer: Layer) -> u64 {
    if layer.channels() == 1 {
        4
    } else {
        16
    }
}

/// One layer's images in a frame slot: the single-sampled image read back, the
/// multisampled one drawn into (with MSAA) and the readback buffer (on the staged path).
/// Fields drop top to bottom; nothing here depends on another.
pub(crate) struct LayerTarget {
    pub layer: Layer,
    /// Values per pixel read back (the `shadow` layer's: one per light with shadows).
    channels: usize,
    pub target: Image,
    pub msaa: Option<Image>,
    pub readback: Option<Buffer>,
}

impl LayerTarget {
    /// The images and buffer of `layer` for targets of `size` drawn with `samples`, noted in
    /// `resources`.
    pub fn new(
        device: &Arc<Device>,
        size: (u32, u32),
        samples: vk::SampleCountFlags,
        layer: Layer,
        channels: usize,
        resources: &mut Vec<ResourceInfo>,
    ) -> Result<Self> {
        let (width, height) = size;
        let format = format(layer);
        let name = format!("{} layer", layer.name());
        let host_readable = samples == vk::SampleCountFlags::TYPE_1
            && device.renders_into_host_memory(format, vk::ImageUsageFlags::COLOR_ATTACHMENT);
        let usage = if host_readable {
            vk::ImageUsageFlags::COLOR_ATTACHMENT
        } else {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC
        };
        let mut image = |name: &str, samples, usage, host_readable| {
            resources.push(ResourceInfo {
                kind: "image",
                name: name.to_string(),
                size: format!(
                    "{}x{} {format:?} x{}",
                    width,
                    height,
                    vk::SampleCountFlags::as_raw(samples)
                ),
            });
            Image::new(
                device,
                name,
                ImageDesc {
                    mip_levels: 1,
                    width,
                    height,
                    format,
                    samples,
                    usage,
                    aspect: vk::ImageAspectFlags::COLOR,
                    host_readable,
                    array_layers: None,
                },
            )
        };
        let target = image(&name, vk::SampleCountFlags::TYPE_1, usage, host_readable)?;
        let msaa = if samples == vk::SampleCountFlags::TYPE_1 {
            None
        } else {
            Some(image(
                &format!("multisampled {name} (resolved by sample 0)"),
                samples,
                vk::ImageUsageFlags::COLOR_ATTACHMENT,
                false,
            )?)
        };
        let readback = if host_readable {
            None
        } else {
            let bytes = u64::from(width) * u64::from(height) * texel_bytes(layer);
            resources.push(ResourceInfo {
                kind: "buffer",
                name: format!("{name} readback"),
                size: format!("{bytes} bytes"),
            });
            Some(Buffer::new(
                device,
                "layer readback",
                bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?)
        };
        Ok(LayerTarget {
            layer,
            channels,
            target,
            msaa,
            readback,
        })
    }

    /// The finished frame's layer, converted from its raw bits.
    pub fn read(&self, width: u32, height: u32) -> Result<LayerImage> {
        let texel = texel_bytes(self.layer) as usize;
        let row_bytes = width as usize * texel;
        let (bytes, pitch) = match &self.readback {
            Some(b) => (b.mapped(), row_bytes),
            None => self.target.mapped_texels().ok_or_else(|| {
                Error::Usage(format!(
                    "the {} layer is not host-readable",
                    self.layer.name()
                ))
            })?,
        };
        let needed = pitch * (height as usize).saturating_sub(1) + row_bytes;
        if pitch < row_bytes || bytes.len() < needed {
            return Err(Error::Usage(format!(
                "the {} layer's texels are {} bytes with rows {pitch} apart; {needed} were expected",
                self.layer.name(),
                bytes.len()
            )));
        }
        let channels = self.channels;
        let mut words: Vec<u32> = Vec::with_capacity(width as usize * height as usize * channels);
        for y in 0..height as usize {
            let row = &bytes[y * pitch..y * pitch + row_bytes];
            // Mapped memory is aligned for its texels; a row that is not (it cannot be
            // here, but the cast says so) is read word by word.
            match bytemuck::try_cast_slice::<u8, u32>(row) {
                Ok(row) if texel == 4 * channels => words.extend_from_slice(row),
                Ok(row) => {
                    for px in row.chunks_exact(texel / 4) {
                        words.extend_from_slice(&px[..channels]);
                    }
                }
                Err(_) => {
                    for px in row.chunks_exact(texel) {
                        for c in px.chunks_exact(4).take(channels) {
                            words.push(u32::from_ne_bytes([c[0], c[1], c[2], c[3]]));
                        }
                    }
                }
            }
        }
        let data = if self.layer.is_id() {
            LayerData::U32(words)
        } else {
            // The bits are the shader's f32s: the same memory, read as floats.
            LayerData::F32(bytemuck::cast_vec(words))
        };
        Ok(LayerImage {
            layer: self.layer,
            width,
            height,
            data,
        })
    }
}
