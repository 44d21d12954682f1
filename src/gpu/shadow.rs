//! The shadow pass: before a frame's pass, the shadow maps of its lights, one depth-only
//! rendering per view that [`crate::shading::shadow_views::plan`] fitted, of the casters
//! that view can hold, with nothing but positions (docs/shadows.md).
//!
//! Each frame slot owns its maps (a frame in flight reads its own), in two depth arrays of
//! `D32_SFLOAT`: the lights' maps, and the smaller maps of the rect and tube lights'
//! quadrature points, each view in one layer's top-left `resolution` squared texels. A
//! slot also owns the buffer of views the shaders read (six per light sample:
//! shadows.glsl) and set 2, which points at both. The arrays grow when a frame needs more
//! layers or texels than they have, and a frame whose views and casters are those the
//! slot's maps already hold renders no map at all.
//!
//! Depth is reversed as in the frame's pass (1 at the near plane, cleared to 0, `GREATER`),
//! which a perspective view stores as `near / z`: its relative precision is the same at
//! every distance, so the near plane can sit a ten-millionth of the way to the farthest
//! receiver and nothing near a light is clipped. No depth bias is rendered: the bias is
//! applied where the maps are read (shading::shadow_maps).

use super::barrier::{image_barrier, pipeline_barrier};
use super::bindings::{
    BINDING_SHADOW_MAPS, BINDING_SHADOW_SAMPLE_MAPS, BINDING_SHADOW_VIEWS,
    BINDING_SHADOW_VIEWS_UNIFORM, SHADOW_VIEW_CUBE, SHADOW_VIEW_ORTHOGRAPHIC,
    SHADOW_VIEW_PERSPECTIVE,
};
use super::buffer::Buffer;
use super::context::Device;
use super::error::VkResultExt;
use super::features::ResourceInfo;
use super::geometry::Uploaded;
use super::image::{Image, ImageDesc};
use super::live::Kind;
use super::pipeline::{create_graphics_pipeline, Descriptors, GraphicsState, Layout};
use super::shaders;
use crate::scene::Shading;
use crate::shading::shadow_maps::DEPTH_ERROR;
use crate::shading::shadow_views::{Layout as ViewLayout, Plan, Projection, View};
use crate::shading::Prepared;
use crate::{Error, Result};
use ash::vk;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The maps' depth format.
pub(crate) const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// One element of the views buffer (`ShadowView` in shadows.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub(crate) struct GpuShadowView {
    pub clip: [[f32; 4]; 4],
    pub params: [f32; 4],
    pub info: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuShadowView>() == 96);
const _: () =
    assert!(super::bindings::MAX_SHADOWED_LIGHTS as usize == crate::scene::MAX_SHADOWED_LIGHTS);

impl GpuShadowView {
    /// A view with no map: whatever reads it is lit.
    const NONE: GpuShadowView = GpuShadowView {
        clip: [[0.0; 4]; 4],
        params: [-1.0, 0.0, 0.0, 0.0],
        info: [0.0; 4],
    };

    /// `view` of kind `kind` (`SHADOW_VIEW_*`), in `layer` of array `array`.
    fn new(view: &View, kind: u32, layer: u32, array: usize) -> Self {
        let [x0, x1, y0, y1] = view.window;
        let side = (x1 - x0).max(y1 - y0) / f64::from(view.resolution);
        let error = match view.projection {
            Projection::Orthographic => DEPTH_ERROR * (view.far - view.near),
            Projection::Perspective => DEPTH_ERROR,
        };
        GpuShadowView {
            clip: view.clip().as_mat4().to_cols_array_2d(),
            params: [layer as f32, kind as f32, side as f32, error as f32],
            info: [view.resolution as f32, array as f32, 0.0, 0.0],
        }
    }
}

