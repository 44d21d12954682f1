//! wgpu-sheen: a minimal wgpu (Vulkan backend) renderer of sheen's benchmark scenes, the
//! comparator that sheen's performance figures are quoted against. Not part of sheen.
//!
//!   wgpu-sheen SCENE -o OUT.png                        one image; time from start to PNG on disk
//!   wgpu-sheen bench SCENE [--frames N] [--report FILE] [--keep-maps]
//!                                                      JSON: frame_ms_median, first_image_ms, ...
//!
//! It draws sheen's built-in shapes with Phong shading, point and directional lights, and
//! shadow maps as wgpu's shadow example makes them (shadows.rs); see README.md.

mod scene;
mod shadows;
mod shapes;

use bytemuck::{Pod, Zeroable};
use scene::{Light, Scene};
use std::time::Instant;
use wgpu::util::DeviceExt;

pub const MAX_LIGHTS: usize = 8;
pub const MAX_OBJECTS: usize = 16;
pub const MAX_SHADOWED_LIGHTS: usize = 4;
const WARMUP: usize = 3;
const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct LightU {
    position: [f32; 4],
    intensity: [f32; 4],
    attenuation: [f32; 4],
    shadow: [i32; 4],
}

/// The frame's uniform block of phong.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameU {
    view_proj: [[f32; 4]; 4],
    ambient: [f32; 4],
    counts: [u32; 4],
    lights: [LightU; MAX_LIGHTS],
    shadow_views: [[[f32; 4]; 4]; shadows::MAX_VIEWS],
}

/// An object's uniform block of phong.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ObjectU {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
    ka: [f32; 4],
    kd: [f32; 4],
    ks: [f32; 4],
    flags: [u32; 4],
}

fn v4(v: [f64; 3], w: f64) -> [f32; 4] {
    [v[0] as f32, v[1] as f32, v[2] as f32, w as f32]
}

/// The lights in sheen's order of summation: point lights first, then directional ones.
fn ordered_lights(s: &Scene) -> Vec<&Light> {
    let points = s.lights.iter().filter(|l| matches!(l, Light::Point { .. }));
    let directionals = s
        .lights
        .iter()
        .filter(|l| matches!(l, Light::Directional { .. }));
    points.chain(directionals).collect()
}

impl FrameU {
    fn new(s: &Scene, plan: &shadows::Plan) -> Self {
        let eye = s.eye();
        let (points, directionals) = light_counts(s);
        let mut u = FrameU {
            view_proj: s.view_proj().as_mat4().to_cols_array_2d(),
            ambient: v4(s.ambient.intensity, 0.0),
            counts: [points, directionals, u32::from(!plan.views.is_empty()), 0],
            lights: [LightU::zeroed(); MAX_LIGHTS],
            shadow_views: [[[0.0; 4]; 4]; shadows::MAX_VIEWS],
        };
        for (k, light) in ordered_lights(s).into_iter().enumerate() {
            let shadow = [plan.first_view[k], 0, 0, 0];
            u.lights[k] = match *light {
                Light::Point {
                    position,
                    intensity,
                    attenuation,
                    ..
                } => LightU {
                    position: v4((glam::DVec3::from(position) - eye).into(), 0.0),
                    intensity: v4(intensity, 0.0),
                    attenuation: v4(attenuation, 0.0),
                    shadow,
                },
                Light::Directional {
                    direction,
                    intensity,
                    ..
                } => LightU {
                    position: v4((-glam::DVec3::from(direction).normalize()).into(), 1.0),
                    intensity: v4(intensity, 0.0),
                    attenuation: [1.0, 0.0, 0.0, 0.0],
                    shadow,
                },
            };
        }
        for (slot, view) in u.shadow_views.iter_mut().zip(&plan.views) {
            *slot = view.as_mat4().to_cols_array_2d();
        }
        u
    }
}

impl ObjectU {
    fn new(s: &Scene, o: &scene::Object) -> Self {
        let model = s.model(o);
        let normal = glam::DMat4::from_mat3(glam::DMat3::from_mat4(model).inverse().transpose());
        let m = &o.material;
        ObjectU {
            model: model.as_mat4().to_cols_array_2d(),
            normal_matrix: normal.as_mat4().to_cols_array_2d(),
            ka: v4(m.ka, 0.0),
            kd: v4(m.kd, 0.0),
            ks: v4(m.ks, m.shininess),
            flags: [
                u32::from(m.specular == "blinn"),
                u32::from(o.receive_shadows),
                0,
                0,
            ],
        }
    }
}

