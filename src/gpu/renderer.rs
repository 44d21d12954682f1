//! One render on the GPU: build what the scene needs, upload, draw, read back.

use super::bindings::{LIGHT_DIRECTIONAL, LIGHT_POINT, SPECULAR_BLINN, SPECULAR_PHONG};
use super::buffer::Buffer;
use super::commands::{CommandPool, Fence, Timestamps};
use super::context::{ContextOptions, Device, DeviceInfo};
use super::image::{Image, ImageDesc};
use super::layout::{FlatVertex, FrameUniforms, GpuLight, GpuObject, SmoothVertex, Specialization};
use super::pipeline::{Descriptors, Layout, Pipeline, PipelineDesc};
use crate::image::{Format, Image as OutImage, Pixels};
use crate::scene::{Encoding, Interpolation, SampleKind, Shading, SpecularModel};
use crate::shading::Prepared;
use crate::{Error, Result};
use ash::vk;
use glam::{DMat4, DVec3};
use gpu_allocator::MemoryLocation;
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;

/// A pipeline as built for a scene, for the report.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PipelineInfo {
    /// "flat", "gouraud" or "phong".
    pub shading: &'static str,
    /// "perspective" or "screen".
    pub interpolation: &'static str,
    /// The specialization constants it was built with.
    pub specialization: serde_json::Value,
}

/// Where a GPU render's time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct GpuTimings {
    /// Building the pipelines.
    pub pipelines: f64,
    /// Creating buffers, filling the staging buffer and copying to the device.
    pub upload: f64,
    /// Drawing, by timestamp queries (`None` where the queue has no timestamps).
    pub gpu: Option<f64>,
    /// Wall time of the draw submission, including the GPU work.
    pub draw: f64,
    /// Copying the image to host memory and converting rows.
    pub readback: f64,
}

/// The result of one GPU render.
pub struct GpuFrame {
    /// The image, row 0 at the top.
    pub image: OutImage,
    /// Timings.
    pub timings: GpuTimings,
    /// The pipelines built.
    pub pipelines: Vec<PipelineInfo>,
}

/// A Vulkan device ready to render scenes.
pub struct GpuRenderer {
    fence: Fence,
    pool: CommandPool,
    layout: Layout,
    validate: bool,
    device: Arc<Device>,
}