impl GpuShadowView {
    /// A cube whose faces are `view`'s frustum about the six axes, face `f` in layer
    /// `layers[f]` (< 0: none) of `array`.
    fn cube(view: &View, layers: [f32; 6], array: usize) -> Self {
        let s = view.origin;
        let tan = view.window[1];
        let side = 2.0 * tan / f64::from(view.resolution);
        GpuShadowView {
            clip: [
                [s.x as f32, s.y as f32, s.z as f32, view.near as f32],
                [tan as f32, 0.0, 0.0, 0.0],
                [layers[0], layers[1], layers[2], layers[3]],
                [layers[4], layers[5], 0.0, 0.0],
            ],
            params: [
                0.0,
                SHADOW_VIEW_CUBE as f32,
                side as f32,
                DEPTH_ERROR as f32,
            ],
            info: [view.resolution as f32, array as f32, 0.0, 0.0],
        }
    }
}

/// A depth-only pipeline for one vertex stride (the smooth vertices' or flat's), which
/// reads nothing but each vertex's position.
pub(crate) struct DepthPipeline {
    raw: vk::Pipeline,
    device: Arc<Device>,
}

impl DepthPipeline {
    fn new(device: &Arc<Device>, layout: &Layout, stride: usize) -> Result<Self> {
        let code = shaders::SHADOW_VERT;
        let module = super::pipeline::ShaderModule::new(device, code)?;
        let stages = [vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(module.raw)
            .name(c"main")];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: stride as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        // Both vertex layouts begin with the position.
        let attributes = [vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        }];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let raw = create_graphics_pipeline(
            device,
            &GraphicsState {
                stages: &stages,
                vertex_input: &vertex_input,
                samples: vk::SampleCountFlags::TYPE_1,
                color_format: None,
                layer_formats: &[],
                depth_format: Some(DEPTH_FORMAT),
                layout: layout.raw(),
                cache: vk::PipelineCache::null(),
            },
        )?;
        device.live.made(Kind::Pipeline);
        Ok(DepthPipeline {
            raw,
            device: device.clone(),
        })
    }
}

impl Drop for DepthPipeline {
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

/// A scene's depth-only pipelines, one per vertex layout its casters use.
pub(crate) struct ShadowPipelines {
    smooth: Option<DepthPipeline>,
    flat: Option<DepthPipeline>,
}

impl ShadowPipelines {
    /// The pipelines `p`'s casting objects need; none where no light has shadows.
    pub fn new(device: &Arc<Device>, layout: &Layout, p: &Prepared, shadows: bool) -> Result<Self> {
        let casts = |flat: bool| {
            shadows
                && p.objects
                    .iter()
                    .any(|o| o.cast_shadows && (o.shading == Shading::Flat) == flat)
        };
        Ok(ShadowPipelines {
            smooth: if casts(false) {
                Some(DepthPipeline::new(
                    device,
                    layout,
                    std::mem::size_of::<super::layout::SmoothVertex>(),
                )?)
            } else {
                None
            },
            flat: if casts(true) {
                Some(DepthPipeline::new(
                    device,
                    layout,
                    std::mem::size_of::<super::layout::FlatVertex>(),
                )?)
            } else {
                None
            },
        })
    }
}

/// A view of one layer of a depth array, to render into.
struct LayerView {
    raw: vk::ImageView,
    device: Arc<Device>,
}

impl Drop for LayerView {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return;
        }
        // SAFETY: no pending submission uses the view; destroyed once.
        unsafe { self.device.raw.destroy_image_view(self.raw, None) };
        self.device.live.freed(Kind::ImageView);
    }
}

/// A depth array and a view of each of its layers.
struct DepthArray {
    // Declared first: the layer views go before their image.
    layers: Vec<LayerView>,
    image: Image,
}

impl DepthArray {
    fn new(device: &Arc<Device>, name: &str, side: u32, layers: u32) -> Result<Self> {
        let image = Image::new(
            device,
            name,
            ImageDesc {
                width: side,
                height: side,
                format: DEPTH_FORMAT,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                aspect: vk::ImageAspectFlags::DEPTH,
                mip_levels: 1,
                host_readable: false,
                array_layers: Some(layers),
            },
        )?;
        let mut out = DepthArray {
            layers: Vec::with_capacity(layers as usize),
            image,
        };
        for layer in 0..layers {
            let info = vk::ImageViewCreateInfo::default()
                .image(out.image.raw())
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(DEPTH_FORMAT)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::DEPTH,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: layer,
                    layer_count: 1,
                });
            device.fault("vkCreateImageView")?;
            // SAFETY: the image is live and bound; the view is owned at once.
            let raw =
                unsafe { device.raw.create_image_view(&info, None) }.ctx("vkCreateImageView")?;
            device.live.made(Kind::ImageView);
            out.layers.push(LayerView {
                raw,
                device: device.clone(),
            });
        }
        Ok(out)
    }

    fn side(&self) -> u32 {
        self.image.desc.width
    }

    fn count(&self) -> u32 {
        self.layers.len() as u32
    }
}

