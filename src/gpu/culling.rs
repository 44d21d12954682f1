//! Back faces that can never be seen, left out of the draw.
//!
//! A closed mesh wound outwards bounds a solid, and a ray from the eye that reaches one of
//! its back faces has entered the solid through a front face first, so the depth test keeps
//! the front face. That needs the whole mesh beyond the near plane (nothing of the solid
//! cut away); the test used is sufficient: every corner of the object's bounding box lies
//! beyond it, which for a perspective camera also puts the eye outside the box.
//!
//! The rasterizer's own cull mode would drop every triangle its fixed-point winding calls
//! back-facing, and that is not the same image: at a silhouette the front and back faces
//! meet at equal depth, and a nearly edge-on triangle whose snapped corners fold it over
//! its neighbour wins or loses a sample by rounding. So the decision is made here, per
//! triangle, in f64, and kept conservative: a triangle is left out only if it faces away
//! from the eye by more than the rasterizer's snapping could change (its screen area beyond
//! what moving each corner by [`SNAP`] pixels can flip), and every triangle sharing a
//! position with it does too. The band of back faces along every silhouette stays drawn,
//! in its original order, and the draw itself culls nothing, so each sample is decided by
//! the same triangles, in the same order, as with `--no-cull`. Triangles whose corners
//! coincide (a UV sphere's poles) cover no sample at all and are always left out.
//!
//! What this assumes of a closed mesh: that it does not pass through itself, and that
//! away from silhouettes its front and back sheets are further apart in depth than the
//! depth buffer resolves.
//!
//! The chosen triangles' indices are written into one host-visible index buffer per frame
//! slot, rewritten only when the camera or a transform changes.

#![forbid(unsafe_code)]

use super::buffer::Buffer;
use super::context::Device;
use super::features::ResourceInfo;
use super::geometry::{fan, Draw};
use crate::scene::topology;
use crate::scene::{CameraFrame, MapKind, Point, RenderMesh};
use crate::shading::{DrawnMesh, Prepared, PreparedObject};
use crate::{Error, Result};
use ash::vk;
use glam::{DMat4, DVec2, DVec3, Vec3};
use gpu_allocator::MemoryLocation;
use serde::Serialize;
use std::sync::Arc;

/// How far, in pixels, a corner may move between the f64 projection here and the
/// rasterizer's snapped one: Vulkan snaps to at least 1/256 pixel (lavapipe: 1/256), and
/// the f32 vertex stage rounds at about 1e-7 of the coordinates. A generous bound costs only
/// a few more triangles drawn along the silhouettes.
const SNAP: f64 = 1.0 / 64.0;

/// Meshes from files with more triangles than this are not checked for closedness, and so
/// not culled: the check and the choice cost more than a single image of such a mesh wins
/// back. With the limit lifted, a 2M-triangle sphere at 1920x1080 took 0.52-0.56 s from
/// start to PNG against 0.45-0.58 s with `--no-cull`, and a 10M one 2.40-2.45 s against
/// 1.93-2.17 s (and 57 MiB more at its peak).
const CHECKED_TRIANGLES: usize = 1_000_000;

/// What an object's mesh allows, found once per scene, and what choosing its triangles
/// needs from then on: the renderer lets the f64 mesh go once it is uploaded.
pub(crate) struct Shape {
    /// Too many triangles to check (a mesh file's; see [`CHECKED_TRIANGLES`]).
    unchecked: bool,
    /// A material of it cuts holes (`map_d`): its back faces show through them.
    cut_out: bool,
    /// For a closed mesh wound outwards, its geometry as the choice reads it.
    solid: Option<Solid>,
    min: DVec3,
    max: DVec3,
}

/// A closed mesh wound outwards, as uploaded: 10 MiB at 500k triangles, where the f64 mesh
/// it comes from takes 38.
struct Solid {
    /// Each distinct position, in f32 as the vertex stage reads it.
    positions: Vec<Vec3>,
    /// Per uploaded vertex, its position's index in `positions`: silhouettes are found
    /// through shared positions, since a cube's faces carry vertices of their own.
    ids: Vec<u32>,
    /// Per triangle, its three indices into the object's vertices as uploaded (see
    /// `Geometry::build`): mesh vertices for Gouraud and Phong; for flat shading, the
    /// polygon's own corners, each polygon fanned from its first.
    corners: Vec<[u32; 3]>,
}

