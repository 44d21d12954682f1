//! A scene's maps on the device: each of [`Prepared::textures`] uploaded once, however many
//! parts share it; one sampler per distinct way they are sampled; one descriptor set (set 1,
//! a binding per [`MapKind`] from `BINDING_MAPS`) per textured part, a 1x1 white image in
//! the bindings of the kinds it lacks (which the push constants' mask keeps the shaders
//! from reading). A scene without maps makes none of this.
//!
//! Texels are `R16G16B16A16_UNORM`, linear: the host decodes sRGB and builds the mip chain
//! (`scene::texture`), so the device samples exactly the values the f64 reference samples
//! (`shading::sampler`). An 8-bit sRGB format would leave the decode, and a device-made chain
//! its rounding, to the implementation (docs/textures.md). Every level goes up through one
//! staging buffer and `vkCmdCopyBufferToImage`, on either memory path: a sampled image with
//! mips must be optimally tiled, which the host cannot write in place.

use super::barrier::image_barrier;
use super::bindings::{BINDING_MAPS, MAP_D, MAP_KA, MAP_KD, MAP_KS, MAP_NORMAL, MAP_NS};
use super::buffer::Buffer;
use super::commands::OneShots;
use super::context::Device;
use super::error::VkResultExt;
use super::image::{Image, ImageDesc};
use super::live::Kind;
use super::pipeline::Layout;
use crate::scene::{Filter, MapKind, Texture, TextureKind, Wrap, MAP_KINDS};
use crate::shading::{Prepared, Sampler as SamplerDesc};
use crate::{Error, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The texel format of every map.
pub(crate) const TEXEL_FORMAT: vk::Format = vk::Format::R16G16B16A16_UNORM;

// The shaders' kinds are MapKind's: binding BINDING_MAPS + k holds kind k.
const _: () = assert!(
    MapKind::Ka as u32 == MAP_KA
        && MapKind::Kd as u32 == MAP_KD
        && MapKind::Ks as u32 == MAP_KS
        && MapKind::Ns as u32 == MAP_NS
        && MapKind::D as u32 == MAP_D
        && MapKind::Normal as u32 == MAP_NORMAL
);

/// A `VkSampler`.
struct Sampler {
    raw: vk::Sampler,
    desc: SamplerDesc,
    device: Arc<Device>,
}

impl Sampler {
    /// The sampler that samples as `desc` says, over `levels` mip levels: the settings
    /// `shading::sampler` implements (magFilter = minFilter; the mipmap mode and `maxLod`
    /// that make nearest and bilinear read level 0 alone).
    fn new(device: &Arc<Device>, desc: SamplerDesc) -> Result<Self> {
        let filter = match desc.filter {
            Filter::Nearest => vk::Filter::NEAREST,
            Filter::Bilinear | Filter::Trilinear => vk::Filter::LINEAR,
        };
        let (mipmap, max_lod) = match desc.filter {
            Filter::Trilinear => (vk::SamplerMipmapMode::LINEAR, vk::LOD_CLAMP_NONE),
            _ => (vk::SamplerMipmapMode::NEAREST, 0.0),
        };
        let address = match desc.wrap {
            Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
            Wrap::Clamp => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        };
        let anisotropic = desc.max_anisotropy > 1.0;
        if anisotropic && !device.anisotropy {
            return Err(Error::Usage(format!(
                "material.texture_anisotropy = {}: {} has no anisotropic filtering (samplerAnisotropy); use 1",
                desc.max_anisotropy, device.info.name
            )));
        }
        let limit = device.properties.limits.max_sampler_anisotropy;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(mipmap)
            .address_mode_u(address)
            .address_mode_v(address)
            .address_mode_w(address)
            .mip_lod_bias(desc.lod_bias as f32)
            .anisotropy_enable(anisotropic)
            .max_anisotropy(if anisotropic {
                (desc.max_anisotropy as f32).min(limit)
            } else {
                1.0
            })
            .compare_enable(false)
            .min_lod(0.0)
            .max_lod(max_lod)
            .unnormalized_coordinates(false);
        device.fault("vkCreateSampler")?;
        // SAFETY: valid create info; wrapped at once.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.ctx("vkCreateSampler")?;
        device.live.made(Kind::Sampler);
        Ok(Sampler {
            raw,
            desc,
            device: device.clone(),
        })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pending submission uses the sampler (the scene's frames are done).
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
        self.device.live.freed(Kind::Sampler);
    }
}

/// The descriptor pool of a scene's textured parts, one set each.
struct MaterialPool {
    raw: vk::DescriptorPool,
    device: Arc<Device>,
}

impl Drop for MaterialPool {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return;
        }
        // SAFETY: no pending submission uses its sets; destroying the pool frees them.
        unsafe { self.device.raw.destroy_descriptor_pool(self.raw, None) };
        self.device.live.freed(Kind::DescriptorPool);
    }
}