/// The sampler the maps are bound with: `texelFetch` reads them, but a combined image
/// sampler needs one.
struct MapSampler {
    raw: vk::Sampler,
    device: Arc<Device>,
}

impl MapSampler {
    fn new(device: &Arc<Device>) -> Result<Self> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        device.fault("vkCreateSampler")?;
        // SAFETY: valid create info; wrapped at once.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.ctx("vkCreateSampler")?;
        device.live.made(Kind::Sampler);
        Ok(MapSampler {
            raw,
            device: device.clone(),
        })
    }
}

impl Drop for MapSampler {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return;
        }
        // SAFETY: no pending submission uses the sampler.
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
        self.device.live.freed(Kind::Sampler);
    }
}

/// Set 2's pool and its one set.
fn shadow_set(device: &Arc<Device>, layout: &Layout) -> Result<Descriptors> {
    let sizes = [
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_BUFFER,
            descriptor_count: 1,
        },
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::UNIFORM_BUFFER,
            descriptor_count: 1,
        },
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: 2,
        },
    ];
    Descriptors::allocate(device, &sizes, layout.shadow_layout())
}

/// One map to render: which view, into which array's layer, and what to draw.
#[derive(Clone, Debug, PartialEq)]
struct Job {
    sample: usize,
    face: usize,
    array: usize,
    layer: u32,
    view: View,
    casters: Vec<usize>,
}

/// Which array a light sample's maps go into: 1 for a rect's or tube's quadrature
/// points (many, small), 0 for every other light's.
fn array_of(p: &Prepared, sample: usize) -> usize {
    let light = p.lights[sample].light as usize;
    usize::from(matches!(
        p.scene_lights.get(light),
        Some(crate::scene::Light::Rect { .. } | crate::scene::Light::Tube { .. })
    ))
}

/// One frame slot's shadow maps, their views and set 2.
pub(crate) struct SlotShadows {
    // Declared first: the set goes before the buffer and images it names.
    set: Descriptors,
    views: Buffer,
    arrays: [Option<DepthArray>; 2],
    /// A one-texel array bound where an array has no map yet.
    placeholder: DepthArray,
    sampler: MapSampler,
    /// What the set points at now, per binding.
    bound: [vk::ImageView; 2],
    /// The maps the arrays hold: a frame whose jobs are these renders none.
    held: Option<Vec<Job>>,
    /// The maps the frame being recorded renders, held once it is submitted.
    pending: Option<Vec<Job>>,
    /// The eye the views buffer was written for: the views are relative to it.
    written: Option<(glam::DVec3, Vec<GpuShadowView>)>,
}