impl Solid {
    /// `o`'s solid, drawn from `m`, given [`topology::position_ids`]' ids and count for it.
    fn of<P: Point>(o: &PreparedObject, m: &RenderMesh<P>, mesh_ids: &[u32], count: usize) -> Self {
        let mut positions = vec![Vec3::ZERO; count];
        for (p, &id) in m.positions.iter().zip(mesh_ids) {
            positions[id as usize] = Vec3::from_array(p.to_f32());
        }
        let (ids, corners) = if o.shading == crate::scene::Shading::Flat {
            let ids = m
                .polygon_vertices
                .iter()
                .map(|&v| mesh_ids[v as usize])
                .collect();
            // Flat vertices are the polygons' corners in order, so a polygon's first is its
            // offset in `polygon_vertices`.
            let corners = m
                .polygons
                .iter()
                .flat_map(|poly| fan(poly.first, poly.len))
                .collect();
            (ids, corners)
        } else {
            (mesh_ids.to_vec(), m.triangles.clone())
        };
        Solid {
            positions,
            ids,
            corners,
        }
    }
}

/// The triangles an object's first frame leaves out, and the object-to-clip matrix they
/// were chosen for.
type First = Option<(DMat4, Vec<bool>)>;

impl Shape {
    /// The shape of `o`'s mesh, and its first frame's choice under `camera` into a `width` x
    /// `height` target where one can be made. The built-in sphere, cube and torus are closed
    /// solids by construction (the torus once its tube has three sides); the plane and
    /// meshes from files are analysed.
    pub fn of(o: &PreparedObject, camera: &CameraFrame, width: u32, height: u32) -> (Self, First) {
        match o.drawn_mesh() {
            DrawnMesh::F64(m) => Self::drawn_from(o, m, camera, width, height),
            DrawnMesh::F32(m) => Self::drawn_from(o, m, camera, width, height),
        }
    }

    /// [`Shape::of`] `o`, drawn from `m`.
    fn drawn_from<P: Point>(
        o: &PreparedObject,
        m: &RenderMesh<P>,
        camera: &CameraFrame,
        width: u32,
        height: u32,
    ) -> (Self, First) {
        let (min, max) = m.positions.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p.to_f64()), hi.max(p.to_f64())),
        );
        let unchecked = !matches!(o.mesh_name.as_str(), "sphere" | "cube" | "plane" | "torus")
            && m.triangles.len() > CHECKED_TRIANGLES;
        let cut_out = o.parts.iter().any(|part| {
            part.texture
                .as_ref()
                .is_some_and(|t| t.map(MapKind::D).is_some())
        });
        let open = || Shape {
            unchecked,
            cut_out,
            solid: None,
            min,
            max,
        };
        if cut_out {
            return (open(), None);
        }
        // The solid, and the first frame's choice from it.
        let solid = |id: &[u32], count: usize| {
            let shape = Shape {
                solid: Some(Solid::of(o, m, id, count)),
                ..open()
            };
            let first = match (shape.clip(o, camera), &shape.solid) {
                (Ok(clip), Some(solid)) => {
                    Some((clip, left_out(o, solid, camera, &clip, width, height)))
                }
                _ => None,
            };
            (shape, first)
        };
        match o.mesh_name.as_str() {
            "sphere" | "cube" if !m.triangles.is_empty() => {
                let (id, count) = ids(m);
                solid(&id, count)
            }
            "sphere" | "cube" | "plane" => (open(), None),
            _ if unchecked => (open(), None),
            _ => {
                let (id, count) = ids(m);
                // The check and the solid it would allow are made at once: the solid needs
                // only the positions' ids, and on a 500k-triangle OBJ culling waited about
                // 30 ms past the pipelines and upload, the check alone 14-15 ms of it. A
                // mesh that is not closed drops its solid unused.
                std::thread::scope(|s| {
                    let check = s.spawn(|| topology::outward(m, &id, count));
                    let made = solid(&id, count);
                    let closed = check
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                    if closed {
                        made
                    } else {
                        (open(), None)
                    }
                })
            }
        }
    }

    /// `o`'s object-to-clip matrix under `camera` if its back faces can be left out, else
    /// why not.
    fn clip(
        &self,
        o: &PreparedObject,
        camera: &CameraFrame,
    ) -> std::result::Result<DMat4, &'static str> {
        if self.cut_out {
            return Err("its material cuts holes (map_d), through which back faces show");
        }
        if self.unchecked {
            return Err("a mesh file of more than 1,000,000 triangles, not checked for closedness");
        }
        if self.solid.is_none() {
            return Err("not a closed mesh wound outwards");
        }
        if !(self.min.is_finite() && self.max.is_finite()) {
            return Err("no vertices");
        }
        let clip = camera.view_proj * o.model;
        if !beyond_near(&clip, self.min, self.max) {
            return Err("the camera is inside or on its bounding box, or the near plane cuts it");
        }
        Ok(clip)
    }
}

