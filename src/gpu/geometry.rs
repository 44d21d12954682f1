//! Vertex and index data for a whole scene, uploaded once: through a staging buffer to a
//! GPU, written in place on a CPU device.

use super::buffer::Buffer;
use super::commands::OneShots;
use super::context::Device;
use super::layout::{FlatVertex, SmoothVertex};
use crate::scene::{Interpolation, Point, RenderMesh, Shading};
use crate::shading::{DrawnMesh, Prepared, PreparedObject};
use crate::Result;
use ash::vk;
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
    /// Whether the part's material samples a map: drawn by a textured pipeline, with the
    /// layout's texture coordinates bound beside its vertices.
    pub textured: bool,
}

/// Vertex and index data for the whole scene, in one buffer pair per vertex layout: the
/// draws and how many vertices and indices each layout has, counted from the prepared
/// meshes, which [`Geometry::upload`] converts straight into the buffers' mapped memory.
/// Building them in vectors first was a third copy of the mesh (12 MiB at 500k triangles)
/// resident beneath the first frame.
pub(crate) struct Geometry<'p> {
    prepared: &'p Prepared,
    smooth: usize,
    smooth_indices: usize,
    flat: usize,
    flat_indices: usize,
    /// Whether any draw of each layout is textured: only then has it a buffer of texture
    /// coordinates (one per vertex of the layout, zero for untextured objects').
    smooth_uvs: bool,
    flat_uvs: bool,
    /// Whether a textured Phong draw reads tangents, and whether any has a normal map: only
    /// then one per vertex (zero for objects without one); else one zero tangent, which a
    /// pipeline without normal maps reads at stride 0 for every vertex.
    smooth_tangents: bool,
    normal_maps: bool,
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
    pub smooth_uvs: Option<Buffer>,
    pub flat_uvs: Option<Buffer>,
    pub smooth_tangents: Option<Buffer>,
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
            ("smooth texture coordinates", &self.smooth_uvs),
            ("flat texture coordinates", &self.flat_uvs),
            ("smooth tangents", &self.smooth_tangents),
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

/// The byte size, usage and name of one buffer to upload.
type Part = (usize, vk::BufferUsageFlags, &'static str);

/// The six buffers' data, in mapped memory, for [`Geometry::fill`].
struct Out<'a> {
    smooth: &'a mut [SmoothVertex],
    smooth_indices: &'a mut [u32],
    flat: &'a mut [FlatVertex],
    flat_indices: &'a mut [u32],
    smooth_uvs: &'a mut [[f32; 2]],
    flat_uvs: &'a mut [[f32; 2]],
    smooth_tangents: &'a mut [[f32; 4]],
}

/// The buffers of a scene's geometry, in [`Out`]'s order.
const PARTS: usize = 7;

impl<'a> Out<'a> {
    /// Splits the parts' bytes, laid out one after another from `bytes[0]`.
    fn split(bytes: &'a mut [u8], parts: &[Part; PARTS]) -> Self {
        let (smooth, rest) = bytes.split_at_mut(parts[0].0);
        let (smooth_indices, rest) = rest.split_at_mut(parts[1].0);
        let (flat, rest) = rest.split_at_mut(parts[2].0);
        let (flat_indices, rest) = rest.split_at_mut(parts[3].0);
        let (smooth_uvs, rest) = rest.split_at_mut(parts[4].0);
        let (flat_uvs, rest) = rest.split_at_mut(parts[5].0);
        let smooth_tangents = &mut rest[..parts[6].0];
        Out {
            smooth: cast(smooth),
            smooth_indices: cast(smooth_indices),
            flat: cast(flat),
            flat_indices: cast(flat_indices),
            smooth_uvs: cast(smooth_uvs),
            flat_uvs: cast(flat_uvs),
            smooth_tangents: cast(smooth_tangents),
        }
    }
}

