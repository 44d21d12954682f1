//! Shadow maps as wgpu's own `shadow` example makes them (gfx-rs/wgpu,
//! `examples/features/src/shadow/`): a `Depth32Float` array texture with one layer per view,
//! rendered from the light every frame by a depth-only pipeline (no fragment stage, back
//! faces culled, `LessEqual`, cleared to 1, the example's depth bias of 2 units and a slope
//! factor of 2), and read in the fragment shader through a comparison sampler
//! (`compare: LessEqual`, clamped to the edge) with `textureSampleCompareLevel`.
//!
//! Where the example fixes each light's frustum by hand, this one fits it to the scene:
//! - a **directional** light gets one orthographic view along its direction whose window and
//!   depth range hold every object's box;
//! - a **point** light gets six perspective views, one per axis direction, each a little
//!   wider than 90° so the filter's taps at a face's edge stay on the map; its far plane
//!   holds every object's box and its near plane is just short of the nearest one.
//!
//! Every map has the same size: `[shadows] resolution`, or for `"auto"` sheen's rule
//! (twice the image's larger side rounded up to a power of two for a directional map, the
//! side for a point light's faces, within 256 ..= 4096), the largest its lights ask for.
//! The views are fitted once, when the scene is prepared: the scene does not move.

use crate::scene::{Filter, Light, Resolution, Scene};
use crate::shapes;
use crate::Drawn;
use glam::{DMat4, DVec3};
use wgpu::util::DeviceExt;

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The most views: four lights with shadows, all of them point lights.
pub const MAX_VIEWS: usize = 6 * crate::MAX_SHADOWED_LIGHTS;

/// The six views of a point light, in the order the fragment shader picks them: (forward,
/// up) for +x, -x, +y, -y, +z, -z.
const FACES: [(DVec3, DVec3); 6] = [
    (DVec3::X, DVec3::Y),
    (DVec3::NEG_X, DVec3::Y),
    (DVec3::Y, DVec3::Z),
    (DVec3::NEG_Y, DVec3::Z),
    (DVec3::Z, DVec3::Y),
    (DVec3::NEG_Z, DVec3::Y),
];

/// What the scene's lights need: the maps' size and each view's matrix.
pub struct Plan {
    pub resolution: u32,
    /// Camera-relative world to each map's clip space (depth 0 at the near plane).
    pub views: Vec<DMat4>,
    /// For each light in summation order, its first view, or -1 without shadows.
    pub first_view: Vec<i32>,
}

impl Plan {
    /// The views of `lights` (in summation order); `max_side` is the device's largest 2D
    /// texture.
    pub fn new(s: &Scene, lights: &[&Light], max_side: u32) -> Result<Plan, String> {
        let side = s.output.width.max(s.output.height).next_power_of_two();
        let resolution = match s.shadows.resolution {
            Resolution::Texels(n) => n,
            Resolution::Auto => lights
                .iter()
                .filter(|l| l.shadowed())
                .map(|l| match l {
                    Light::Directional { .. } => (2 * side).clamp(256, 4096),
                    Light::Point { .. } => side.clamp(256, 4096),
                })
                .max()
                .unwrap_or(1),
        };
        if resolution > max_side {
            return Err(format!(
                "shadows.resolution {resolution} is past this device's maxTextureDimension2D, {max_side}"
            ));
        }
        let corners = scene_corners(s);
        let mut plan = Plan {
            resolution,
            views: Vec::new(),
            first_view: Vec::new(),
        };
        for light in lights {
            if !light.shadowed() {
                plan.first_view.push(-1);
                continue;
            }
            plan.first_view.push(plan.views.len() as i32);
            match **light {
                Light::Directional { direction, .. } => plan.views.push(directional_view(
                    DVec3::from(direction),
                    &corners,
                    resolution,
                )),
                Light::Point { position, .. } => plan.views.extend(point_views(
                    DVec3::from(position) - s.eye(),
                    &corners,
                    resolution,
                )),
            }
        }
        Ok(plan)
    }
}

