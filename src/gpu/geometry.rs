//! Vertex and index data for a whole scene, uploaded once: through a staging buffer to a
//! GPU, written in place on a CPU device.

use super::buffer::Buffer;
use super::commands::OneShots;
use super::context::Device;
use super::layout::{FlatVertex, SmoothVertex};
use crate::scene::{Interpolation, Shading};
use crate::shading::{Prepared, PreparedObject};
use crate::Result;
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// One indexed draw: one part (the triangles under one material) of one object.
pub(crate) struct Draw {
    pub object: u32,
    /// The part of the object, an index into `PreparedObject::parts`.
    pub part: u32,
    pub shading: Shading,
    pub interpolation: Interpolation,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
}

/// Vertex and index data for the whole scene, in one buffer pair per vertex layout.
pub(crate) struct Geometry {
    pub smooth: Vec<SmoothVertex>,
    pub smooth_indices: Vec<u32>,
    pub flat: Vec<FlatVertex>,
    pub flat_indices: Vec<u32>,
    pub draws: Vec<Draw>,
}

/// Device-local vertex and index buffers (absent where a layout has no data) and the draws
/// that read them; the CPU-side vertex data is not kept once it is on the device.
pub(crate) struct Uploaded {
    pub draws: Vec<Draw>,
    pub smooth_vertices: Option<Buffer>,
    pub smooth_indices: Option<Buffer>,
    pub flat_vertices: Option<Buffer>,
    pub flat_indices: Option<Buffer>,
}

impl Uploaded {
    /// The buffers, for `--explain`.
    pub fn describe(&self) -> Vec<super::features::ResourceInfo> {
        [
            ("smooth vertices (position, normal)", &self.smooth_vertices),
            ("smooth indices", &self.smooth_indices),
            (
                "flat vertices (position, centroid, normal)",
                &self.flat_vertices,
            ),
            ("flat indices", &self.flat_indices),
        ]
        .into_iter()
        .filter_map(|(name, b)| {
            b.as_ref().map(|b| super::features::ResourceInfo {
                kind: "buffer",
                name: name.to_string(),
                size: format!("{} bytes", b.len()),
            })
        })
        .collect()
    }
}

/// The bytes, usage and name of one buffer to upload.
type Part<'a> = (&'a [u8], vk::BufferUsageFlags, &'static str);

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Geometry {
    pub fn build(p: &Prepared) -> Self {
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
                    g.push_parts(i, o, Interpolation::Perspective, first, base);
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
                    g.push_parts(i, o, o.interpolation, first, base);
                }
            }
        }
        g
    }

    /// One draw per part of object `i`, whose indices start at `first` (three per
    /// triangle, in the mesh's triangle order, in both layouts).
    fn push_parts(
        &mut self,
        i: usize,
        o: &PreparedObject,
        interpolation: Interpolation,
        first: u32,
        base: i32,
    ) {
        for (k, part) in o.parts.iter().enumerate() {
            if part.triangles.is_empty() {
                continue;
            }
            self.draws.push(Draw {
                object: i as u32,
                part: k as u32,
                shading: o.shading,
                interpolation,
                first_index: first + 3 * part.triangles.start,
                index_count: 3 * (part.triangles.end - part.triangles.start),
                vertex_offset: base,
            });
        }
    }

    /// Copies everything through one staging buffer into device-local buffers, or on the
    /// host memory path (a CPU device's default) straight into host-visible ones: there the
    /// staging buffer is a second copy of the same memory and the copy command a memcpy
    /// (about half of a 500k-triangle upload). Consumes the CPU-side data.
    pub fn upload(self, device: &Arc<Device>, one_shots: &OneShots) -> Result<Uploaded> {
        let parts: [Part<'_>; 4] = [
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
        let out = if total == 0 {
            vec![]
        } else if device.host_memory {
            parts
                .into_iter()
                .map(|(bytes, usage, name)| {
                    (!bytes.is_empty())
                        .then(|| Buffer::with_data(device, name, usage, bytes))
                        .transpose()
                })
                .collect::<Result<Vec<_>>>()?
        } else {
            staged(device, one_shots, parts, total)?
        };
        let mut it = out.into_iter();
        let mut next = || it.next().flatten();
        Ok(Uploaded {
            draws: self.draws,
            smooth_vertices: next(),
            smooth_indices: next(),
            flat_vertices: next(),
            flat_indices: next(),
        })
    }
}

/// The GPU path: one staging buffer, one copy per part into device-local memory, waited
/// for. `None` for an empty part.
fn staged(
    device: &Arc<Device>,
    one_shots: &OneShots,
    parts: [Part<'_>; 4],
    total: usize,
) -> Result<Vec<Option<Buffer>>> {
    let mut staging = Buffer::new(
        device,
        "staging",
        total as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    // Every destination exists before anything is recorded, so an error while creating
    // one leaves no recording behind.
    let mut out: Vec<Option<Buffer>> = Vec::new();
    let mut copies = Vec::new();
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
        copies.push((
            dst.raw(),
            vk::BufferCopy {
                src_offset: offset as u64,
                dst_offset: 0,
                size: bytes.len() as u64,
            },
        ));
        offset += bytes.len();
        out.push(Some(dst));
    }
    one_shots.run(|cb| {
        for (dst, region) in &copies {
            // SAFETY: both buffers are live (owned by `staging` and `out`) and the region
            // lies inside each.
            unsafe {
                device
                    .raw
                    .cmd_copy_buffer(cb, staging.raw(), *dst, &[*region])
            };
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
        Ok(())
    })?;
    Ok(out)
}