impl SlotShadows {
    /// The views buffer for `samples` light samples, the set and an empty placeholder map.
    pub fn new(
        device: &Arc<Device>,
        layout: &Layout,
        samples: usize,
        resources: &mut Vec<ResourceInfo>,
    ) -> Result<Self> {
        // One view per light sample (the uniform block's binding covers what it holds).
        let bytes = (samples.max(1) * std::mem::size_of::<GpuShadowView>()) as u64;
        resources.push(ResourceInfo {
            kind: "buffer",
            name: "shadow views".into(),
            size: bytes.to_string(),
        });
        let views = Buffer::new(
            device,
            "shadow views",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let placeholder = DepthArray::new(device, "shadow map placeholder", 1, 1)?;
        let mut out = SlotShadows {
            set: shadow_set(device, layout)?,
            views,
            arrays: [None, None],
            placeholder,
            sampler: MapSampler::new(device)?,
            bound: [vk::ImageView::null(); 2],
            held: None,
            pending: None,
            written: None,
        };
        out.point_set(device);
        Ok(out)
    }

    /// Set 2, to bind for a shadowed frame.
    pub fn set(&self) -> vk::DescriptorSet {
        self.set.set
    }

    /// Device memory the maps take, bytes.
    pub fn bytes(&self) -> u64 {
        self.arrays
            .iter()
            .flatten()
            .map(|a| 4 * u64::from(a.side()) * u64::from(a.side()) * u64::from(a.count()))
            .sum()
    }

    /// Points set 2 at the views buffer and at each array (or the placeholder), where it
    /// does not already.
    fn point_set(&mut self, device: &Device) {
        let views = [self.arrays[0].as_ref(), self.arrays[1].as_ref()]
            .map(|a| a.unwrap_or(&self.placeholder).image.view());
        if views == self.bound {
            return;
        }
        let buffer = [vk::DescriptorBufferInfo {
            buffer: self.views.raw(),
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let block = (u64::from(super::bindings::SHADOW_VIEW_UNIFORM_CAPACITY)
            * std::mem::size_of::<GpuShadowView>() as u64)
            .min(self.views.len());
        let uniform = [vk::DescriptorBufferInfo {
            buffer: self.views.raw(),
            offset: 0,
            range: block,
        }];
        let images = views.map(|view| {
            [vk::DescriptorImageInfo {
                sampler: self.sampler.raw,
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }]
        });
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(self.set.set)
                .dst_binding(BINDING_SHADOW_VIEWS)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&buffer),
            vk::WriteDescriptorSet::default()
                .dst_set(self.set.set)
                .dst_binding(BINDING_SHADOW_VIEWS_UNIFORM)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&uniform),
            vk::WriteDescriptorSet::default()
                .dst_set(self.set.set)
                .dst_binding(BINDING_SHADOW_MAPS)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&images[0]),
            vk::WriteDescriptorSet::default()
                .dst_set(self.set.set)
                .dst_binding(BINDING_SHADOW_SAMPLE_MAPS)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&images[1]),
        ];
        // SAFETY: the set, buffer, views and sampler are live; no pending submission uses
        // the set (its slot's last frame has been waited for).
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        self.bound = views;
    }

    /// Lays out `plan` in this slot's maps for the frame of `p`: each view a layer of its
    /// array (grown where it has too few layers or texels), the views buffer written, set 2
    /// pointed at them. Returns whether the maps must be rendered (they already hold these
    /// views where not). Fails, naming the limit, where the device cannot hold the maps.
    pub fn update(&mut self, device: &Arc<Device>, plan: &Plan, p: &Prepared) -> Result<bool> {
        let mut jobs = Vec::with_capacity(plan.view_count());
        let mut next = [0u32; 2];
        let mut side = [0u32; 2];
        for s in &plan.samples {
            let array = array_of(p, s.sample);
            for (face, f) in s.faces.iter().enumerate() {
                let Some(f) = f else { continue };
                jobs.push(Job {
                    sample: s.sample,
                    face,
                    array,
                    layer: next[array],
                    view: f.view,
                    casters: f.casters.clone(),
                });
                next[array] += 1;
                side[array] = side[array].max(f.view.resolution);
            }
        }
        let limits = &device.properties.limits;
        for a in 0..2 {
            if side[a] > limits.max_image_dimension2_d {
                return Err(Error::Usage(format!(
                    "shadows.resolution: {} texels exceeds {}'s maxImageDimension2D ({})",
                    side[a], device.info.name, limits.max_image_dimension2_d
                )));
            }
            if next[a] > limits.max_image_array_layers {
                return Err(Error::Usage(format!(
                    "shadows: this frame needs {} shadow maps of one size; {} holds at most {} (maxImageArrayLayers): lower the samples of the rect and tube lights with shadows",
                    next[a], device.info.name, limits.max_image_array_layers
                )));
            }
        }
        let bytes: u64 = (0..2)
            .map(|a| 4 * u64::from(side[a]) * u64::from(side[a]) * u64::from(next[a]))
            .sum();
        if device.memory_bytes > 0 && bytes > device.memory_bytes {
            return Err(Error::Usage(format!(
                "shadows: this frame's shadow maps need {:.1} GiB; {} has {:.1} GiB: lower shadows.resolution or the lights' samples",
                bytes as f64 / f64::from(1u32 << 30),
                device.info.name,
                device.memory_bytes as f64 / f64::from(1u32 << 30)
            )));
        }
        for a in 0..2 {
            let fits = self.arrays[a]
                .as_ref()
                .is_some_and(|x| x.side() >= side[a] && x.count() >= next[a]);
            if next[a] > 0 && !fits {
                // Grown to what this frame needs, and at least what the array had.
                let (old_side, old_count) = self.arrays[a]
                    .as_ref()
                    .map_or((0, 0), |x| (x.side(), x.count()));
                self.arrays[a] = None;
                self.held = None;
                let name = if a == 0 {
                    "shadow maps"
                } else {
                    "quadrature point shadow maps"
                };
                self.arrays[a] = Some(DepthArray::new(
                    device,
                    name,
                    side[a].max(old_side),
                    next[a].max(old_count),
                )?);
            }
        }
        self.point_set(device);
        // The views, an entry per light sample, where they differ from those written: a
        // cube's six faces in its one entry (shadows.glsl).
        let mut views = vec![GpuShadowView::NONE; p.lights.len()];
        for s in &plan.samples {
            let faces: Vec<&Job> = jobs.iter().filter(|j| j.sample == s.sample).collect();
            let Some(first) = faces.first() else { continue };
            views[s.sample] = match s.layout {
                ViewLayout::Single => {
                    let kind = match first.view.projection {
                        Projection::Orthographic => SHADOW_VIEW_ORTHOGRAPHIC,
                        Projection::Perspective => SHADOW_VIEW_PERSPECTIVE,
                    };
                    GpuShadowView::new(&first.view, kind, first.layer, first.array)
                }
                ViewLayout::Cube => {
                    let mut layers = [-1.0f32; 6];
                    for j in &faces {
                        layers[j.face] = j.layer as f32;
                    }
                    GpuShadowView::cube(&first.view, layers, first.array)
                }
            };
        }
        let eye = p.camera.eye;
        if self.written.as_ref() != Some(&(eye, views.clone())) {
            let bytes: &[u8] = bytemuck::cast_slice(&views);
            self.views.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
            self.written = Some((eye, views));
        }
        // Unchanged in the world (the same views from the same eye), the maps stand.
        let world: Vec<Job> = jobs
            .into_iter()
            .map(|mut j| {
                j.view.origin += eye;
                j
            })
            .collect();
        let render = self.held.as_ref() != Some(&world);
        self.pending = render.then_some(world);
        Ok(render)
    }

    /// The frame [`SlotShadows::record`] recorded was submitted: its maps are held.
    pub fn submitted(&mut self) {
        if let Some(jobs) = self.pending.take() {
            self.held = Some(jobs);
        }
    }

    /// Records the shadow pass of the jobs [`SlotShadows::update`] laid out: the arrays into
    /// depth-attachment layout, one rendering per map of its casters' triangles (every
    /// one: culling's choice is the camera's), and the arrays into the layout the frame's
    /// shaders read.
    pub fn record(
        &self,
        device: &Device,
        cb: vk::CommandBuffer,
        layout: &Layout,
        pipelines: &ShadowPipelines,
        uploaded: &Uploaded,
        p: &Prepared,
    ) {
        let Some(jobs) = &self.pending else { return };
        let depth_stage = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        // The placeholder too: bound where an array has no map, it must be in the layout
        // set 2 names, though nothing reads it.
        let arrays: Vec<&DepthArray> = self
            .arrays
            .iter()
            .flatten()
            .chain(std::iter::once(&self.placeholder))
            .collect();
        let to_attachment: Vec<_> = arrays
            .iter()
            .map(|a| {
                image_barrier(
                    &a.image,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                    vk::PipelineStageFlags2::FRAGMENT_SHADER,
                    vk::AccessFlags2::NONE,
                    depth_stage,
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                )
            })
            .collect();
        pipeline_barrier(device, cb, &to_attachment, &[]);
        let raw = &device.raw;
        for job in jobs {
            let Some(array) = self.arrays[job.array].as_ref() else {
                continue;
            };
            let side = job.view.resolution;
            let area = vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: vk::Extent2D {
                    width: side,
                    height: side,
                },
            };
            let attachment = vk::RenderingAttachmentInfo::default()
                .image_view(array.layers[job.layer as usize].raw)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0,
                    },
                });
            let rendering = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .depth_attachment(&attachment);
            // SAFETY: cb is recording outside a rendering; the layer is in the attachment
            // layout the barrier above set.
            unsafe { raw.cmd_begin_rendering(cb, &rendering) };
            let viewport = vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: side as f32,
                height: side as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            // SAFETY: the depth pipelines declare a dynamic viewport and scissor.
            unsafe { raw.cmd_set_viewport(cb, 0, &[viewport]) };
            // SAFETY: as above.
            unsafe { raw.cmd_set_scissor(cb, 0, &[area]) };
            // The view's clip matrix with the eye moved back in: the views in `held` are
            // in world space.
            let mut view = job.view;
            view.origin -= p.camera.eye;
            let clip = view.clip();
            let mut bound: Option<vk::Pipeline> = None;
            for draw in uploaded
                .draws
                .iter()
                .filter(|d| job.casters.contains(&(d.object as usize)))
            {
                let flat = draw.shading == Shading::Flat;
                let (pipeline, vertices, indices) = if flat {
                    (
                        &pipelines.flat,
                        &uploaded.flat_vertices,
                        &uploaded.flat_indices,
                    )
                } else {
                    (
                        &pipelines.smooth,
                        &uploaded.smooth_vertices,
                        &uploaded.smooth_indices,
                    )
                };
                let (Some(pipeline), Some(vertices), Some(indices)) = (pipeline, vertices, indices)
                else {
                    continue;
                };
                if bound != Some(pipeline.raw) {
                    // SAFETY: the pipeline is compatible with the shared layout and a
                    // depth-only rendering of this format.
                    unsafe {
                        raw.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline.raw)
                    };
                    bound = Some(pipeline.raw);
                }
                let m = (clip * p.objects[draw.object as usize].model).as_mat4();
                let mut constants = [0u8; std::mem::size_of::<super::layout::DrawConstants>()];
                constants[..64].copy_from_slice(bytemuck::bytes_of(&m.to_cols_array()));
                // SAFETY: the push range covers these bytes for both stages.
                unsafe {
                    raw.cmd_push_constants(
                        cb,
                        layout.raw(),
                        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                        0,
                        &constants,
                    )
                };
                // SAFETY: the buffers are live and visible to vertex input (uploaded).
                unsafe { raw.cmd_bind_vertex_buffers(cb, 0, &[vertices.raw()], &[0]) };
                // SAFETY: as above.
                unsafe { raw.cmd_bind_index_buffer(cb, indices.raw(), 0, vk::IndexType::UINT32) };
                // SAFETY: the draw's range lies in the index buffer and its indices in the
                // object's vertices at the offset.
                unsafe {
                    raw.cmd_draw_indexed(
                        cb,
                        draw.index_count,
                        1,
                        draw.first_index,
                        draw.vertex_offset,
                        0,
                    )
                };
            }
            // SAFETY: matches the cmd_begin_rendering above.
            unsafe { raw.cmd_end_rendering(cb) };
        }
        let to_read: Vec<_> = arrays
            .iter()
            .map(|a| {
                image_barrier(
                    &a.image,
                    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    depth_stage,
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                    vk::PipelineStageFlags2::FRAGMENT_SHADER,
                    vk::AccessFlags2::SHADER_SAMPLED_READ,
                )
            })
            .collect();
        pipeline_barrier(device, cb, &to_read, &[]);
    }

    /// The arrays, for `--explain`.
    pub fn describe(&self) -> Vec<ResourceInfo> {
        self.arrays
            .iter()
            .flatten()
            .map(|a| ResourceInfo {
                kind: "image",
                name: "shadow maps".into(),
                size: format!("{0}x{0} {DEPTH_FORMAT:?} x{1} layers", a.side(), a.count()),
            })
            .collect()
    }
}