/// The corners of every object's box, camera-relative.
fn scene_corners(s: &Scene) -> Vec<DVec3> {
    let mut corners = Vec::with_capacity(8 * s.objects.len());
    for o in &s.objects {
        let model = s.model(o);
        let [lo, hi] = shapes::bounds(&o.mesh);
        for k in 0..8 {
            let pick = |bit: usize, a: f64, b: f64| if k & bit == 0 { a } else { b };
            let c = DVec3::new(
                pick(1, lo.x, hi.x),
                pick(2, lo.y, hi.y),
                pick(4, lo.z, hi.z),
            );
            corners.push(model.transform_point3(c));
        }
    }
    corners
}

fn extent(points: impl Iterator<Item = DVec3>) -> (DVec3, DVec3) {
    points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    })
}

/// Along `direction`, orthographic, the window and depth range holding `corners`, widened by
/// two texels on each side.
fn directional_view(direction: DVec3, corners: &[DVec3], resolution: u32) -> DMat4 {
    let forward = direction.normalize();
    let up = if forward.y.abs() > 0.99 {
        DVec3::Z
    } else {
        DVec3::Y
    };
    let view = DMat4::look_to_rh(DVec3::ZERO, forward, up);
    let (lo, hi) = extent(corners.iter().map(|&c| view.transform_point3(c)));
    let margin = 2.0 * (hi.x - lo.x).max(hi.y - lo.y) / f64::from(resolution);
    let depth_margin = 1e-3 * (hi.z - lo.z).max(1e-6);
    // The view looks along -z: the nearest corner has the largest z.
    DMat4::orthographic_rh(
        lo.x - margin,
        hi.x + margin,
        lo.y - margin,
        hi.y + margin,
        -hi.z - depth_margin,
        -lo.z + depth_margin,
    ) * view
}

/// From `position`, the six faces, each `2 atan(1 + 4 / resolution)` wide (two texels past
/// 90° on each side), from just short of the nearest box to past the farthest corner.
fn point_views(position: DVec3, corners: &[DVec3], resolution: u32) -> [DMat4; 6] {
    let far = corners
        .iter()
        .map(|c| c.distance(position))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.01;
    let (lo, hi) = extent(corners.iter().copied());
    let near = (0.9 * position.clamp(lo, hi).distance(position)).max(1e-4 * far);
    let fov = 2.0 * (1.0 + 4.0 / f64::from(resolution)).atan();
    let projection = DMat4::perspective_rh(fov, 1.0, near, far);
    FACES.map(|(forward, up)| projection * DMat4::look_to_rh(position, forward, up))
}

/// The maps on the device and the pass that renders them.
pub struct ShadowMaps {
    pipeline: wgpu::RenderPipeline,
    /// Per view: the bind group of its matrix and the layer it renders into.
    views: Vec<(wgpu::BindGroup, wgpu::TextureView)>,
    /// All the layers, as the fragment shader samples them.
    pub sampled: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    pub resolution: u32,
}