/// Mapped bytes as `T`s: mappings are aligned to at least `minMemoryMapAlignment` (64)
/// and buffer offsets to their requirements, and each part is a whole number of 4-byte
/// values, so every part starts 4-byte aligned (an empty part may not: it has no memory).
fn cast<T: bytemuck::Pod>(bytes: &mut [u8]) -> &mut [T] {
    if bytes.is_empty() {
        return &mut [];
    }
    bytemuck::try_cast_slice_mut(bytes)
        .expect("invariant: mapped parts are 4-byte aligned and whole vertices or indices")
}

/// The first `n` mapped bytes of a host-visible buffer; none for an empty part.
fn mapped(b: &mut Option<Buffer>, n: usize) -> &mut [u8] {
    match b {
        Some(b) => &mut b.mapped_mut()[..n],
        None => &mut [],
    }
}

/// The triangles of a polygon whose `len` corners are the vertices from `first` on, fanned
/// from its first corner, in the order the mesh's triangles have them.
pub(crate) fn fan(first: u32, len: u32) -> impl Iterator<Item = [u32; 3]> {
    (1..len.saturating_sub(1)).map(move |k| [first, first + k, first + k + 1])
}

/// How many vertices each layout takes for `m`, and its triangles.
fn counts<P: Point>(m: &RenderMesh<P>) -> (usize, usize, usize) {
    (
        m.positions.len(),
        m.polygon_vertices.len(),
        m.triangles.len(),
    )
}

/// The texture coordinates of vertex `v` as the GPU reads them; (0, 0) for a mesh without.
fn uv_of<P: Point>(m: &RenderMesh<P>, v: u32) -> [f32; 2] {
    m.uvs
        .get(v as usize)
        .map_or([0.0; 2], |t| t.as_vec2().to_array())
}

/// Writes `m`'s vertices and indices for `shading` into `out` at `at` (smooth vertices and
/// indices, flat vertices and indices), with their texture coordinates where the layout has
/// them, and moves `at` past them.
fn fill_object<P: Point>(
    m: &RenderMesh<P>,
    shading: Shading,
    out: &mut Out<'_>,
    at: &mut [usize; 4],
) {
    if m.triangles.is_empty() {
        return;
    }
    let [sv, si, fv, fi] = at;
    if !out.flat_uvs.is_empty() && shading == Shading::Flat {
        let corners = m.polygons.iter().flat_map(|poly| {
            m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize].iter()
        });
        for (&v, dst) in corners.zip(&mut out.flat_uvs[*fv..]) {
            *dst = uv_of(m, v);
        }
    }
    if !out.smooth_uvs.is_empty() && shading != Shading::Flat {
        for (v, dst) in (0..m.positions.len() as u32).zip(&mut out.smooth_uvs[*sv..]) {
            *dst = uv_of(m, v);
        }
    }
    // One tangent a vertex where a normal map needs them, else the single zero tangent that
    // every vertex reads at stride 0 (mapped memory is not zeroed when it is made).
    if out.smooth_tangents.len() == 1 {
        out.smooth_tangents[0] = [0.0; 4];
    } else if !out.smooth_tangents.is_empty() && shading != Shading::Flat {
        let n = m.positions.len();
        for (v, dst) in (0..n).zip(&mut out.smooth_tangents[*sv..]) {
            *dst = m
                .tangents
                .get(v)
                .map_or([0.0; 4], |t| t.as_vec4().to_array());
        }
    }
    match shading {
        Shading::Flat => {
            // Each polygon gets its own corners, all carrying its centroid and normal.
            let mut local = 0u32;
            for poly in &m.polygons {
                let corners =
                    &m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize];
                let centroid = m.centroid(poly).as_vec3().to_array();
                let normal = poly.normal.to_f32();
                for (&v, dst) in corners.iter().zip(&mut out.flat[*fv..]) {
                    *dst = FlatVertex {
                        position: m.positions[v as usize].to_f32(),
                        centroid,
                        normal,
                    };
                }
                *fv += corners.len();
                for t in fan(local, poly.len) {
                    out.flat_indices[*fi..*fi + 3].copy_from_slice(&t);
                    *fi += 3;
                }
                local += poly.len;
            }
        }
        Shading::Gouraud | Shading::Phong => {
            let vertices = m.positions.iter().zip(&m.normals);
            for ((pp, n), dst) in vertices.zip(&mut out.smooth[*sv..]) {
                *dst = SmoothVertex {
                    position: pp.to_f32(),
                    normal: n.to_f32(),
                };
            }
            *sv += m.positions.len();
            let indices = out.smooth_indices[*si..].chunks_exact_mut(3);
            for (t, dst) in m.triangles.iter().zip(indices) {
                dst.copy_from_slice(t);
            }
            *si += 3 * m.triangles.len();
        }
    }
}