impl GpuRenderer {
    /// Creates the instance and device.
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let device = Device::new(options)?;
        let renderer = GpuRenderer {
            fence: Fence::new(&device)?,
            pool: CommandPool::new(&device)?,
            layout: Layout::new(&device)?,
            validate: options.validate,
            device,
        };
        renderer.check_validation()?;
        Ok(renderer)
    }

    /// The device in use.
    pub fn device_info(&self) -> &DeviceInfo {
        &self.device.info
    }

    /// Supported sample counts for colour and depth together.
    pub fn supported_msaa(&self) -> Vec<u32> {
        let counts = self.device.sample_counts();
        [1u32, 2, 4, 8]
            .into_iter()
            .filter(|n| counts.contains(vk::SampleCountFlags::from_raw(*n)))
            .collect()
    }

    fn check_validation(&self) -> Result<()> {
        let messages = self.device.take_messages();
        if self.validate && !messages.is_empty() {
            return Err(Error::Validation(messages));
        }
        Ok(())
    }

    /// Renders `p` into an image for `format`.
    pub fn render(&self, p: &Prepared, format: Format) -> Result<GpuFrame> {
        let result = self.render_inner(p, format);
        // Validation messages outrank whatever else happened: they explain it.
        self.check_validation()?;
        result
    }

    fn render_inner(&self, p: &Prepared, format: Format) -> Result<GpuFrame> {
        let device = &self.device;
        let supported = self.supported_msaa();
        if !supported.contains(&p.msaa) {
            return Err(Error::Usage(format!(
                "output.msaa = {}: {} supports {:?}",
                p.msaa, device.info.name, supported
            )));
        }
        let max = device.properties.limits.max_image_dimension2_d;
        if p.width > max || p.height > max {
            return Err(Error::Usage(format!(
                "{}x{}: {} supports images up to {max}x{max}",
                p.width, p.height, device.info.name
            )));
        }
        let range = u64::from(device.properties.limits.max_storage_buffer_range);
        let light_bytes = (p.lights.len() * std::mem::size_of::<GpuLight>()) as u64;
        if light_bytes > range {
            return Err(Error::Usage(format!(
                "{} light samples need {light_bytes} bytes; {} allows {range} in one storage buffer: lower the lights' samples",
                p.lights.len(),
                device.info.name
            )));
        }
        let object_bytes = (p.objects.len() * std::mem::size_of::<GpuObject>()) as u64;
        if object_bytes > range {
            return Err(Error::Usage(format!("{} objects exceed {}'s storage buffer range of {range} bytes", p.objects.len(), device.info.name)));
        }
        let color_format = match (format, p.encoding) {
            (Format::Exr, _) => vk::Format::R32G32B32A32_SFLOAT,
            (Format::Png, Encoding::Linear) => vk::Format::R8G8B8A8_UNORM,
            (Format::Png, Encoding::Srgb) => vk::Format::R8G8B8A8_SRGB,
        };
        let depth_format = vk::Format::D32_SFLOAT;
        let samples = vk::SampleCountFlags::from_raw(p.msaa);
        let mut timings = GpuTimings::default();

        // Pipelines: one per (technique, interpolation) the scene uses.
        let t = Instant::now();
        let mut keys: Vec<(Shading, Interpolation)> = p
            .objects
            .iter()
            .map(|o| {
                (
                    o.shading,
                    if o.shading == Shading::Flat {
                        Interpolation::Perspective
                    } else {
                        o.interpolation
                    },
                )
            })
            .collect();
        keys.sort();
        keys.dedup();
        let pipelines: Vec<Pipeline> = keys
            .iter()
            .map(|&(shading, interpolation)| {
                let specular = p
                    .objects
                    .iter()
                    .filter(|o| {
                        o.shading == shading
                            && (shading == Shading::Flat || o.interpolation == interpolation)
                    })
                    .any(|o| o.material.ks.max_element() > 0.0);
                let desc = PipelineDesc {
                    shading,
                    interpolation,
                    color_format,
                    depth_format,
                    samples,
                    specialization: Specialization {
                        light_count: p.lights.len() as u32,
                        specular: u32::from(specular),
                    },
                };
                Pipeline::new(device, &self.layout, desc)
            })
            .collect::<Result<_>>()?;
        timings.pipelines = ms(t);

        // Geometry and uniforms.
        let t = Instant::now();
        let geometry = Geometry::build(p);
        let frame = FrameUniforms {
            view_proj: p.camera.view_proj.as_mat4().to_cols_array_2d(),
            ambient: v4(p.ambient, 0.0),
            view_dir: match p.camera.ortho_view_dir {
                Some(v) => v4(v, 1.0),
                None => [0.0; 4],
            },
        };
        let lights: Vec<GpuLight> = p
            .lights
            .iter()
            .map(|l| GpuLight {
                position: v4(
                    l.position,
                    match l.kind {
                        SampleKind::Point => LIGHT_POINT,
                        SampleKind::Directional => LIGHT_DIRECTIONAL,
                    } as f32,
                ),
                intensity: v4(l.intensity, 0.0),
                attenuation: v4(l.attenuation, 0.0),
                panel: match l.panel_normal {
                    Some(n) => v4(n, 1.0),
                    None => [0.0; 4],
                },
            })
            .collect();
        let objects: Vec<GpuObject> = p
            .objects
            .iter()
            .map(|o| GpuObject {
                model: o.model.as_mat4().to_cols_array_2d(),
                normal_matrix: DMat4::from_mat3(o.normal_matrix)
                    .as_mat4()
                    .to_cols_array_2d(),
                ka: v4(o.material.ka, 0.0),
                kd: v4(o.material.kd, 0.0),
                ks: v4(o.material.ks, 0.0),
                params: [
                    o.material.shininess as f32,
                    match o.material.specular {
                        SpecularModel::Phong => SPECULAR_PHONG,
                        SpecularModel::Blinn => SPECULAR_BLINN,
                    } as f32,
                    0.0,
                    0.0,
                ],
            })
            .collect();
        let frame_buf = Buffer::with_data(
            device,
            "frame uniforms",
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            bytemuck::bytes_of(&frame),
        )?;
        let light_buf = Buffer::with_data(
            device,
            "lights",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&lights),
        )?;
        let object_buf = Buffer::with_data(
            device,
            "objects",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&objects),
        )?;
        let descriptors =
            Descriptors::new(device, &self.layout, &frame_buf, &light_buf, &object_buf)?;
        let uploaded = geometry.upload(device, &self.pool, &self.fence)?;
        timings.upload = ms(t);

        // Targets.
        let t = Instant::now();
        let color_usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let target = Image::new(
            device,
            "colour target",
            ImageDesc {
                width: p.width,
                height: p.height,
                format: color_format,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: color_usage,
                aspect: vk::ImageAspectFlags::COLOR,
            },
        )?;
        let msaa_target = if p.msaa > 1 {
            Some(Image::new(
                device,
                "multisampled colour",
                ImageDesc {
                    width: p.width,
                    height: p.height,
                    format: color_format,
                    samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    aspect: vk::ImageAspectFlags::COLOR,
                },
            )?)
        } else {
            None
        };
        let depth = Image::new(
            device,
            "depth",
            ImageDesc {
                width: p.width,
                height: p.height,
                format: depth_format,
                samples,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                aspect: vk::ImageAspectFlags::DEPTH,
            },
        )?;
        let timestamps = if device.timestamps {
            Some(Timestamps::new(device)?)
        } else {
            None
        };

        let cb = self.pool.begin()?;
        if let Some(ts) = &timestamps {
            ts.reset(cb);
        }
        let to_attachment = |img: &Image,
                             layout: vk::ImageLayout,
                             stage: vk::PipelineStageFlags2,
                             access: vk::AccessFlags2| {
            image_barrier(
                img,
                vk::ImageLayout::UNDEFINED,
                layout,
                vk::PipelineStageFlags2::NONE,
                vk::AccessFlags2::NONE,
                stage,
                access,
            )
        };
        let color_stage = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
        let color_access = vk::AccessFlags2::COLOR_ATTACHMENT_WRITE;
        let depth_stage = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let depth_access = vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ;
        let mut barriers = vec![
            to_attachment(
                &target,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                color_stage,
                color_access,
            ),
            to_attachment(
                &depth,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                depth_stage,
                depth_access,
            ),
        ];
        if let Some(m) = &msaa_target {
            barriers.push(to_attachment(
                m,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                color_stage,
                color_access,
            ));
        }
        pipeline_barrier(device, cb, &barriers, &[]);
        if let Some(ts) = &timestamps {
            ts.write(cb, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        let clear = vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [
                    p.background.x as f32,
                    p.background.y as f32,
                    p.background.z as f32,
                    0.0,
                ],
            },
        };
        let mut color_attachment = vk::RenderingAttachmentInfo::default()
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(clear);
        color_attachment = match &msaa_target {
            Some(m) => color_attachment
                .image_view(m.view())
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(target.view())
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            None => color_attachment.image_view(target.view()),
        };
        let color_attachments = [color_attachment];
        let depth_attachment = vk::RenderingAttachmentInfo::default()
            .image_view(depth.view())
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 0.0,
                    stencil: 0,
                },
            });
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D {
                width: p.width,
                height: p.height,
            },
        };
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&color_attachments)
            .depth_attachment(&depth_attachment);
        let raw = &device.raw;
        // SAFETY: cb is recording; the attachments are in the layouts named above.
        unsafe { raw.cmd_begin_rendering(cb, &rendering) };
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: p.width as f32,
            height: p.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: dynamic viewport state is declared by every pipeline.
        unsafe { raw.cmd_set_viewport(cb, 0, &[viewport]) };
        // SAFETY: as above, for the scissor.
        unsafe { raw.cmd_set_scissor(cb, 0, &[area]) };
        // SAFETY: the set matches the shared layout and its buffers outlive the submission.
        unsafe {
            raw.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw(),
                0,
                &[descriptors.set],
                &[],
            )
        };
        for draw in &geometry.draws {
            let key = (draw.shading, draw.interpolation);
            let pipeline = &pipelines[keys
                .iter()
                .position(|k| *k == key)
                .expect("invariant: a pipeline per key")];
            let (vb, ib) = match draw.shading {
                Shading::Flat => (
                    uploaded.flat_vertices.as_ref(),
                    uploaded.flat_indices.as_ref(),
                ),
                _ => (
                    uploaded.smooth_vertices.as_ref(),
                    uploaded.smooth_indices.as_ref(),
                ),
            };
            let (Some(vb), Some(ib)) = (vb, ib) else {
                continue;
            };
            // SAFETY: the pipeline is compatible with the bound layout and rendering formats.
            unsafe { raw.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline.raw()) };
            // SAFETY: the push range covers 4 bytes for both stages.
            unsafe {
                raw.cmd_push_constants(
                    cb,
                    self.layout.raw(),
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    &draw.object.to_ne_bytes(),
                )
            };
            // SAFETY: the buffers are live and were made visible to vertex input by the upload barrier.
            unsafe { raw.cmd_bind_vertex_buffers(cb, 0, &[vb.raw()], &[0]) };
            // SAFETY: as above.
            unsafe { raw.cmd_bind_index_buffer(cb, ib.raw(), 0, vk::IndexType::UINT32) };
            // SAFETY: the index range and vertex offset lie inside the uploaded buffers.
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
        // SAFETY: matches cmd_begin_rendering above.
        unsafe { raw.cmd_end_rendering(cb) };
        if let Some(ts) = &timestamps {
            ts.write(cb, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
        }
        let to_transfer = image_barrier(
            &target,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            color_stage,
            color_access,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_READ,
        );
        pipeline_barrier(device, cb, &[to_transfer], &[]);
        self.pool.submit_and_wait(cb, &self.fence)?;
        timings.draw = ms(t);
        timings.gpu = match &timestamps {
            Some(ts) => Some(ts.elapsed_ms()?),
            None => None,
        };

        // Readback: image -> host-visible buffer with tight rows, then rows to pixels.
        let t = Instant::now();
        let texel = if format == Format::Exr { 16u64 } else { 4 };
        let size = u64::from(p.width) * u64::from(p.height) * texel;
        let readback = Buffer::new(
            device,
            "readback",
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let cb = self.pool.begin()?;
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
                width: p.width,
                height: p.height,
                depth: 1,
            },
        };
        // SAFETY: the image is in TRANSFER_SRC_OPTIMAL (barrier above); the buffer fits it.
        unsafe {
            raw.cmd_copy_image_to_buffer(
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
        self.pool.submit_and_wait(cb, &self.fence)?;
        let bytes = &readback.mapped()[..size as usize];
        let pixels = match format {
            Format::Exr => Pixels::Rgba32F(bytemuck::pod_collect_to_vec::<u8, f32>(bytes)),
            Format::Png => Pixels::Rgba8(bytes.to_vec()),
        };
        timings.readback = ms(t);
        let info = pipelines
            .iter()
            .map(|pl| PipelineInfo {
                shading: pl.desc.shading.name(),
                interpolation: pl.desc.interpolation.name(),
                specialization: serde_json::json!({
                    "light_samples": pl.desc.specialization.light_count,
                    "specular": pl.desc.specialization.specular != 0,
                }),
            })
            .collect();
        Ok(GpuFrame {
            image: OutImage {
                width: p.width,
                height: p.height,
                pixels,
                encoding: p.encoding,
            },
            timings,
            pipelines: info,
        })
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

fn image_barrier(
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
        .subresource_range(Image::range(img.desc.aspect))
}

fn pipeline_barrier(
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

/// One indexed draw of one object.
struct Draw {
    object: u32,
    shading: Shading,
    interpolation: Interpolation,
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
}

/// Vertex and index data for the whole scene, in one buffer pair per vertex layout.
struct Geometry {
    smooth: Vec<SmoothVertex>,
    smooth_indices: Vec<u32>,
    flat: Vec<FlatVertex>,
    flat_indices: Vec<u32>,
    draws: Vec<Draw>,
}

struct Uploaded {
    smooth_vertices: Option<Buffer>,
    smooth_indices: Option<Buffer>,
    flat_vertices: Option<Buffer>,
    flat_indices: Option<Buffer>,
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Geometry {
    fn build(p: &Prepared) -> Self {
        let mut g = Geometry {
            smooth: Vec::new(),
            smooth_indices: Vec::new(),
            flat: Vec::new(),
            flat_indices: Vec::new(),
            draws: Vec::new(),
        };
        for (i, o) in p.objects.iter().enumerate() {
            let m = &o.mesh;
            if m.triangles.is_empty() {
                continue;
            }
            match o.shading {
                Shading::Flat => {
                    // Each polygon gets its own corners, all carrying its centroid and normal.
                    let base = g.flat.len() as i32;
                    let first = g.flat_indices.len() as u32;
                    let mut local = 0u32;
                    for poly in &m.polygons {
                        let corners = &m.polygon_vertices
                            [poly.first as usize..(poly.first + poly.len) as usize];
                        for &v in corners {
                            g.flat.push(FlatVertex {
                                position: f3(m.positions[v as usize]),
                                centroid: f3(poly.centroid),
                                normal: f3(poly.normal),
                            });
                        }
                        for k in 1..poly.len.saturating_sub(1) {
                            g.flat_indices
                                .extend_from_slice(&[local, local + k, local + k + 1]);
                        }
                        local += poly.len;
                    }
                    g.draws.push(Draw {
                        object: i as u32,
                        shading: o.shading,
                        interpolation: Interpolation::Perspective,
                        first_index: first,
                        index_count: g.flat_indices.len() as u32 - first,
                        vertex_offset: base,
                    });
                }
                Shading::Gouraud | Shading::Phong => {
                    let base = g.smooth.len() as i32;
                    let first = g.smooth_indices.len() as u32;
                    g.smooth
                        .extend(
                            m.positions
                                .iter()
                                .zip(&m.normals)
                                .map(|(pp, n)| SmoothVertex {
                                    position: f3(*pp),
                                    normal: f3(*n),
                                }),
                        );
                    g.smooth_indices.extend(m.triangles.iter().flatten());
                    g.draws.push(Draw {
                        object: i as u32,
                        shading: o.shading,
                        interpolation: o.interpolation,
                        first_index: first,
                        index_count: g.smooth_indices.len() as u32 - first,
                        vertex_offset: base,
                    });
                }
            }
        }
        g
    }

    /// Copies everything through one staging buffer into device-local buffers.
    fn upload(&self, device: &Arc<Device>, pool: &CommandPool, fence: &Fence) -> Result<Uploaded> {
        let parts: [(&[u8], vk::BufferUsageFlags, &str); 4] = [
            (
                bytemuck::cast_slice(&self.smooth),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "smooth vertices",
            ),
            (
                bytemuck::cast_slice(&self.smooth_indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
                "smooth indices",
            ),
            (
                bytemuck::cast_slice(&self.flat),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "flat vertices",
            ),
            (
                bytemuck::cast_slice(&self.flat_indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
                "flat indices",
            ),
        ];
        let total: usize = parts.iter().map(|p| p.0.len()).sum();
        if total == 0 {
            return Ok(Uploaded {
                smooth_vertices: None,
                smooth_indices: None,
                flat_vertices: None,
                flat_indices: None,
            });
        }
        let mut staging = Buffer::new(
            device,
            "staging",
            total as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let mut out: Vec<Option<Buffer>> = Vec::new();
        let cb = pool.begin()?;
        let mut offset = 0usize;
        for (bytes, usage, name) in parts {
            if bytes.is_empty() {
                out.push(None);
                continue;
            }
            staging.mapped_mut()[offset..offset + bytes.len()].copy_from_slice(bytes);
            let dst = Buffer::new(
                device,
                name,
                bytes.len() as u64,
                usage | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            let region = vk::BufferCopy {
                src_offset: offset as u64,
                dst_offset: 0,
                size: bytes.len() as u64,
            };
            // SAFETY: both buffers are live and the region lies inside each.
            unsafe {
                device
                    .raw
                    .cmd_copy_buffer(cb, staging.raw(), dst.raw(), &[region])
            };
            offset += bytes.len();
            out.push(Some(dst));
        }
        let barrier = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(
                vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT
                    | vk::PipelineStageFlags2::INDEX_INPUT,
            )
            .dst_access_mask(
                vk::AccessFlags2::VERTEX_ATTRIBUTE_READ | vk::AccessFlags2::INDEX_READ,
            );
        let barriers = [barrier];
        let dep = vk::DependencyInfo::default().memory_barriers(&barriers);
        // SAFETY: cb is recording outside a rendering scope.
        unsafe { device.raw.cmd_pipeline_barrier2(cb, &dep) };
        pool.submit_and_wait(cb, fence)?;
        let mut it = out.into_iter();
        Ok(Uploaded {
            smooth_vertices: it.next().flatten(),
            smooth_indices: it.next().flatten(),
            flat_vertices: it.next().flatten(),
            flat_indices: it.next().flatten(),
        })
    }
}