/// A scene's maps, samplers and the sets that bind them.
pub(crate) struct SceneTextures {
    // Declared first: the sets go before the views and samplers they name.
    pool: Option<MaterialPool>,
    /// Per object, per part: its set, or null for an untextured part.
    sets: Vec<Vec<vk::DescriptorSet>>,
    samplers: Vec<Sampler>,
    images: Vec<Image>,
    /// Bytes of texels on the device.
    pub bytes: u64,
}

impl SceneTextures {
    /// Nothing: a scene without maps.
    pub fn none() -> Self {
        SceneTextures {
            pool: None,
            sets: Vec::new(),
            samplers: Vec::new(),
            images: Vec::new(),
            bytes: 0,
        }
    }

    /// The set of object `object`'s part `part`, if it is textured.
    pub fn set(&self, object: u32, part: u32) -> Option<vk::DescriptorSet> {
        self.sets
            .get(object as usize)?
            .get(part as usize)
            .copied()
            .filter(|s| *s != vk::DescriptorSet::null())
    }

    /// The images, for `--explain`.
    pub fn describe(&self) -> Vec<super::features::ResourceInfo> {
        self.images
            .iter()
            .map(|i| super::features::ResourceInfo {
                kind: "image",
                name: "map".into(),
                size: format!(
                    "{}x{} {:?} x{} levels",
                    i.desc.width, i.desc.height, i.desc.format, i.desc.mip_levels
                ),
            })
            .collect()
    }

    /// Uploads `p`'s maps and makes the sets of its textured parts.
    pub fn new(
        device: &Arc<Device>,
        layout: &Layout,
        one_shots: &OneShots,
        p: &Prepared,
    ) -> Result<Self> {
        let parts: Vec<(usize, usize)> = p
            .objects
            .iter()
            .enumerate()
            .flat_map(|(i, o)| {
                o.parts
                    .iter()
                    .enumerate()
                    .filter(|(_, part)| part.texture.is_some())
                    .map(move |(k, _)| (i, k))
            })
            .collect();
        if parts.is_empty() {
            return Ok(Self::none());
        }
        check_format(device)?;
        let max = device.properties.limits.max_image_dimension2_d;
        // Every level each map has: only a map a trilinear part samples has a chain
        // (`shading::Textures::into_loaded`).
        let mut levels: Vec<u32> = p.textures.iter().map(|t| t.levels.len() as u32).collect();
        // The white texel the bindings of missing kinds point at, last.
        let mut textures = p.textures.clone();
        textures.push(Arc::new(Texture::from_texels(
            "",
            TextureKind::Data,
            1,
            1,
            vec![[u16::MAX; 4]],
        )));
        levels.push(1);
        let white = textures.len() - 1;
        let mut out = Self::none();
        for (texture, &n) in textures.iter().zip(&levels) {
            if texture.width() > max || texture.height() > max {
                return Err(Error::Usage(format!(
                    "{}: {}x{} is larger than {} samples ({max}x{max})",
                    texture.path.display(),
                    texture.width(),
                    texture.height(),
                    device.info.name
                )));
            }
            out.images.push(Image::new(
                device,
                "map",
                ImageDesc {
                    width: texture.width(),
                    height: texture.height(),
                    format: TEXEL_FORMAT,
                    samples: vk::SampleCountFlags::TYPE_1,
                    usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                    aspect: vk::ImageAspectFlags::COLOR,
                    mip_levels: n,
                    host_readable: false,
                    array_layers: None,
                },
            )?);
        }
        out.upload(device, one_shots, &textures, &levels)?;
        // One sampler per distinct description (the white texel takes the first).
        let sampler = |desc: SamplerDesc, out: &mut Self| -> Result<vk::Sampler> {
            if let Some(s) = out.samplers.iter().find(|s| s.desc == desc) {
                return Ok(s.raw);
            }
            out.samplers.push(Sampler::new(device, desc)?);
            Ok(out.samplers.last().expect("invariant: just pushed").raw)
        };
        let mut infos: Vec<[vk::DescriptorImageInfo; MAP_KINDS]> = Vec::new();
        for &(i, k) in &parts {
            let binding = p.objects[i].parts[k]
                .texture
                .as_ref()
                .expect("invariant: parts holds textured parts");
            let first = binding
                .maps
                .iter()
                .flatten()
                .next()
                .map_or_else(SamplerDesc::default, |b| b.sampler);
            let mut set = [vk::DescriptorImageInfo::default(); MAP_KINDS];
            for (slot, map) in set.iter_mut().zip(&binding.maps) {
                let (texture, desc) = match map {
                    Some(b) => (b.texture, b.sampler),
                    None => (white, first),
                };
                *slot = vk::DescriptorImageInfo {
                    sampler: sampler(desc, &mut out)?,
                    image_view: out.images[texture].view(),
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                };
            }
            infos.push(set);
        }
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: (parts.len() * MAP_KINDS) as u32,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(parts.len() as u32)
            .pool_sizes(&sizes);
        device.fault("vkCreateDescriptorPool")?;
        // SAFETY: valid create info; wrapped at once.
        let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }
            .ctx("vkCreateDescriptorPool")?;
        device.live.made(Kind::DescriptorPool);
        out.pool = Some(MaterialPool {
            raw,
            device: device.clone(),
        });
        let layouts = vec![layout.material_layout(); parts.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(raw)
            .set_layouts(&layouts);
        device.fault("vkAllocateDescriptorSets")?;
        // SAFETY: the pool has room for exactly these sets.
        let sets = unsafe { device.raw.allocate_descriptor_sets(&alloc) }
            .ctx("vkAllocateDescriptorSets")?;
        let writes: Vec<_> = sets
            .iter()
            .zip(&infos)
            .flat_map(|(&set, info)| {
                info.iter().enumerate().map(move |(k, image)| {
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(BINDING_MAPS + k as u32)
                        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                        .image_info(std::slice::from_ref(image))
                })
            })
            .collect();
        // SAFETY: the sets, views and samplers are live; no submission uses the sets yet.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        out.sets = p
            .objects
            .iter()
            .map(|o| vec![vk::DescriptorSet::null(); o.parts.len()])
            .collect();
        for (&(i, k), &set) in parts.iter().zip(&sets) {
            out.sets[i][k] = set;
        }
        Ok(out)
    }