impl<'p> Geometry<'p> {
    pub fn build(p: &'p Prepared) -> Self {
        let mut g = Geometry {
            prepared: p,
            smooth: 0,
            smooth_indices: 0,
            flat: 0,
            flat_indices: 0,
            smooth_uvs: false,
            flat_uvs: false,
            smooth_tangents: false,
            normal_maps: false,
            draws: Vec::new(),
        };
        for (i, o) in p.objects.iter().enumerate() {
            let (positions, corners, triangles) = match o.drawn_mesh() {
                DrawnMesh::F64(m) => counts(m),
                DrawnMesh::F32(m) => counts(m),
            };
            if triangles == 0 {
                continue;
            }
            let textured = o.parts.iter().any(|part| part.texture.is_some());
            // Three indices per triangle in both layouts: each polygon fans into as many
            // triangles as the mesh has for it.
            match o.shading {
                Shading::Flat => {
                    let (base, first) = (g.flat as i32, g.flat_indices as u32);
                    g.flat += corners;
                    g.flat_indices += 3 * triangles;
                    g.flat_uvs |= textured;
                    g.push_parts(i, o, Interpolation::Perspective, first, base);
                }
                Shading::Gouraud | Shading::Phong => {
                    let (base, first) = (g.smooth as i32, g.smooth_indices as u32);
                    g.smooth += positions;
                    g.smooth_indices += 3 * triangles;
                    g.smooth_uvs |= textured;
                    g.smooth_tangents |= textured && o.shading == Shading::Phong;
                    g.normal_maps |= o.shading == Shading::Phong
                        && o.parts.iter().any(|part| {
                            part.texture
                                .as_ref()
                                .is_some_and(|t| t.map(crate::scene::MapKind::Normal).is_some())
                        });
                    g.push_parts(i, o, o.interpolation, first, base);
                }
            }
        }
        g
    }

