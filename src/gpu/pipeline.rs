//! Descriptor set layout, pipeline layout and one graphics pipeline per shading technique.

use super::bindings::{
    BINDING_FRAME, BINDING_LIGHTS, BINDING_LIGHTS_UNIFORM, BINDING_MAPS, BINDING_OBJECTS,
    BINDING_OBJECTS_UNIFORM, BINDING_SHADOW_MAPS, BINDING_SHADOW_SAMPLE_MAPS, BINDING_SHADOW_VIEWS,
    BINDING_SHADOW_VIEWS_UNIFORM, BINDING_TANGENTS, BINDING_UVS, LOCATION_TANGENT, LOCATION_UV,
    MAX_BAKED_LIGHTS, SPEC_ATTENUATION, SPEC_BAKED_DIRECTIONAL, SPEC_BAKED_LIGHTS,
    SPEC_BAKED_MATERIAL, SPEC_BAKED_MATERIAL_VALUES, SPEC_BAKED_POINT, SPEC_CONSTANT_MATERIAL,
    SPEC_DIRECTIONAL_LIGHTS, SPEC_LAYER_AT, SPEC_LIGHTS_UNIFORM, SPEC_MAPS, SPEC_OBJECTS_UNIFORM,
    SPEC_OPAQUE_UNIFORMS, SPEC_POINT_LIGHTS, SPEC_RECT_SAMPLES, SPEC_SHADOWED_LIGHTS,
    SPEC_SHADOW_ARRAYS, SPEC_SHADOW_FILTER, SPEC_SHADOW_VIEWS_UNIFORM, SPEC_SPECULAR,
    SPEC_SPECULAR_MODEL, SPEC_SPOT_LIGHTS, SPEC_TUBE_SAMPLES,
};
use super::context::Device;
use super::error::VkResultExt;
use super::layer_targets::LayerOutputs;
use super::layout::{
    DrawConstants, FlatVertex, SmoothVertex, Specialization, LIGHT_UNIFORM_BYTES,
    OBJECT_UNIFORM_BYTES,
};
use super::live::Kind;
use super::shaders;
use crate::scene::{Interpolation, MapKind, Shading};
use crate::Result;
use ash::vk;
use std::mem::{offset_of, size_of};
use std::sync::Arc;

/// The set layout and pipeline layout every sheen pipeline shares.
/// The one descriptor set every pipeline binds: each binding and its type. The light and
/// object buffers are bound twice, as storage buffers and (their first 16 KiB) as uniform
/// blocks; a pipeline's specialization picks which it reads.
const BINDINGS: [(u32, vk::DescriptorType); 5] = [
    (BINDING_FRAME, vk::DescriptorType::UNIFORM_BUFFER),
    (BINDING_LIGHTS, vk::DescriptorType::STORAGE_BUFFER),
    (BINDING_OBJECTS, vk::DescriptorType::STORAGE_BUFFER),
    (BINDING_LIGHTS_UNIFORM, vk::DescriptorType::UNIFORM_BUFFER),
    (BINDING_OBJECTS_UNIFORM, vk::DescriptorType::UNIFORM_BUFFER),
];

fn binding_count(ty: vk::DescriptorType) -> u32 {
    BINDINGS.iter().filter(|b| b.1 == ty).count() as u32
}

pub(crate) struct Layout {
    pipeline_layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    /// Set 1: a textured material's maps (`BINDING_MAPS` on). In the one pipeline layout of
    /// every pipeline, so that set 0 binds once per frame whatever is drawn; an untextured
    /// pipeline declares no set 1 and none is bound for it.
    material_layout: vk::DescriptorSetLayout,
    /// Set 2: a frame's shadow views and maps (shaders/include/shadows.glsl), likewise in
    /// every pipeline's layout and declared only by the shadowed builds.
    shadow_layout: vk::DescriptorSetLayout,
    device: Arc<Device>,
}