/// `m`'s position ids ([`topology::position_ids`]), as resolving found them where it did.
fn ids<P: Point>(m: &RenderMesh<P>) -> (std::borrow::Cow<'_, [u32]>, usize) {
    match &m.position_ids {
        Some((id, count)) => (id.as_slice().into(), *count),
        None => {
            let (id, count) = topology::position_ids(m);
            (id.into(), count)
        }
    }
}

/// Whether all eight corners of the box lie strictly beyond the near plane of `clip` (object
/// space to clip space). Reverse-Z puts the near plane at `z = w`; points beyond it have
/// `z < w` with `w > 0`.
fn beyond_near(clip: &DMat4, min: DVec3, max: DVec3) -> bool {
    (0..8).all(|i| {
        let corner = DVec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        );
        let c = *clip * corner.extend(1.0);
        // A margin of a few ulps of w keeps a corner on the plane on the safe side.
        c.w > 0.0 && c.z < c.w * (1.0 - 1e-12)
    })
}

/// Which of `solid`'s triangles are left out (`true`) when object `o` is drawn through
/// `clip` (object to clip space) into a `width` x `height` target. See the module's
/// description.
///
/// Each pass runs over the two halves of the triangles on two threads: the choice for a
/// scene's first frame is what `prepare` waits for last (at 500k triangles it ended 25-30
/// ms after the pipelines and upload), and a moving camera makes it again every frame.
fn left_out(
    o: &PreparedObject,
    solid: &Solid,
    camera: &CameraFrame,
    clip: &DMat4,
    width: u32,
    height: u32,
) -> Vec<bool> {
    let half = DVec2::new(f64::from(width), f64::from(height)) * 0.5;
    let at = |id: u32| solid.positions[id as usize].as_dvec3();
    let screen: Vec<DVec2> = (0..solid.positions.len() as u32)
        .map(|id| {
            let c = *clip * at(id).extend(1.0);
            DVec2::new(c.x, c.y) / c.w * half
        })
        .collect();
    // The viewer in object space: a point (perspective) or a direction (orthographic); a
    // side-of-plane test is unchanged by any affine transform, mirrors included.
    let inverse = o.model.inverse();
    let eye = inverse.transform_point3(DVec3::ZERO);
    let towards = camera.ortho_view_dir.map(|d| inverse.transform_vector3(d));
    let ids_of = |t: usize| solid.corners[t].map(|v| solid.ids[v as usize]);
    let degenerate = |ids: [u32; 3]| ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2];
    // Facing away by more than snapping can flip, or covering no sample at all; each
    // half also marks the positions of the triangles it keeps.
    let facing = |first: usize, out: &mut [bool]| {
        let mut drawn_near = vec![false; solid.positions.len()];
        for (t, skip) in (first..).zip(out.iter_mut()) {
            let ids = ids_of(t);
            if degenerate(ids) {
                *skip = true;
                continue;
            }
            let [a, b, c] = ids.map(at);
            let n = (b - a).cross(c - a);
            let away = match towards {
                None => n.dot(eye - a),
                Some(d) => n.dot(d),
            } < 0.0;
            let [sa, sb, sc] = ids.map(|id| screen[id as usize]);
            let area2 = (sb - sa).perp_dot(sc - sa);
            // The L1 lengths bound the perimeter from above, without square roots.
            let l1 = |d: DVec2| d.x.abs() + d.y.abs();
            let perimeter = l1(sb - sa) + l1(sc - sb) + l1(sa - sc);
            if away && area2.abs() > SNAP * perimeter + 3.0 * SNAP * SNAP {
                *skip = true;
            } else {
                for id in ids {
                    drawn_near[id as usize] = true;
                }
            }
        }
        drawn_near
    };
    // The silhouette band: back faces sharing a position with a triangle kept stay drawn.
    let band = |first: usize, out: &mut [bool], drawn_near: &[bool]| {
        for (t, skip) in (first..).zip(out.iter_mut()).filter(|(_, skip)| **skip) {
            let ids = ids_of(t);
            if !degenerate(ids) && ids.iter().any(|&id| drawn_near[id as usize]) {
                *skip = false;
            }
        }
    };
    let mut out = vec![false; solid.corners.len()];
    let split = out.len() / 2;
    let (low, high) = out.split_at_mut(split);
    let drawn_near = std::thread::scope(|s| {
        let other = s.spawn(|| facing(split, &mut *high));
        let mut drawn_near = facing(0, &mut *low);
        let theirs = other
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        for (mine, theirs) in drawn_near.iter_mut().zip(theirs) {
            *mine |= theirs;
        }
        drawn_near
    });
    std::thread::scope(|s| {
        s.spawn(|| band(split, high, &drawn_near));
        band(0, low, &drawn_near);
    });
    out
}