    /// Copies every map's first `levels` levels into its image through one staging buffer,
    /// and leaves the images ready for fragment shaders to sample.
    fn upload(
        &mut self,
        device: &Arc<Device>,
        one_shots: &OneShots,
        textures: &[Arc<Texture>],
        levels: &[u32],
    ) -> Result<()> {
        let texel = std::mem::size_of::<[u16; 4]>();
        let total: usize = textures
            .iter()
            .zip(levels)
            .flat_map(|(t, &n)| t.levels[..n as usize].iter())
            .map(|l| l.texels.len() * texel)
            .sum();
        self.bytes = total as u64;
        let mut staging = Buffer::new(
            device,
            "texture staging",
            total as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let mut copies: Vec<(usize, vk::BufferImageCopy)> = Vec::new();
        {
            let bytes = &mut staging.mapped_mut()[..total];
            let mut at = 0usize;
            for (image, (t, &n)) in textures.iter().zip(levels).enumerate() {
                for (level, l) in t.levels[..n as usize].iter().enumerate() {
                    let len = l.texels.len() * texel;
                    bytes[at..at + len].copy_from_slice(bytemuck::cast_slice(&l.texels));
                    copies.push((
                        image,
                        vk::BufferImageCopy {
                            buffer_offset: at as u64,
                            buffer_row_length: 0,
                            buffer_image_height: 0,
                            image_subresource: vk::ImageSubresourceLayers {
                                aspect_mask: vk::ImageAspectFlags::COLOR,
                                mip_level: level as u32,
                                base_array_layer: 0,
                                layer_count: 1,
                            },
                            image_offset: vk::Offset3D::default(),
                            image_extent: vk::Extent3D {
                                width: l.width,
                                height: l.height,
                                depth: 1,
                            },
                        },
                    ));
                    at += len;
                }
            }
        }
        let images = &self.images;
        let barriers = |old,
                        new,
                        src: (vk::PipelineStageFlags2, vk::AccessFlags2),
                        dst: (vk::PipelineStageFlags2, vk::AccessFlags2)|
         -> Vec<vk::ImageMemoryBarrier2<'static>> {
            images
                .iter()
                .map(|image| image_barrier(image, old, new, src.0, src.1, dst.0, dst.1))
                .collect()
        };
        let copy = (
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        let to_copy = barriers(
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            copy,
        );
        let to_sample = barriers(
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            copy,
            (
                vk::PipelineStageFlags2::FRAGMENT_SHADER,
                vk::AccessFlags2::SHADER_SAMPLED_READ,
            ),
        );
        one_shots.run(|cb| {
            super::barrier::pipeline_barrier(device, cb, &to_copy, &[]);
            for (image, region) in &copies {
                // SAFETY: the staging buffer and image are live, the image is in
                // TRANSFER_DST_OPTIMAL, and the region lies inside both.
                unsafe {
                    device.raw.cmd_copy_buffer_to_image(
                        cb,
                        staging.raw(),
                        images[*image].raw(),
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &[*region],
                    )
                };
            }
            super::barrier::pipeline_barrier(device, cb, &to_sample, &[]);
            Ok(())
        })
    }
}

/// Refuses a device that cannot sample [`TEXEL_FORMAT`] with linear filtering, which the
/// bilinear and trilinear filters need.
fn check_format(device: &Device) -> Result<()> {
    let needed = vk::FormatFeatureFlags::SAMPLED_IMAGE
        | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR
        | vk::FormatFeatureFlags::TRANSFER_DST;
    let has = device.optimal_features(TEXEL_FORMAT);
    if !has.contains(needed) {
        return Err(Error::Usage(format!(
            "{} cannot sample {TEXEL_FORMAT:?} with linear filtering ({has:?}); textured materials need it",
            device.info.name
        )));
    }
    Ok(())
}