impl Layout {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let bindings = BINDINGS.map(|(binding, ty)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(ty)
                .descriptor_count(1)
                .stage_flags(stages)
        });
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        device.fault("vkCreateDescriptorSetLayout")?;
        // SAFETY: valid create info; wrapped at once below.
        let set_layout = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .ctx("vkCreateDescriptorSetLayout")?;
        let mut layout = Layout {
            pipeline_layout: vk::PipelineLayout::null(),
            set_layout,
            material_layout: vk::DescriptorSetLayout::null(),
            shadow_layout: vk::DescriptorSetLayout::null(),
            device: device.clone(),
        };
        let map: Vec<_> = (0..crate::scene::MAP_KINDS as u32)
            .map(|k| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(BINDING_MAPS + k)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&map);
        device.fault("vkCreateDescriptorSetLayout")?;
        // SAFETY: valid create info; owned by `layout` from here on.
        layout.material_layout = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .ctx("vkCreateDescriptorSetLayout")?;
        let shadow: Vec<_> = [
            (BINDING_SHADOW_VIEWS, vk::DescriptorType::STORAGE_BUFFER),
            (
                BINDING_SHADOW_VIEWS_UNIFORM,
                vk::DescriptorType::UNIFORM_BUFFER,
            ),
            (
                BINDING_SHADOW_MAPS,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            ),
            (
                BINDING_SHADOW_SAMPLE_MAPS,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            ),
        ]
        .iter()
        .map(|&(binding, ty)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(ty)
                .descriptor_count(1)
                .stage_flags(stages)
        })
        .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&shadow);
        device.fault("vkCreateDescriptorSetLayout")?;
        // SAFETY: valid create info; owned by `layout` from here on.
        layout.shadow_layout = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .ctx("vkCreateDescriptorSetLayout")?;
        let push = [vk::PushConstantRange::default()
            .stage_flags(stages)
            .offset(0)
            .size(size_of::<DrawConstants>() as u32)];
        let sets = [set_layout, layout.material_layout, layout.shadow_layout];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&sets)
            .push_constant_ranges(&push);
        device.fault("vkCreatePipelineLayout")?;
        // SAFETY: the set layout is live.
        layout.pipeline_layout = unsafe { device.raw.create_pipeline_layout(&info, None) }
            .ctx("vkCreatePipelineLayout")?;
        Ok(layout)
    }

    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout
    }

    /// Set 1's layout: one textured material's maps.
    pub fn material_layout(&self) -> vk::DescriptorSetLayout {
        self.material_layout
    }

    /// Set 2's layout: a frame's shadow views and maps.
    pub fn shadow_layout(&self) -> vk::DescriptorSetLayout {
        self.shadow_layout
    }

    pub fn raw(&self) -> vk::PipelineLayout {
        self.pipeline_layout
    }
}

impl Drop for Layout {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        if self.pipeline_layout != vk::PipelineLayout::null() {
            // SAFETY: every pipeline using it is gone (pipelines are declared before layouts).
            unsafe {
                self.device
                    .raw
                    .destroy_pipeline_layout(self.pipeline_layout, None)
            };
        }
        // SAFETY: as above.
        unsafe {
            self.device
                .raw
                .destroy_descriptor_set_layout(self.set_layout, None)
        };
        for set in [self.material_layout, self.shadow_layout] {
            if set != vk::DescriptorSetLayout::null() {
                // SAFETY: as above.
                unsafe { self.device.raw.destroy_descriptor_set_layout(set, None) };
            }
        }
    }
}

/// What a pipeline is built for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PipelineDesc {
    pub shading: Shading,
    pub interpolation: Interpolation,
    pub color_format: vk::Format,
    /// `None`: no depth target (nothing in the scene can occlude).
    pub depth_format: Option<vk::Format>,
    pub samples: vk::SampleCountFlags,
    pub specialization: Specialization,
    /// The output layers at colour locations 1 and on (none: colour alone, and the shaders
    /// that write no layer).
    pub layers: LayerOutputs,
    /// The `_TEXTURED` build, for materials with a map: texture coordinates in vertex
    /// binding 1 and the map in set 1.
    pub textured: bool,
    /// The `_SHADOWED` build, for frames with shadow maps: the views and maps in set 2.
    pub shadows: bool,
}

/// A shader module, kept only while pipelines are built from it.
pub(crate) struct ShaderModule {
    pub raw: vk::ShaderModule,
    device: Arc<Device>,
}

impl ShaderModule {
    pub fn new(device: &Arc<Device>, code: &[u32]) -> Result<Self> {
        let info = vk::ShaderModuleCreateInfo::default().code(code);
        // SAFETY: code is SPIR-V (from build.rs, or an engine's through gpu::core; the driver
        // validates it); wrapped at once.
        device.fault("vkCreateShaderModule")?;
        let raw =
            unsafe { device.raw.create_shader_module(&info, None) }.ctx("vkCreateShaderModule")?;
        device.live.made(Kind::ShaderModule);
        Ok(ShaderModule {
            raw,
            device: device.clone(),
        })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: modules may be destroyed once pipelines using them are created.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
        self.device.live.freed(Kind::ShaderModule);
    }
}