impl ShadowMaps {
    /// The maps of `plan`; `object_layout` and `stride` are the main pass's, whose object
    /// bind groups and vertex buffers the shadow pass reuses. Without views this is one
    /// 1x1 layer that is never rendered, so the fragment shader's bindings stay the same.
    pub fn new(
        device: &wgpu::Device,
        plan: &Plan,
        filter: Filter,
        object_layout: &wgpu::BindGroupLayout,
        stride: u64,
    ) -> ShadowMaps {
        let side = if plan.views.is_empty() {
            1
        } else {
            plan.resolution
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: side,
                height: side,
                depth_or_array_layers: plan.views.len().max(1) as u32,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let sampled = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow maps"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let mode = match filter {
            Filter::Hard => wgpu::FilterMode::Nearest,
            Filter::Pcf => wgpu::FilterMode::Linear,
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: mode,
            min_filter: mode,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let views = plan
            .views
            .iter()
            .enumerate()
            .map(|(layer, m)| {
                let matrix = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("shadow view"),
                    contents: bytemuck::bytes_of(&m.as_mat4().to_cols_array_2d()),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow view"),
                    layout: &view_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: matrix.as_entire_binding(),
                    }],
                });
                let target = texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow map"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer as u32,
                    array_layer_count: Some(1),
                    ..Default::default()
                });
                (group, target)
            })
            .collect();
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shadow.wgsl").into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&view_layout), Some(object_layout)],
            immediate_size: 0,
        });
        let position = wgpu::vertex_attr_array![0 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: stride,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &position,
                })],
            },
            primitive: wgpu::PrimitiveState {
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 2.0,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        ShadowMaps {
            pipeline,
            views,
            sampled,
            sampler,
            resolution: side,
        }
    }

    /// How many maps a frame renders.
    pub fn count(&self) -> usize {
        self.views.len()
    }

    /// One depth-only pass per view, drawing the objects that cast shadows.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, objects: &[Drawn]) {
        for (group, target) in &self.views {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: target,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            for o in objects.iter().filter(|o| o.casts) {
                pass.set_bind_group(1, &o.bind_group, &[]);
                pass.set_vertex_buffer(0, o.vertices.slice(..));
                pass.set_index_buffer(o.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..o.index_count, 0, 0..1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Corners of a box spread off the origin, as a scene's are.
    fn corners() -> Vec<DVec3> {
        let mut c = Vec::new();
        for k in 0..8 {
            let pick = |bit: usize, a: f64, b: f64| if k & bit == 0 { a } else { b };
            c.push(DVec3::new(
                pick(1, -4.0, 4.0),
                pick(2, -3.2, -1.5),
                pick(4, -11.5, -3.5),
            ));
        }
        c
    }

    fn clip(m: DMat4, p: DVec3) -> DVec3 {
        let h = m * p.extend(1.0);
        h.truncate() / h.w
    }

    #[test]
    fn a_directional_view_holds_the_scene_with_its_margin() {
        let m = directional_view(DVec3::new(0.6, -1.0, -0.4), &corners(), 512);
        let (lo, hi) = extent(corners().iter().map(|&c| clip(m, c)));
        // Two texels of the 512 across the window's larger side stay free on each side.
        let margin = 2.0 * 2.0 / (512.0 + 4.0);
        assert!(
            lo.x >= -1.0 && hi.x <= 1.0 && lo.y >= -1.0 && hi.y <= 1.0,
            "{lo} {hi}"
        );
        assert!((lo.x + 1.0).min(1.0 - hi.x).min(lo.y + 1.0).min(1.0 - hi.y) >= margin - 1e-9);
        assert!(
            (lo.x + 1.0).min(lo.y + 1.0) < margin + 1e-6,
            "the window is not fitted"
        );
        assert!(
            lo.z > 0.0 && hi.z < 1.0 && hi.z - lo.z > 0.99,
            "depth {lo} {hi}"
        );
        // Depth grows along the light's direction.
        let p = DVec3::new(0.0, -2.0, -7.0);
        let d = DVec3::new(0.6, -1.0, -0.4).normalize();
        assert!(clip(m, p + 0.1 * d).z > clip(m, p).z);
    }

    /// The face the fragment shader picks for direction `d` from the light.
    fn face_of(d: DVec3) -> usize {
        let a = d.abs();
        if a.x >= a.y && a.x >= a.z {
            usize::from(d.x <= 0.0)
        } else if a.y >= a.z {
            2 + usize::from(d.y <= 0.0)
        } else {
            4 + usize::from(d.z <= 0.0)
        }
    }

    #[test]
    fn a_point_face_holds_every_direction_whose_largest_coordinate_is_its_axis() {
        let light = DVec3::new(-3.0, 0.8, -5.5);
        let views = point_views(light, &corners(), 256);
        let inside = 1.0 / (1.0 + 4.0 / 256.0) + 1e-9;
        let mut seen = [false; 6];
        let mut state = 1u64;
        let mut r = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let d = DVec3::new(r(), r(), r());
            let face = face_of(d);
            seen[face] = true;
            // Its largest coordinate 3, past the near plane (2.07) and short of the far one.
            let q = clip(views[face], light + d / d.abs().max_element() * 3.0);
            assert!(
                q.x.abs() <= inside && q.y.abs() <= inside,
                "{d}: face {face} gives {q}"
            );
            assert!(q.z > 0.0 && q.z < 1.0, "{d}: depth {}", q.z);
        }
        assert!(seen.iter().all(|&s| s));
        // Every corner lies within the face that holds it, between its near and far planes.
        for c in corners() {
            let q = clip(views[face_of(c - light)], c);
            assert!(q.x.abs() <= inside && q.y.abs() <= inside, "{c}: {q}");
            assert!(q.z > 0.0 && q.z < 1.0, "{c}: depth {}", q.z);
        }
    }
}