/// One object's culling, as the report and `--explain` show it.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectCulling {
    /// The object's index in the scene.
    pub object: usize,
    /// Its `mesh` value.
    pub mesh: String,
    /// Triangles it has.
    pub triangles: usize,
    /// Triangles left out (back faces that cannot be seen, and triangles without area).
    pub left_out: usize,
    /// Why nothing was left out, where nothing was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why_not: Option<String>,
}

impl ObjectCulling {
    /// The `--explain` line.
    pub fn text(&self) -> String {
        match &self.why_not {
            None => format!(
                "object[{}] ({}): {} of {} triangles left out (back faces that cannot be seen)",
                self.object, self.mesh, self.left_out, self.triangles
            ),
            Some(why) => format!(
                "object[{}] ({}): every triangle drawn: {why}",
                self.object, self.mesh
            ),
        }
    }
}

/// A scene's culling: the shapes, found once, and where each solid object's chosen
/// indices go in a slot's buffer.
pub(crate) struct Culling {
    /// `None` with `--no-cull`.
    shapes: Option<Vec<Shape>>,
    /// Per object, its first index in a slot's buffer (solid objects only).
    base: Vec<Option<u32>>,
    /// Indices a slot's buffer holds.
    pub indices: u32,
    /// Per object, the triangles left out under the camera the scene was prepared with,
    /// chosen while the pipelines build: the first frame of every slot uses them.
    first: Vec<First>,
}

impl Culling {
    /// Finds the shapes of `p`'s objects and their first frame's choice (none when
    /// `allowed` is false, as `--no-cull`). Nothing of `p`'s meshes is read after this.
    pub fn new(p: &Prepared, allowed: bool) -> Self {
        let (shapes, first): (Option<Vec<Shape>>, Vec<First>) = if allowed {
            let (shapes, first) = p
                .objects
                .iter()
                .map(|o| Shape::of(o, &p.camera, p.width, p.height))
                .unzip();
            (Some(shapes), first)
        } else {
            (None, Vec::new())
        };
        let mut indices = 0u32;
        let base = p
            .objects
            .iter()
            .map(|o| o.triangles)
            .enumerate()
            .map(|(i, n)| {
                let solid = shapes.as_ref().is_some_and(|s| s[i].solid.is_some());
                solid.then(|| {
                    let at = indices;
                    indices += 3 * n as u32;
                    at
                })
            })
            .collect();
        Culling {
            shapes,
            base,
            indices,
            first,
        }
    }

    /// The report where no slot holds culled indices: why each object draws everything.
    pub fn report(&self, p: &Prepared) -> Vec<ObjectCulling> {
        p.objects
            .iter()
            .enumerate()
            .map(|(i, o)| ObjectCulling {
                object: i,
                mesh: o.mesh_name.clone(),
                triangles: o.triangles,
                left_out: 0,
                why_not: Some(match &self.shapes {
                    None => "--no-cull".to_string(),
                    // Every object that could be culled has indices in the slots, so here
                    // each is refused.
                    Some(s) => s[i]
                        .clip(o, &p.camera)
                        .err()
                        .unwrap_or_default()
                        .to_string(),
                }),
            })
            .collect()
    }