/// (point lights, directional lights).
fn light_counts(s: &Scene) -> (u32, u32) {
    let points = s
        .lights
        .iter()
        .filter(|l| matches!(l, Light::Point { .. }))
        .count() as u32;
    (points, s.lights.len() as u32 - points)
}

/// phong.wgsl for a textured sphere: (u, v) passed from the vertex to the fragment, the map
/// and its sampler at bindings 1 and 2, and Kd times the map's linear RGB at
/// `(u, 1 - v)` (t = 0 is the image's top row, as in sheen).
fn textured_source() -> String {
    let plain = include_str!("phong.wgsl");
    let replace = |s: String, old: &str, new: &str| {
        assert!(s.contains(old), "phong.wgsl has no {old:?}");
        s.replace(old, new)
    };
    let s = replace(
        plain.to_string(),
        "    @location(1) normal: vec3<f32>,\n};",
        "    @location(1) normal: vec3<f32>,\n    @location(2) uv: vec2<f32>,\n};\n\n\
         @group(1) @binding(1) var kd_map: texture_2d<f32>;\n\
         @group(1) @binding(2) var kd_sampler: sampler;",
    );
    let s = replace(
        s,
        "fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {",
        "fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {",
    );
    let s = replace(
        s,
        "    return out;\n}",
        "    out.uv = uv;\n    return out;\n}",
    );
    replace(
        s,
        "    return object.kd.rgb;\n}",
        "    return object.kd.rgb * textureSample(kd_map, kd_sampler, vec2<f32>(in.uv.x, 1.0 - in.uv.y)).rgb;\n}",
    )
}

/// The map of a textured scene as an `Rgba8UnormSrgb` mip chain: the image decoded, each
/// level the 2x2 box filter of the one above in linear light (the last row or column of an
/// odd size left out, as sheen does), encoded back to sRGB. The device decodes sRGB when it
/// samples, before it filters.
fn mip_chain(path: &std::path::Path) -> Result<(u32, u32, Vec<Vec<u8>>), String> {
    let img = image::open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_rgba8();
    let (w, h) = img.dimensions();
    let decode = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let encode = |l: f64| {
        let c = if l <= 0.0031308 {
            l * 12.92
        } else {
            1.055 * l.powf(1.0 / 2.4) - 0.055
        };
        (c.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    let mut linear: Vec<[f64; 4]> = img
        .pixels()
        .map(|p| {
            [
                decode(p[0]),
                decode(p[1]),
                decode(p[2]),
                f64::from(p[3]) / 255.0,
            ]
        })
        .collect();
    let (mut lw, mut lh) = (w, h);
    let mut levels = Vec::new();
    loop {
        levels.push(
            linear
                .iter()
                .flat_map(|t| {
                    [
                        encode(t[0]),
                        encode(t[1]),
                        encode(t[2]),
                        (t[3] * 255.0).round() as u8,
                    ]
                })
                .collect(),
        );
        if lw == 1 && lh == 1 {
            return Ok((w, h, levels));
        }
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let at = |x: u32, y: u32| linear[(y * lw + x) as usize];
        let mut next = Vec::with_capacity((nw * nh) as usize);
        for y in 0..nh {
            for x in 0..nw {
                let xs = if lw == 1 {
                    vec![0]
                } else {
                    vec![2 * x, 2 * x + 1]
                };
                let ys = if lh == 1 {
                    vec![0]
                } else {
                    vec![2 * y, 2 * y + 1]
                };
                let mut sum = [0.0; 4];
                for &yy in &ys {
                    for &xx in &xs {
                        let t = at(xx, yy);
                        for c in 0..4 {
                            sum[c] += t[c];
                        }
                    }
                }
                let n = (xs.len() * ys.len()) as f64;
                next.push(sum.map(|v| v / n));
            }
        }
        (linear, lw, lh) = (next, nw, nh);
    }
}

/// One object on the device: its uniform block's bind group (and map, if textured) and its
/// mesh.
pub struct Drawn {
    bind_group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Whether the shadow pass draws it (`cast_shadows`).
    casts: bool,
}

struct Renderer {
    device_name: String,
    device: wgpu::Device,
    queue: wgpu::Queue,
    shader: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    pipeline: wgpu::RenderPipeline,
    /// Whether the sphere carries a map (kd_texture).
    textured: bool,
    /// Building `pipeline`, ms.
    pipeline_ms: f64,
    frame_group: wgpu::BindGroup,
    objects: Vec<Drawn>,
    shadow_maps: shadows::ShadowMaps,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    width: u32,
    height: u32,
    background: wgpu::Color,
    /// The last frame, tightly packed RGBA8, row 0 at the top; reused between frames.
    pixels: Vec<u8>,
    /// Whether the shadow maps are rendered in the first frame only (`--keep-maps`): the
    /// scene does not move, so later frames could read them as they are, as sheen does.
    keep_maps: bool,
    /// Whether a frame has rendered them.
    maps_rendered: bool,
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A textured sphere's map and its sampler, its mip chain made once and uploaded level by
/// level.
fn kd_map(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    s: &Scene,
    material: &scene::Material,
    file: &str,
) -> Result<(wgpu::TextureView, wgpu::Sampler), String> {
    let (w, h, levels) = mip_chain(&s.dir.join(file))?;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("kd map"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (k, texels) in levels.iter().enumerate() {
        let (lw, lh) = ((w >> k).max(1), (h >> k).max(1));
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: k as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            texels,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * lw),
                rows_per_image: Some(lh),
            },
            wgpu::Extent3d {
                width: lw,
                height: lh,
                depth_or_array_layers: 1,
            },
        );
    }
    let filter = |f: &str| match f {
        "nearest" => wgpu::FilterMode::Nearest,
        _ => wgpu::FilterMode::Linear,
    };
    let address = match material.texture_wrap.as_str() {
        "clamp" => wgpu::AddressMode::ClampToEdge,
        _ => wgpu::AddressMode::Repeat,
    };
    let trilinear = material.texture_filter == "trilinear";
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        address_mode_u: address,
        address_mode_v: address,
        address_mode_w: address,
        mag_filter: filter(&material.texture_filter),
        min_filter: filter(&material.texture_filter),
        mipmap_filter: if trilinear {
            wgpu::MipmapFilterMode::Linear
        } else {
            wgpu::MipmapFilterMode::Nearest
        },
        lod_max_clamp: if trilinear { 32.0 } else { 0.0 },
        ..Default::default()
    });
    Ok((texture.create_view(&Default::default()), sampler))
}