/// Which build of the shaders a pipeline uses (build.rs compiles each): a module holds only
/// the path its pipeline runs, since lavapipe compiles the whole module before it drops
/// code that constants make dead (docs/performance.md, "The first image against the
/// driver's floor").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Build {
    /// The run-time light loop (`--no-specialize`).
    Generic,
    /// Specialized, with point and directional lights only.
    Specialized,
    /// Specialized, with the rect and tube sample loops as well.
    SpecializedArea,
}

impl Build {
    fn of(s: &Specialization) -> Self {
        if s.specialized == 0 {
            Build::Generic
        } else if s.rect_samples > 0 || s.tube_samples > 0 {
            Build::SpecializedArea
        } else {
            Build::Specialized
        }
    }
}

/// The parts of a shader's name that build.rs gives its interpolation and its build.
fn suffixes(interp: Interpolation, build: Build) -> (&'static str, &'static str) {
    let interp_suffix = match interp {
        Interpolation::Perspective => "_PERSPECTIVE",
        Interpolation::Screen => "_SCREEN",
    };
    let build_suffix = match build {
        Build::Generic => "_GENERIC",
        Build::Specialized => "_SPECIALIZED",
        Build::SpecializedArea => "_SPECIALIZED_AREA",
    };
    (interp_suffix, build_suffix)
}

/// The vertex and fragment SPIR-V of the pipeline `desc` (built as `build`), found by name
/// in the table build.rs writes. A pipeline with output layers or shadows draws with the
/// technique's `*_layers` shaders (with `_L0` for shadows without layers), Phong's with
/// phong.vert, which passes everything on; a textured one with the `_TEXTURED` builds, a
/// shadowed one with the `_SHADOWED` ones. Each name is the most specific that exists, since
/// a shader that does not interpolate, or does not light, has fewer builds.
fn modules(desc: &PipelineDesc, build: Build) -> Result<(&'static [u32], &'static [u32])> {
    let (interp, build_suffix) = suffixes(desc.interpolation, build);
    let tech = desc.shading.name().to_uppercase();
    let full = desc.layers.count > 0 || desc.shadows;
    let layers = if full {
        format!("_L{}", desc.layers.count)
    } else {
        String::new()
    };
    let shadowed = if desc.shadows { "_SHADOWED" } else { "" };
    let tex = if desc.textured { "_TEXTURED" } else { "" };
    let find = |stem: &str, layers: &str, shadowed: &str| -> Result<&'static [u32]> {
        let builds = [build_suffix, build_suffix.trim_end_matches("_AREA"), ""];
        [interp, ""]
            .iter()
            .flat_map(|i| {
                builds
                    .iter()
                    .map(move |b| format!("{stem}{i}{b}{layers}{shadowed}{tex}"))
            })
            .find_map(|name| {
                shaders::MODULES
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, code)| *code)
            })
            .ok_or_else(|| {
                crate::Error::Usage(format!(
                    "no build of {stem}{layers}{shadowed}{tex} was made"
                ))
            })
    };
    let vs = match (desc.shading, full) {
        (Shading::Phong, _) => find("PHONG_VERT", "", "")?,
        (_, true) => find(&format!("{tech}_LAYERS_VERT"), "", shadowed)?,
        (_, false) => find(&format!("{tech}_VERT"), "", "")?,
    };
    let fs = if full {
        find(&format!("{tech}_LAYERS_FRAG"), &layers, shadowed)?
    } else {
        find(&format!("{tech}_FRAG"), "", "")?
    };
    Ok((vs, fs))
}

/// A graphics pipeline for one technique.
pub(crate) struct Pipeline {
    raw: vk::Pipeline,
    pub desc: PipelineDesc,
    device: Arc<Device>,
}