    /// What `left_out` lists when nothing can be culled, if so.
    pub fn none_possible(&self) -> Option<String> {
        match &self.shapes {
            None => Some("culled index buffers: --no-cull draws every triangle".into()),
            Some(_) if self.indices == 0 => Some(
                "culled index buffers: no object is a closed mesh wound outwards, so every \
                 triangle is drawn"
                    .into(),
            ),
            Some(_) => None,
        }
    }
}

/// One frame slot's chosen indices: a host-visible index buffer, which draws read it, and
/// the camera it was written for.
pub(crate) struct SlotIndices {
    buffer: Buffer,
    /// Per object, `view_proj * model` of the last write, or why it was not culled then.
    written_for: Option<Vec<std::result::Result<DMat4, &'static str>>>,
    /// Per object and part: the first index and count in `buffer` (empty: draw as uploaded).
    ranges: Vec<Vec<(u32, u32)>>,
    /// The report of the last write.
    pub report: Vec<ObjectCulling>,
}

impl SlotIndices {
    /// The buffer for `c`, or `None` if no object can be culled.
    pub fn new(
        device: &Arc<Device>,
        c: &Culling,
        resources: &mut Vec<ResourceInfo>,
    ) -> Result<Option<Self>> {
        if c.indices == 0 {
            return Ok(None);
        }
        let bytes = u64::from(c.indices) * 4;
        resources.push(ResourceInfo {
            kind: "buffer",
            name: "culled indices (the triangles drawn this frame)".into(),
            size: format!("{bytes} bytes"),
        });
        Ok(Some(SlotIndices {
            buffer: Buffer::new(
                device,
                "culled indices",
                bytes,
                vk::BufferUsageFlags::INDEX_BUFFER,
                MemoryLocation::CpuToGpu,
            )?,
            written_for: None,
            ranges: Vec::new(),
            report: Vec::new(),
        }))
    }

    /// Chooses the triangles of `p` to draw and writes their indices, unless they were
    /// written for the same matrices. The slot's previous frame must be finished.
    pub fn update(&mut self, c: &Culling, p: &Prepared) -> Result<()> {
        let Some(shapes) = &c.shapes else {
            return Ok(());
        };
        let key: Vec<std::result::Result<DMat4, &'static str>> = p
            .objects
            .iter()
            .zip(shapes)
            .map(|(o, s)| s.clip(o, &p.camera))
            .collect();
        if self.written_for.as_ref() == Some(&key) {
            return Ok(());
        }
        let mapped: &mut [u32] = bytemuck::try_cast_slice_mut(self.buffer.mapped_mut())
            .map_err(|e| Error::Usage(format!("culled indices: mapped memory: {e}")))?;
        self.ranges.clear();
        self.report.clear();
        for (i, ((o, s), clip)) in p.objects.iter().zip(shapes).zip(&key).enumerate() {
            let triangles = o.triangles;
            let mut entry = ObjectCulling {
                object: i,
                mesh: o.mesh_name.clone(),
                triangles,
                left_out: 0,
                why_not: None,
            };
            let (Ok(clip), Some(base), Some(solid)) = (clip, c.base[i], &s.solid) else {
                entry.why_not = clip.err().map(str::to_string);
                self.ranges.push(Vec::new());
                self.report.push(entry);
                continue;
            };
            let computed;
            let out: &[bool] = match c.first.get(i) {
                Some(Some((k, mask))) if k == clip => mask,
                _ => {
                    computed = left_out(o, solid, &p.camera, clip, p.width, p.height);
                    &computed
                }
            };
            let mut at = base as usize;
            let mut ranges = Vec::with_capacity(o.parts.len());
            for part in &o.parts {
                let first = at;
                let range = part.triangles.start as usize..part.triangles.end as usize;
                for (idx, &skip) in solid.corners[range.clone()].iter().zip(&out[range]) {
                    if !skip {
                        mapped[at..at + 3].copy_from_slice(idx);
                        at += 3;
                    }
                }
                ranges.push((first as u32, (at - first) as u32));
            }
            entry.left_out = out.iter().filter(|&&x| x).count();
            self.ranges.push(ranges);
            self.report.push(entry);
        }
        self.written_for = Some(key);
        Ok(())
    }

    /// The buffer and range that draw `d` reads instead of the uploaded indices, if culled.
    pub fn range(&self, d: &Draw) -> Option<(vk::Buffer, u32, u32)> {
        let (first, count) = *self.ranges.get(d.object as usize)?.get(d.part as usize)?;
        Some((self.buffer.raw(), first, count))
    }
}