impl Renderer {
    fn new(s: &Scene) -> Result<Self, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            flags: wgpu::InstanceFlags::empty(),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter =
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
                .map_err(|e| format!("no Vulkan adapter: {e}"))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: None,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| format!("no device: {e}"))?;

        let lights = ordered_lights(s);
        let plan = shadows::Plan::new(s, &lights, device.limits().max_texture_dimension_2d)?;
        // Only a scene of one sphere may be textured (Scene::load).
        let textured = s.objects[0].material.kd_texture.is_some();
        let mut object_entries = vec![uniform_entry(0)];
        if textured {
            object_entries.push(wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            });
            object_entries.push(wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            });
        }
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object"),
            entries: &object_entries,
        });
        let stride: u64 = if textured { 32 } else { 24 };
        let mut objects = Vec::with_capacity(s.objects.len());
        for o in &s.objects {
            let (vertex_bytes, index_data): (Vec<u8>, Vec<u32>) = if textured {
                let (v, i) = shapes::textured_sphere(o.subdivisions);
                (bytemuck::cast_slice(&v).to_vec(), i)
            } else {
                let (v, i) = shapes::mesh(&o.mesh, o.subdivisions);
                (bytemuck::cast_slice(&v).to_vec(), i)
            };
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vertices"),
                contents: &vertex_bytes,
                usage: wgpu::BufferUsages::VERTEX,
            });
            let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("indices"),
                contents: bytemuck::cast_slice(&index_data),
                usage: wgpu::BufferUsages::INDEX,
            });
            let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("object"),
                contents: bytemuck::bytes_of(&ObjectU::new(s, o)),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let map = match &o.material.kd_texture {
                Some(file) => Some(kd_map(&device, &queue, s, &o.material, file)?),
                None => None,
            };
            let mut entries = vec![wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }];
            if let Some((view, sampler)) = &map {
                entries.push(wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(view),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(sampler),
                });
            }
            objects.push(Drawn {
                bind_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("object"),
                    layout: &object_layout,
                    entries: &entries,
                }),
                vertices,
                indices,
                index_count: index_data.len() as u32,
                casts: o.cast_shadows,
            });
        }

        let shadow_maps =
            shadows::ShadowMaps::new(&device, &plan, s.shadows.filter, &object_layout, stride);
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[
                uniform_entry(0),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let frame_uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("frame"),
            contents: bytemuck::bytes_of(&FrameU::new(s, &plan)),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &frame_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_maps.sampled),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_maps.sampler),
                },
            ],
        });
        let source = if textured {
            textured_source()
        } else {
            include_str!("phong.wgsl").to_string()
        };
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("phong"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&frame_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let (width, height) = (s.output.width, s.output.height);
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let target = |format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = target(
            COLOR,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = target(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let padded_row = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let [r, g, b] = s.output.background;
        let shadowed = !plan.views.is_empty();
        let t = Instant::now();
        let pipeline = build_pipeline(
            &device,
            &pipeline_layout,
            &shader,
            Some((light_counts(s), shadowed)),
            textured,
        );
        let pipeline_ms = ms(t);
        Ok(Renderer {
            device_name: adapter.get_info().name,
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            device,
            queue,
            shader,
            pipeline_layout,
            pipeline,
            textured,
            pipeline_ms,
            frame_group,
            objects,
            shadow_maps,
            readback,
            padded_row,
            width,
            height,
            // Alpha 0 where nothing is drawn, as sheen's clear.
            background: wgpu::Color { r, g, b, a: 0.0 },
            pixels: vec![0; (4 * width * height) as usize],
            keep_maps: false,
            maps_rendered: false,
        })
    }

    fn triangles(&self) -> u32 {
        self.objects.iter().map(|o| o.index_count / 3).sum()
    }

    /// Switches to the generic pipeline (light counts read at run time).
    fn use_generic_pipeline(&mut self) {
        let t = Instant::now();
        self.pipeline = build_pipeline(
            &self.device,
            &self.pipeline_layout,
            &self.shader,
            None,
            self.textured,
        );
        self.pipeline_ms = ms(t);
    }

    /// One frame: record (the shadow maps, unless kept, then the image), submit, wait,
    /// pixels into `self.pixels`.
    fn frame(&mut self) -> Result<(), String> {
        let mut encoder = self.device.create_command_encoder(&Default::default());
        if !(self.keep_maps && self.maps_rendered) {
            self.shadow_maps.record(&mut encoder, &self.objects);
            self.maps_rendered = true;
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(self.background),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.frame_group, &[]);
            for o in &self.objects {
                pass.set_bind_group(1, &o.bind_group, &[]);
                pass.set_vertex_buffer(0, o.vertices.slice(..));
                pass.set_index_buffer(o.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..o.index_count, 0, 0..1);
            }
        }
        encoder.copy_texture_to_buffer(
            self.color.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: None,
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        let submission = self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: None,
            })
            .map_err(|e| format!("wait: {e}"))?;
        rx.recv()
            .map_err(|e| e.to_string())?
            .map_err(|e| format!("map: {e}"))?;
        {
            let mapped = self
                .readback
                .get_mapped_range(..)
                .map_err(|e| format!("map: {e}"))?;
            let row = 4 * self.width as usize;
            for (dst, src) in self
                .pixels
                .chunks_exact_mut(row)
                .zip(mapped.chunks(self.padded_row as usize))
            {
                dst.copy_from_slice(&src[..row]);
            }
        }
        self.readback.unmap();
        Ok(())
    }

    /// Encodes the last frame as PNG and writes it as sheen does: a temporary file in the
    /// same folder, `fsync`, rename.
    fn write_png(&self, path: &std::path::Path) -> Result<(), String> {
        let img = image::RgbaImage::from_raw(self.width, self.height, self.pixels.clone())
            .ok_or("image size")?;
        let mut bytes = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| e.to_string())?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => ".".into(),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        let io = (|| -> std::io::Result<()> {
            use std::io::Write;
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        io.map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("{}: {e}", path.display())
        })
    }
}