impl Pipeline {
    pub fn new(
        device: &Arc<Device>,
        layout: &Layout,
        desc: PipelineDesc,
        cache: vk::PipelineCache,
    ) -> Result<Self> {
        let (vs, fs) = modules(&desc, Build::of(&desc.specialization))?;
        let vs = ShaderModule::new(device, vs)?;
        let fs = ShaderModule::new(device, fs)?;
        let entry = |constant_id: u32, offset: usize| vk::SpecializationMapEntry {
            constant_id,
            offset: offset as u32,
            size: size_of::<u32>(),
        };
        let mut entries = vec![
            entry(SPEC_POINT_LIGHTS, offset_of!(Specialization, point_lights)),
            entry(
                SPEC_DIRECTIONAL_LIGHTS,
                offset_of!(Specialization, directional_lights),
            ),
            entry(SPEC_RECT_SAMPLES, offset_of!(Specialization, rect_samples)),
            entry(SPEC_TUBE_SAMPLES, offset_of!(Specialization, tube_samples)),
            entry(SPEC_SPECULAR, offset_of!(Specialization, specular)),
            entry(
                SPEC_SPECULAR_MODEL,
                offset_of!(Specialization, specular_model),
            ),
            entry(SPEC_ATTENUATION, offset_of!(Specialization, attenuation)),
            entry(
                SPEC_LIGHTS_UNIFORM,
                offset_of!(Specialization, lights_uniform),
            ),
            entry(
                SPEC_OBJECTS_UNIFORM,
                offset_of!(Specialization, objects_uniform),
            ),
            entry(SPEC_BAKED_LIGHTS, offset_of!(Specialization, baked_lights)),
            entry(
                SPEC_BAKED_MATERIAL,
                offset_of!(Specialization, baked_material),
            ),
            entry(
                SPEC_CONSTANT_MATERIAL,
                offset_of!(Specialization, constant_material),
            ),
            entry(SPEC_MAPS, offset_of!(Specialization, maps)),
            entry(SPEC_SPOT_LIGHTS, offset_of!(Specialization, spot_lights)),
            entry(
                SPEC_SHADOW_FILTER,
                offset_of!(Specialization, shadow_filter),
            ),
            entry(
                SPEC_SHADOWED_LIGHTS,
                offset_of!(Specialization, shadowed_lights),
            ),
            entry(
                SPEC_SHADOW_VIEWS_UNIFORM,
                offset_of!(Specialization, shadow_views_uniform),
            ),
            entry(
                SPEC_SHADOW_ARRAYS,
                offset_of!(Specialization, shadow_arrays),
            ),
        ];
        // The baked values: consecutive IDs over consecutive u32s.
        for (first_id, offset, count) in [
            (
                SPEC_BAKED_POINT,
                offset_of!(Specialization, baked_point),
                6 * MAX_BAKED_LIGHTS,
            ),
            (
                SPEC_BAKED_DIRECTIONAL,
                offset_of!(Specialization, baked_directional),
                3 * MAX_BAKED_LIGHTS,
            ),
            (
                SPEC_BAKED_MATERIAL_VALUES,
                offset_of!(Specialization, baked_material_values),
                10,
            ),
        ] {
            for i in 0..count {
                entries.push(entry(first_id + i, offset + 4 * i as usize));
            }
        }
        // The layer constants follow the scene's, where there are layers, and the device's
        // own follows those: it is the same for every pipeline of the device, so it is no
        // part of the description that kept pipelines are found by.
        let mut spec_data = bytemuck::bytes_of(&desc.specialization).to_vec();
        if desc.layers.count > 0 {
            let mut layer_words = desc.layers.codes().to_vec();
            layer_words.push(u32::from(desc.layers.normal_camera));
            for (k, word) in layer_words.iter().enumerate() {
                entries.push(entry(SPEC_LAYER_AT + k as u32, spec_data.len()));
                spec_data.extend_from_slice(&word.to_ne_bytes());
            }
        }
        entries.push(entry(SPEC_OPAQUE_UNIFORMS, spec_data.len()));
        spec_data.extend_from_slice(&u32::from(device.opaque_uniforms).to_ne_bytes());
        let spec = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&spec_data);
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.raw)
                .name(c"main")
                .specialization_info(&spec),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.raw)
                .name(c"main")
                .specialization_info(&spec),
        ];
        let f3 = vk::Format::R32G32B32_SFLOAT;
        let (stride, attributes): (usize, Vec<vk::VertexInputAttributeDescription>) =
            match desc.shading {
                Shading::Flat => (
                    size_of::<FlatVertex>(),
                    vec![
                        vk::VertexInputAttributeDescription {
                            location: 0,
                            binding: 0,
                            format: f3,
                            offset: offset_of!(FlatVertex, position) as u32,
                        },
                        vk::VertexInputAttributeDescription {
                            location: 1,
                            binding: 0,
                            format: f3,
                            offset: offset_of!(FlatVertex, centroid) as u32,
                        },
                        vk::VertexInputAttributeDescription {
                            location: 2,
                            binding: 0,
                            format: f3,
                            offset: offset_of!(FlatVertex, normal) as u32,
                        },
                    ],
                ),
                Shading::Gouraud | Shading::Phong => (
                    size_of::<SmoothVertex>(),
                    vec![
                        vk::VertexInputAttributeDescription {
                            location: 0,
                            binding: 0,
                            format: f3,
                            offset: offset_of!(SmoothVertex, position) as u32,
                        },
                        vk::VertexInputAttributeDescription {
                            location: 1,
                            binding: 0,
                            format: f3,
                            offset: offset_of!(SmoothVertex, normal) as u32,
                        },
                    ],
                ),
            };
        let mut attributes = attributes;
        let mut bindings = vec![vk::VertexInputBindingDescription {
            binding: 0,
            stride: stride as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        if desc.textured {
            // Texture coordinates in a buffer of their own, beside the vertices in the same
            // order: an untextured pipeline's vertices stay as they were.
            bindings.push(vk::VertexInputBindingDescription {
                binding: BINDING_UVS,
                stride: size_of::<[f32; 2]>() as u32,
                input_rate: vk::VertexInputRate::VERTEX,
            });
            attributes.push(vk::VertexInputAttributeDescription {
                location: LOCATION_UV,
                binding: BINDING_UVS,
                format: vk::Format::R32G32_SFLOAT,
                offset: 0,
            });
            if desc.shading == Shading::Phong {
                // And tangents, for normal maps: only Phong turns normals by a map.
                // Without a normal map in the pipeline its tangents are never read: one zero
                // tangent at stride 0 serves every vertex (gpu::geometry).
                let normal_maps = desc.specialization.maps & MapKind::Normal.bit() != 0;
                bindings.push(vk::VertexInputBindingDescription {
                    binding: BINDING_TANGENTS,
                    stride: if normal_maps {
                        size_of::<[f32; 4]>() as u32
                    } else {
                        0
                    },
                    input_rate: vk::VertexInputRate::VERTEX,
                });
                attributes.push(vk::VertexInputAttributeDescription {
                    location: LOCATION_TANGENT,
                    binding: BINDING_TANGENTS,
                    format: vk::Format::R32G32B32A32_SFLOAT,
                    offset: 0,
                });
            }
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let raw = create_graphics_pipeline(
            device,
            &GraphicsState {
                stages: &stages,
                vertex_input: &vertex_input,
                samples: desc.samples,
                color_format: Some(desc.color_format),
                layer_formats: &desc.layers.formats(),
                depth_format: desc.depth_format,
                layout: layout.raw(),
                cache,
            },
        )?;
        device.live.made(Kind::Pipeline);
        Ok(Pipeline {
            raw,
            desc,
            device: device.clone(),
        })
    }

    pub fn raw(&self) -> vk::Pipeline {
        self.raw
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pending submission uses the pipeline.
        unsafe { self.device.raw.destroy_pipeline(self.raw, None) };
        self.device.live.freed(Kind::Pipeline);
    }
}

/// A descriptor pool holding one set: set 0, which every pipeline binds, or the shadow
/// maps' set 2 (`shadow.rs`).
pub(crate) struct Descriptors {
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    device: Arc<Device>,
}

impl Descriptors {
    /// A pool of `sizes` with one set of `set_layout` allocated from it, not yet written.
    pub fn allocate(
        device: &Arc<Device>,
        sizes: &[vk::DescriptorPoolSize],
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Self> {
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(sizes);
        device.fault("vkCreateDescriptorPool")?;
        // SAFETY: valid create info; wrapped at once.
        let pool = unsafe { device.raw.create_descriptor_pool(&info, None) }
            .ctx("vkCreateDescriptorPool")?;
        device.live.made(Kind::DescriptorPool);
        let mut d = Descriptors {
            pool,
            set: vk::DescriptorSet::null(),
            device: device.clone(),
        };
        let layouts = [set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        device.fault("vkAllocateDescriptorSets")?;
        // SAFETY: the pool has room for exactly this set.
        d.set = unsafe { device.raw.allocate_descriptor_sets(&alloc) }
            .ctx("vkAllocateDescriptorSets")?[0];
        Ok(d)
    }

    /// Allocates the set and points it at the frame, light and object buffers.
    pub fn new(
        device: &Arc<Device>,
        layout: &Layout,
        frame: &super::Buffer,
        lights: &super::Buffer,
        objects: &super::Buffer,
    ) -> Result<Self> {
        let sizes = [
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        ]
        .map(|ty| vk::DescriptorPoolSize {
            ty,
            descriptor_count: binding_count(ty),
        });
        let d = Descriptors::allocate(device, &sizes, layout.set_layout())?;
        // The buffer and range behind each binding. The light and object buffers are sized to
        // the scene, so their uniform-block views cover the buffer up to the block's 16 KiB;
        // the shaders read only the elements the counts say exist.
        let infos = BINDINGS.map(|(binding, _)| {
            let (buffer, range) = match binding {
                BINDING_FRAME => (frame, vk::WHOLE_SIZE),
                BINDING_LIGHTS => (lights, vk::WHOLE_SIZE),
                BINDING_OBJECTS => (objects, vk::WHOLE_SIZE),
                BINDING_LIGHTS_UNIFORM => (lights, LIGHT_UNIFORM_BYTES.min(lights.len())),
                // BINDING_OBJECTS_UNIFORM, the last of BINDINGS.
                _ => (objects, OBJECT_UNIFORM_BYTES.min(objects.len())),
            };
            [vk::DescriptorBufferInfo {
                buffer: buffer.raw(),
                offset: 0,
                range,
            }]
        });
        let writes: Vec<_> = BINDINGS
            .iter()
            .zip(&infos)
            .map(|(&(binding, ty), info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(binding)
                    .descriptor_type(ty)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: the set and the buffers are live; no submission uses the set yet.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }
}

impl Drop for Descriptors {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pending submission uses the set; destroying the pool frees it.
        unsafe { self.device.raw.destroy_descriptor_pool(self.pool, None) };
        self.device.live.freed(Kind::DescriptorPool);
    }
}

/// What differs between graphics pipelines; the rest is the same for sheen's own pipelines
/// and an engine's (`gpu::core`): triangle lists, one dynamic viewport and scissor, filled
/// polygons without culling (back faces are drawn and lit with their own normal, as the spec
/// says), no blending, dynamic rendering into one colour target.
pub(crate) struct GraphicsState<'a> {
    pub stages: &'a [vk::PipelineShaderStageCreateInfo<'a>],
    pub vertex_input: &'a vk::PipelineVertexInputStateCreateInfo<'a>,
    pub samples: vk::SampleCountFlags,
    /// `None`: no colour attachment at all (the shadow pass renders depth alone).
    pub color_format: Option<vk::Format>,
    /// The output layers' attachments after the colour one (integer formats, never
    /// blended).
    pub layer_formats: &'a [vk::Format],
    /// `None`: no depth target, and no depth test.
    pub depth_format: Option<vk::Format>,
    pub layout: vk::PipelineLayout,
    pub cache: vk::PipelineCache,
}

/// Creates one graphics pipeline from `s`; the caller owns (and destroys) the handle.
pub(crate) fn create_graphics_pipeline(
    device: &Device,
    s: &GraphicsState<'_>,
) -> Result<vk::Pipeline> {
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(s.samples);
    // Reverse-Z: cleared to 0, nearer fragments have greater depth.
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(s.depth_format.is_some())
        .depth_write_enable(s.depth_format.is_some())
        .depth_compare_op(vk::CompareOp::GREATER);
    let color_formats: Vec<vk::Format> = s
        .color_format
        .into_iter()
        .chain(s.layer_formats.iter().copied())
        .collect();
    let blend_attachments = vec![
        vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA);
        color_formats.len()
    ];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&color_formats)
        .depth_attachment_format(s.depth_format.unwrap_or(vk::Format::UNDEFINED));
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(s.stages)
        .vertex_input_state(s.vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(s.layout)
        .push_next(&mut rendering);
    device.fault("vkCreateGraphicsPipelines")?;
    // SAFETY: every pointer in `info` refers to locals and to `s`, alive for the call.
    let created = unsafe { device.raw.create_graphics_pipelines(s.cache, &[info], None) };
    created
        .map(|p| p[0])
        .map_err(|(_, result)| crate::Error::Vulkan {
            call: "vkCreateGraphicsPipelines",
            result: result.into(),
        })
}