    /// Writes every object's vertices and indices into `out`, in the order and at the
    /// offsets [`Geometry::build`] counted.
    fn fill(&self, mut out: Out<'_>) {
        let mut at = [0usize; 4];
        for o in &self.prepared.objects {
            match o.drawn_mesh() {
                DrawnMesh::F64(m) => fill_object(m, o.shading, &mut out, &mut at),
                DrawnMesh::F32(m) => fill_object(m, o.shading, &mut out, &mut at),
            }
        }
        debug_assert_eq!(
            at,
            [
                self.smooth,
                self.smooth_indices,
                self.flat,
                self.flat_indices
            ]
        );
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
                textured: part.texture.is_some(),
            });
        }
    }

    /// Writes everything through one staging buffer into device-local buffers, or on the
    /// host memory path (a CPU device's default) straight into host-visible ones: there the
    /// staging buffer is a second copy of the same memory and the copy command a memcpy
    /// (about half of a 500k-triangle upload).
    pub fn upload(self, device: &Arc<Device>, one_shots: &OneShots) -> Result<Uploaded> {
        let size = |n: usize, t: usize| n * t;
        let uvs = |n: usize, any: bool| if any { n * 8 } else { 0 };
        let parts: [Part; PARTS] = [
            (
                size(self.smooth, std::mem::size_of::<SmoothVertex>()),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "smooth vertices",
            ),
            (
                size(self.smooth_indices, 4),
                vk::BufferUsageFlags::INDEX_BUFFER,
                "smooth indices",
            ),
            (
                size(self.flat, std::mem::size_of::<FlatVertex>()),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "flat vertices",
            ),
            (
                size(self.flat_indices, 4),
                vk::BufferUsageFlags::INDEX_BUFFER,
                "flat indices",
            ),
            (
                uvs(self.smooth, self.smooth_uvs),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "smooth texture coordinates",
            ),
            (
                uvs(self.flat, self.flat_uvs),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "flat texture coordinates",
            ),
            (
                match (self.smooth_tangents, self.normal_maps) {
                    (true, true) => self.smooth * 16,
                    (true, false) => 16,
                    (false, _) => 0,
                },
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "smooth tangents",
            ),
        ];
        let total: usize = parts.iter().map(|p| p.0).sum();
        let out = if total == 0 {
            vec![]
        } else if device.host_memory {
            let make = |(bytes, usage, name): Part| {
                (bytes != 0)
                    .then(|| {
                        Buffer::new(device, name, bytes as u64, usage, MemoryLocation::CpuToGpu)
                    })
                    .transpose()
            };
            let mut buffers = [
                make(parts[0])?,
                make(parts[1])?,
                make(parts[2])?,
                make(parts[3])?,
                make(parts[4])?,
                make(parts[5])?,
                make(parts[6])?,
            ];
            let [a, b, c, d, e, f, g] = &mut buffers;
            self.fill(Out {
                smooth: cast(mapped(a, parts[0].0)),
                smooth_indices: cast(mapped(b, parts[1].0)),
                flat: cast(mapped(c, parts[2].0)),
                flat_indices: cast(mapped(d, parts[3].0)),
                smooth_uvs: cast(mapped(e, parts[4].0)),
                flat_uvs: cast(mapped(f, parts[5].0)),
                smooth_tangents: cast(mapped(g, parts[6].0)),
            });
            Vec::from(buffers)
        } else {
            staged(device, one_shots, &parts, total, |bytes| {
                self.fill(Out::split(bytes, &parts))
            })?
        };
        let mut it = out.into_iter();
        let mut next = || it.next().flatten();
        Ok(Uploaded {
            draws: self.draws,
            smooth_vertices: next(),
            smooth_indices: next(),
            flat_vertices: next(),
            flat_indices: next(),
            smooth_uvs: next(),
            flat_uvs: next(),
            smooth_tangents: next(),
        })
    }
}

/// The GPU path: one staging buffer that `fill` writes, one copy per part into device-local
/// memory, waited for. `None` for an empty part.
fn staged(
    device: &Arc<Device>,
    one_shots: &OneShots,
    parts: &[Part; PARTS],
    total: usize,
    fill: impl FnOnce(&mut [u8]),
) -> Result<Vec<Option<Buffer>>> {
    let mut staging = Buffer::new(
        device,
        "staging",
        total as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    fill(&mut staging.mapped_mut()[..total]);
    // Every destination exists before anything is recorded, so an error while creating
    // one leaves no recording behind.
    let mut out: Vec<Option<Buffer>> = Vec::new();
    let mut copies = Vec::new();
    let mut offset = 0usize;
    for &(bytes, usage, name) in parts {
        if bytes == 0 {
            out.push(None);
            continue;
        }
        let dst = Buffer::new(
            device,
            name,
            bytes as u64,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        copies.push((
            dst.raw(),
            vk::BufferCopy {
                src_offset: offset as u64,
                dst_offset: 0,
                size: bytes as u64,
            },
        ));
        offset += bytes;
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