/// The Phong pipeline: with `lights = Some(((points, directionals), shadows))` the counts
/// and whether a light has shadows are override constants (specialized), with `None` they
/// are read from the uniform block (generic).
fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    lights: Option<((u32, u32), bool)>,
    textured: bool,
) -> wgpu::RenderPipeline {
    let ((points, directionals), shadows) = lights.unwrap_or_default();
    let plain = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let with_uv = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
    let constants = [
        ("SPECIALIZED", f64::from(u8::from(lights.is_some()))),
        ("POINT_LIGHTS", f64::from(points)),
        ("DIRECTIONAL_LIGHTS", f64::from(directionals)),
        ("SHADOWS", f64::from(u8::from(shadows))),
    ];
    let options = wgpu::PipelineCompilationOptions {
        constants: &constants,
        ..Default::default()
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("phong"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: options.clone(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: if textured { 32 } else { 24 },
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: if textured { &with_uv } else { &plain },
            })],
        },
        // No culling: sheen draws back faces.
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
            ..Default::default()
        },
        // Reverse-Z as sheen: cleared to 0, nearer is greater.
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some("fs_main"),
            compilation_options: options.clone(),
            targets: &[Some(COLOR.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Peak resident set size of this process (VmHWM), in KiB.
fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

const USAGE: &str = "usage: wgpu-sheen SCENE -o OUT.png | \
     wgpu-sheen bench SCENE [--frames N] [--report FILE] [--keep-maps]";

fn render(start: Instant, scene_path: &str, out: &str) -> Result<(), String> {
    let s = Scene::load(scene_path)?;
    let mut r = Renderer::new(&s)?;
    r.frame()?;
    r.write_png(std::path::Path::new(out))?;
    let total = ms(start);
    println!(
        "wgpu-sheen: {out}: {}x{}, {} triangles, {} shadow maps of {}² on {}: {total:.1} ms from start to PNG on disk, peak RSS {} KiB",
        r.width,
        r.height,
        r.triangles(),
        r.shadow_maps.count(),
        r.shadow_maps.resolution,
        r.device_name,
        peak_rss_kib()
    );
    Ok(())
}

/// Wall times of `frames` frames after the warm-up ones, ms.
fn measure(r: &mut Renderer, frames: usize) -> Result<Vec<f64>, String> {
    for _ in 0..WARMUP {
        r.frame()?;
    }
    let mut times = Vec::with_capacity(frames);
    for _ in 0..frames {
        let t = Instant::now();
        r.frame()?;
        times.push(ms(t));
    }
    Ok(times)
}

fn bench(
    start: Instant,
    scene_path: &str,
    frames: usize,
    report: Option<&str>,
    keep_maps: bool,
) -> Result<(), String> {
    let s = Scene::load(scene_path)?;
    let t = Instant::now();
    let mut r = Renderer::new(&s)?;
    r.keep_maps = keep_maps;
    let setup_ms = ms(t);
    r.frame()?;
    let first_image_ms = ms(start);
    // The same first frame written as sheen's first_image_ms is: PNG on disk.
    let tmp = std::env::temp_dir().join(format!("wgpu-sheen-bench-{}.png", std::process::id()));
    r.write_png(&tmp)?;
    let first_png_ms = ms(start);
    let _ = std::fs::remove_file(&tmp);
    let specialized_pipeline_ms = r.pipeline_ms;
    let specialized = measure(&mut r, frames)?;
    r.use_generic_pipeline();
    let generic = measure(&mut r, frames)?;
    let json = serde_json::json!({
        "device": r.device_name,
        "backend": "wgpu-vulkan",
        "width": r.width,
        "height": r.height,
        "triangles": r.triangles(),
        "shadow_maps": r.shadow_maps.count(),
        "shadow_resolution": r.shadow_maps.resolution,
        "maps_every_frame": !keep_maps,
        "frames": frames,
        "warmup": WARMUP,
        "setup_ms": setup_ms,
        "first_image_ms": first_image_ms,
        "first_png_ms": first_png_ms,
        "pipeline_ms": specialized_pipeline_ms,
        "frame_ms_median": median(specialized.clone()),
        "frame_ms_min": specialized.iter().copied().fold(f64::INFINITY, f64::min),
        "frame_ms_max": specialized.iter().copied().fold(0.0, f64::max),
        "generic": {
            "pipeline_ms": r.pipeline_ms,
            "frame_ms_median": median(generic.clone()),
            "frame_ms_min": generic.iter().copied().fold(f64::INFINITY, f64::min),
            "frame_ms_max": generic.iter().copied().fold(0.0, f64::max),
        },
        "peak_rss_kib": peak_rss_kib(),
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    println!("{text}");
    if let Some(path) = report {
        std::fs::write(path, text + "\n").map_err(|e| format!("{path}: {e}"))?;
    }
    Ok(())
}

fn run(start: Instant) -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter().position(|a| a == flag).map(|i| {
            args.get(i + 1)
                .cloned()
                .ok_or(format!("{flag} needs a value"))
        })
    };
    if args.first().map(String::as_str) == Some("bench") {
        let scene = args.get(1).filter(|a| !a.starts_with('-')).ok_or(USAGE)?;
        let frames = match value("--frames") {
            Some(v) => v?
                .parse()
                .map_err(|_| "--frames: not a number".to_string())?,
            None => 30,
        };
        let frames = usize::max(frames, 1);
        let report = value("--report").transpose()?;
        let keep_maps = args.iter().any(|a| a == "--keep-maps");
        bench(start, scene, frames, report.as_deref(), keep_maps)
    } else {
        let scene = args.first().filter(|a| !a.starts_with('-')).ok_or(USAGE)?;
        let out = value("-o").ok_or(USAGE)??;
        render(start, scene, &out)
    }
}

fn main() {
    let start = Instant::now();
    if let Err(e) = run(start) {
        eprintln!("wgpu-sheen: {e}");
        std::process::exit(1);
    }
}
