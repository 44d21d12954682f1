//! Polygon meshes, and their resolution into the triangles both renderers draw.
//!
//! A [`Mesh`] keeps polygons whole (an OBJ quad stays one polygon) with separate position
//! and normal indices, as OBJ files have them. [`Mesh::resolve`] picks the vertex normals the
//! object asks for and fans each polygon into triangles `(v0, vi, vi+1)`; flat shading keeps
//! the polygon list beside the triangles. Faces may carry materials of their own (an OBJ's
//! `usemtl` runs): a resolved mesh keeps them as runs of consecutive polygons and
//! triangles, so each run is one draw.
//!
//! It knows no file format and no built-in shape: the readers (`obj`, `ply`) and `shapes`
//! build a [`Mesh`] through these types, and `load` chooses among them for an object.
//! Position ids (`ids_of`) live here too, since resolving finds them; `topology` and
//! `tiling` read them.

use super::file_material::FileMaterial;
use glam::{DVec2, DVec3, DVec4, Vec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Marks a corner without a source normal.
pub const NO_NORMAL: u32 = u32::MAX;

/// Marks a corner without texture coordinates.
pub const NO_UV: u32 = u32::MAX;

/// Polygons with positions and (optional) source normals, indexed separately.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, object space.
    pub positions: Vec<DVec3>,
    /// Source normals (analytic or from the file), object space; may be empty.
    pub normals: Vec<DVec3>,
    /// Per polygon corner: `[position index, normal index or NO_NORMAL]`.
    pub corners: Vec<[u32; 2]>,
    /// Corners per polygon, in order.
    pub arities: Vec<u32>,
    /// The file materials its faces use (an OBJ's resolved `usemtl` names).
    pub materials: Vec<FileMaterial>,
    /// Runs of polygons by material, in polygon order, the first at polygon 0; empty when
    /// every face takes the object's `material`.
    pub groups: Vec<FaceGroup>,
    /// Texture coordinates `(u, v)` as OBJ's `vt` has them: `v` runs up the image, from its
    /// bottom row at 0 to its top at 1 (docs/textures.md). Empty for a mesh without.
    pub uvs: Vec<DVec2>,
    /// Per corner, beside [`Mesh::corners`]: an index into [`Mesh::uvs`], or [`NO_UV`].
    /// Empty when the mesh has no texture coordinates; otherwise as long as `corners`.
    pub corner_uvs: Vec<u32>,
}

/// The polygons from `first_polygon` up to the next group's first (or the end) share one
/// material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaceGroup {
    /// The run's first polygon.
    pub first_polygon: u32,
    /// An index into [`Mesh::materials`], or `None` for the object's own `material`.
    pub material: Option<u32>,
}

/// Consecutive polygons of a resolved mesh, and their triangles, under one material.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaterialRun {
    /// Polygon indices.
    pub polygons: std::ops::Range<u32>,
    /// Triangle indices (the polygons' fans).
    pub triangles: std::ops::Range<u32>,
    /// An index into [`RenderMesh::materials`], or `None` for the object's own `material`.
    pub material: Option<u32>,
}

/// Which source the vertex normals of a resolved mesh came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSource {
    /// The mesh's own normals (OBJ `vn` or a built-in's exact normals).
    Source,
    /// The seed's average of polygon normals.
    Average,
}

/// What a resolved mesh stores its positions and normals in: f64 ([`DVec3`]) for the CPU
/// reference, f32 ([`Vec3`]) where only the GPU reads them. Every value is computed in f64
/// from the parsed mesh either way and stored once, so an f32 mesh holds exactly what the
/// GPU was given from an f64 one, rounded where the f64 one was rounded on upload.
pub trait Point: Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// `v` as stored (rounded to nearest for f32).
    fn from_f64(v: DVec3) -> Self;
    /// The stored value, exactly.
    fn to_f64(self) -> DVec3;
    /// The value as the GPU reads it.
    fn to_f32(self) -> [f32; 3];
}

impl Point for DVec3 {
    fn from_f64(v: DVec3) -> Self {
        v
    }
    fn to_f64(self) -> DVec3 {
        self
    }
    fn to_f32(self) -> [f32; 3] {
        self.as_vec3().to_array()
    }
}

impl Point for Vec3 {
    fn from_f64(v: DVec3) -> Self {
        v.as_vec3()
    }
    fn to_f64(self) -> DVec3 {
        self.as_dvec3()
    }
    fn to_f32(self) -> [f32; 3] {
        self.to_array()
    }
}

/// One polygon of a resolved mesh. Its centroid is computed where it is needed
/// ([`RenderMesh::centroid`]): kept here it was 24 of the polygon's 56 bytes, 120 MiB of a
/// 10M-triangle mesh's resolution.
#[derive(Clone, Copy, Debug)]
pub struct Polygon<P = DVec3> {
    /// Geometric unit normal (Newell's method; counter-clockwise is the front); zero for a
    /// polygon without area.
    pub normal: P,
    /// First corner in [`RenderMesh::polygon_vertices`].
    pub first: u32,
    /// Number of corners.
    pub len: u32,
}

/// Triangles ready to draw, with one normal per vertex, in f64 unless `P` says otherwise
/// ([`Point`]).
#[derive(Clone, Debug, Default)]
pub struct RenderMesh<P = DVec3> {
    /// Vertex positions, object space.
    pub positions: Vec<P>,
    /// Unit vertex normals, object space.
    pub normals: Vec<P>,
    /// Texture coordinates per vertex, as [`Mesh::uvs`] has them (`v` up); empty for a mesh
    /// without. Kept in f64 whatever `P` is, and rounded where they are uploaded: they are
    /// small and only textured objects have them.
    pub uvs: Vec<DVec2>,
    /// Tangents per vertex for normal maps (xyz, and w = ±1 the bitangent's handedness),
    /// object space, from [`RenderMesh::tangents_from_uvs`]; empty unless a normal map
    /// needs them.
    pub tangents: Vec<DVec4>,
    /// Triangles as vertex indices, fanned from each polygon's first corner.
    pub triangles: Vec<[u32; 3]>,
    /// The polygon each triangle belongs to.
    pub triangle_polygon: Vec<u32>,
    /// Whole polygons, for flat shading.
    pub polygons: Vec<Polygon<P>>,
    /// Vertex indices of every polygon's corners, in order.
    pub polygon_vertices: Vec<u32>,
    /// The file materials of [`RenderMesh::runs`].
    pub materials: Vec<FileMaterial>,
    /// Runs by material covering every polygon, in order; empty when the whole mesh takes
    /// the object's `material`.
    pub runs: Vec<MaterialRun>,
    /// [`position_ids`](super::topology::position_ids) of this mesh, where resolving found
    /// them on a core that would otherwise have waited (a big mesh with source normals);
    /// culling reads them.
    /// They hold for the positions as resolved: whoever moves a vertex onto or off another
    /// sets this to `None`.
    pub(crate) position_ids: Option<(Vec<u32>, usize)>,
}

/// Newell's method over `len` corners given by `at`, as [`Mesh::newell_normal`] describes.
fn newell(len: usize, at: impl Fn(usize) -> DVec3) -> DVec3 {
    let mut n = DVec3::ZERO;
    for i in 0..len {
        let (a, b) = (at(i), at((i + 1) % len));
        n += (a - b).cross(a + b) * 0.5;
    }
    n.try_normalize().unwrap_or(DVec3::ZERO)
}

/// The vertex made for each `[position, normal]` corner key, at its first use.
///
/// Nearly every position carries one normal, so a table indexed by position answers almost
/// every lookup; a map keeps the other normals of positions that have several (a cube's
/// corners). A `HashMap` with SipHash for every corner was a third of preparing a
/// 500k-triangle sphere.
struct VertexTable {
    /// Per position: its first normal index and that corner's vertex (`u32::MAX`: unused).
    first: Vec<(u32, u32)>,
    more: HashMap<u64, u32, BuildHasherDefault<IndexHasher>>,
}

impl VertexTable {
    fn new(positions: usize) -> Self {
        VertexTable {
            first: vec![(0, u32::MAX); positions],
            more: HashMap::default(),
        }
    }

    fn get_or_insert(&mut self, [pos, normal]: [u32; 2], make: impl FnOnce() -> u32) -> u32 {
        let slot = &mut self.first[pos as usize];
        if slot.1 == u32::MAX {
            *slot = (normal, make());
            return slot.1;
        }
        if slot.0 == normal {
            return slot.1;
        }
        let key = u64::from(pos) << 32 | u64::from(normal);
        *self.more.entry(key).or_insert_with(make)
    }
}

/// A multiplicative hash for integer keys that no adversary chooses.
#[derive(Default)]
struct IndexHasher(u64);

impl Hasher for IndexHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// The seed's rule for vertex normals: the normalised sum of the unit normals of all
/// polygons sharing a vertex. Where that sum vanishes (polygons facing opposite ways
/// cancel), the vertex takes the normal of the first polygon that has one, so it still
/// faces somewhere; that fallback is kept as a polygon index.
struct Average {
    /// Per position, the sum of its polygons' f64 normals, in polygon order.
    sum: Vec<DVec3>,
    /// Per position, the first polygon with a normal (`u32::MAX`: none).
    first: Vec<u32>,
}

impl Average {
    /// Adds polygon `p`'s f64 `normal` to its corners' positions.
    fn add(&mut self, p: u32, normal: DVec3, corners: &[[u32; 2]]) {
        for c in corners {
            let i = c[0] as usize;
            self.sum[i] += normal;
            if self.first[i] == u32::MAX && normal != DVec3::ZERO {
                self.first[i] = p;
            }
        }
    }

    /// The vertex normals, per position, in f64; the sums are normalised in place.
    fn normals<P: Point>(self, polygons: &[Polygon<P>]) -> Vec<DVec3> {
        let Average { mut sum, first } = self;
        for (s, &f) in sum.iter_mut().zip(&first) {
            *s = if s.length() > 1e-9 {
                s.normalize()
            } else if f == u32::MAX {
                DVec3::ZERO
            } else {
                // Stored as the polygon's was: the same value again.
                polygons[f as usize].normal.to_f64()
            };
        }
        sum
    }
}

/// Each vertex's position id, given `file_ids` for the positions it was made from (`source`,
/// per vertex): the ids [`position_ids`](super::topology::position_ids) gives the vertices,
/// in their first-use order.
fn first_use_ids(file_ids: &[u32], source: &[u32]) -> (Vec<u32>, usize) {
    let mut renumbered = vec![u32::MAX; file_ids.len()];
    let mut count = 0;
    let ids = source
        .iter()
        .map(|&s| {
            let r = &mut renumbered[file_ids[s as usize] as usize];
            if *r == u32::MAX {
                *r = count;
                count += 1;
            }
            *r
        })
        .collect();
    (ids, count as usize)
}

/// The key of a position: its bits in f64 (exact for f32), with -0.0 folded into 0.0.
pub(super) fn key(p: impl Point) -> [u64; 3] {
    let p = p.to_f64();
    [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
}

/// A 64-bit mix of a position's key, to sort by before the key itself.
fn mix(k: [u64; 3]) -> u64 {
    let mut h = k.iter().fold(0u64, |h, &x| {
        (h.rotate_left(23) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    });
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

/// [`position_ids`](super::topology::position_ids) of the `n` positions `at(0)`, `at(1)`, ...
pub(crate) fn ids_of<P: Point>(n: usize, position: impl Fn(usize) -> P) -> (Vec<u32>, usize) {
    let mixes: Vec<u64> = (0..n).map(|i| mix(key(position(i)))).collect();
    // About two vertices a bucket, and at most 4M buckets (16 MiB of counts).
    let bits = (usize::BITS - n.leading_zeros())
        .saturating_sub(1)
        .clamp(1, 22);
    let bucket = |x: u64| (x >> (64 - bits)) as usize;
    let mut slot = vec![0u32; 1 << bits];
    for &x in &mixes {
        slot[bucket(x)] += 1;
    }
    let mut at = 0;
    for s in &mut slot {
        (*s, at) = (at, at + *s);
    }
    // Each bucket holds its vertices with their mixes, so that a bucket is read without
    // going back to the positions unless two mixes are equal.
    let mut order = vec![(0u64, 0u32); n];
    for (&x, v) in mixes.iter().zip(0u32..) {
        let s = &mut slot[bucket(x)];
        order[*s as usize] = (x, v);
        *s += 1;
    }
    drop(mixes);
    // Each vertex's first: the lowest-numbered vertex at its position.
    let mut first: Vec<u32> = (0..n as u32).collect();
    let mut begin = 0;
    for &end in &slot {
        let run = &mut order[begin as usize..end as usize];
        begin = end;
        if run.len() < 2 {
            continue;
        }
        run.sort_unstable_by(|&(xa, a), &(xb, b)| {
            xa.cmp(&xb)
                .then_with(|| key(position(a as usize)).cmp(&key(position(b as usize))))
                .then(a.cmp(&b))
        });
        for i in 1..run.len() {
            let ((xa, a), (xv, v)) = (run[i - 1], run[i]);
            if xa == xv && key(position(a as usize)) == key(position(v as usize)) {
                first[v as usize] = first[a as usize];
            }
        }
    }
    drop(order);
    let mut ids = first;
    let mut count = 0u32;
    for v in 0..n {
        let f = ids[v] as usize;
        ids[v] = if f == v {
            count += 1;
            count - 1
        } else {
            // The first comes earlier, so its id is already given.
            ids[f]
        };
    }
    (ids, count as usize)
}

/// The polygon count from which a mesh with source normals is resolved on two threads:
/// below it the second thread costs more than it saves.
const PARALLEL_POLYGONS: usize = 1 << 14;

impl Mesh {
    /// Number of polygons.
    pub fn polygon_count(&self) -> usize {
        self.arities.len()
    }

    /// Geometric unit normal of a polygon given by its corner positions (Newell's method,
    /// exact for planar polygons and well defined for warped ones); zero if it has no area.
    pub fn newell_normal(points: &[DVec3]) -> DVec3 {
        newell(points.len(), |i| points[i])
    }

    /// Chooses vertex normals (`source` or `average`) and fans polygons into triangles, in
    /// f64.
    pub fn resolve(&self, normals: NormalSource) -> RenderMesh {
        self.resolve_as(normals)
    }

    /// [`Mesh::resolve`], storing positions and normals as `P`: every value is computed in
    /// f64 and then stored, so the f32 resolution is the f64 one rounded.
    ///
    /// Polygons (normal, corners) come first, since the average rule needs every normal,
    /// and are the only per-polygon table: no corner offsets or normals beside them, which
    /// with the average's tables were a third of the peak resolving a 10M-triangle mesh.
    /// The average sums the f64 normals as they are found, so a rounded table never feeds
    /// it, in one pass over the corners with the polygons.
    pub fn resolve_as<P: Point>(&self, normals: NormalSource) -> RenderMesh<P> {
        self.resolve_split::<P>(normals, PARALLEL_POLYGONS)
    }

    /// [`Mesh::resolve_as`], finding the polygons on a thread of their own from
    /// `parallel_from` polygons.
    fn resolve_split<P: Point>(
        &self,
        normals: NormalSource,
        parallel_from: usize,
    ) -> RenderMesh<P> {
        // Every output sized up front: grown by doubling, each vector was copied as it
        // went and its old storage freed, which the kept heap held resident.
        let triangles: usize = self.arities.iter().map(|&n| n.max(2) as usize - 2).sum();
        let mut out = RenderMesh::<P> {
            positions: Vec::with_capacity(self.positions.len()),
            normals: Vec::with_capacity(self.positions.len()),
            uvs: Vec::with_capacity(if self.corner_uvs.is_empty() {
                0
            } else {
                self.positions.len()
            }),
            triangles: Vec::with_capacity(triangles),
            triangle_polygon: Vec::with_capacity(triangles),
            polygon_vertices: Vec::with_capacity(self.corners.len()),
            ..RenderMesh::default()
        };
        match normals {
            // Source normals need a polygon's normal only where theirs has no direction,
            // so the polygons are found beside the vertices on a big mesh: on the
            // 500k-triangle OBJ they took 9 ms of the resolution's 27, on one core while
            // the other waited.
            NormalSource::Source if self.arities.len() >= parallel_from => {
                // Unrounded: a vertex stores it as `P`, the same value as from the polygon's.
                let own_normal = |_: usize, corners: &[[u32; 2]]| {
                    newell(corners.len(), |i| self.positions[corners[i][0] as usize])
                };
                // The positions' ids too: culling found them 12-17 ms into preparing the
                // 500k OBJ, beside the pipelines and upload. The file's positions are
                // grouped as they will be stored, and each vertex takes its position's.
                let mut source = Vec::with_capacity(self.positions.len());
                let (polygons, (file_ids, _)) = std::thread::scope(|s| {
                    let found = s.spawn(|| {
                        let polygons = self.polygons_of::<P>(None);
                        let ids = ids_of(self.positions.len(), |i| P::from_f64(self.positions[i]));
                        (polygons, ids)
                    });
                    self.vertices_into(&mut out, normals, None, own_normal, Some(&mut source));
                    found
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                });
                out.polygons = polygons;
                out.position_ids = Some(first_use_ids(&file_ids, &source));
            }
            _ => {
                // The average rule's sums and first normals, gathered as each polygon's
                // normal is found, in f64 whatever the polygons keep.
                let mut average = (normals == NormalSource::Average).then(|| Average {
                    sum: vec![DVec3::ZERO; self.positions.len()],
                    first: vec![u32::MAX; self.positions.len()],
                });
                let polygons = self.polygons_of::<P>(average.as_mut());
                let averaged = average.map(|a| a.normals(&polygons));
                let polygon_normal = |p: usize, _: &[[u32; 2]]| polygons[p].normal.to_f64();
                self.vertices_into(&mut out, normals, averaged.as_deref(), polygon_normal, None);
                out.polygons = polygons;
            }
        }
        out.materials = self.materials.clone();
        out
    }

    /// Each polygon's normal (in f64, then stored as `P`) and corners, adding the f64
    /// normals to `average` where the average rule needs them.
    fn polygons_of<P: Point>(&self, mut average: Option<&mut Average>) -> Vec<Polygon<P>> {
        let mut polygons = Vec::with_capacity(self.arities.len());
        let mut at = 0usize;
        for (p, &n) in self.arities.iter().enumerate() {
            let corners = &self.corners[at..at + n as usize];
            let normal = newell(corners.len(), |i| self.positions[corners[i][0] as usize]);
            polygons.push(Polygon {
                normal: P::from_f64(normal),
                // Each polygon's corners follow the ones before it.
                first: at as u32,
                len: n,
            });
            if let Some(a) = average.as_deref_mut() {
                a.add(p as u32, normal, corners);
            }
            at += n as usize;
        }
        polygons
    }

    /// The vertices of `out` (one per distinct position, or position and normal), each
    /// polygon's vertices, its fan of triangles and the runs by material. A vertex's
    /// normal is `averaged`'s for its position, else its source normal, or where that has
    /// no direction the polygon's own (`polygon_normal(p, corners)`, as stored). `source`
    /// gets each vertex's position index in `self`.
    fn vertices_into<P: Point>(
        &self,
        out: &mut RenderMesh<P>,
        normals: NormalSource,
        averaged: Option<&[DVec3]>,
        polygon_normal: impl Fn(usize, &[[u32; 2]]) -> DVec3,
        mut source: Option<&mut Vec<u32>>,
    ) {
        let mut vertex_of = VertexTable::new(self.positions.len());
        // With texture coordinates a vertex is a position with its normal *and* its
        // coordinates: each distinct pair of the two gets a number of its own, which
        // takes the normal's place in the key.
        let textured = !self.corner_uvs.is_empty();
        let mut pairs: HashMap<u64, u32, BuildHasherDefault<IndexHasher>> = HashMap::default();
        let mut groups = self.groups.iter().peekable();
        let mut at = 0usize;
        for (p, &n) in self.arities.iter().enumerate() {
            if let Some(g) = groups.next_if(|g| g.first_polygon as usize == p) {
                out.close_run(p as u32);
                out.runs.push(MaterialRun {
                    polygons: p as u32..p as u32,
                    triangles: out.triangles.len() as u32..out.triangles.len() as u32,
                    material: g.material,
                });
            }
            let first = out.polygon_vertices.len();
            let corners = &self.corners[at..at + n as usize];
            for (k, corner) in corners.iter().enumerate() {
                let mut key = match normals {
                    NormalSource::Average => [corner[0], NO_NORMAL],
                    NormalSource::Source => *corner,
                };
                // A table shorter than the corners (a mesh edited by hand) reads as
                // corners without coordinates.
                let uv = if textured {
                    self.corner_uvs.get(at + k).copied().unwrap_or(NO_UV)
                } else {
                    NO_UV
                };
                if textured {
                    let pair = u64::from(key[1]) << 32 | u64::from(uv);
                    let next = pairs.len() as u32;
                    key[1] = *pairs.entry(pair).or_insert(next);
                }
                let v = vertex_of.get_or_insert(key, || {
                    let pos = self.positions[corner[0] as usize];
                    let nrm = match averaged {
                        Some(avg) => avg[corner[0] as usize],
                        None => self.normals[corner[1] as usize]
                            .try_normalize()
                            .unwrap_or_else(|| polygon_normal(p, corners)),
                    };
                    out.positions.push(P::from_f64(pos));
                    out.normals.push(P::from_f64(nrm));
                    if textured {
                        // A corner without coordinates (a mesh that has them elsewhere)
                        // takes (0, 0); loading notes such a mesh.
                        out.uvs
                            .push(self.uvs.get(uv as usize).copied().unwrap_or_default());
                    }
                    if let Some(s) = source.as_deref_mut() {
                        s.push(corner[0]);
                    }
                    (out.positions.len() - 1) as u32
                });
                out.polygon_vertices.push(v);
            }
            at += n as usize;
            let verts = &out.polygon_vertices[first..];
            for i in 1..verts.len().saturating_sub(1) {
                out.triangles.push([verts[0], verts[i], verts[i + 1]]);
                out.triangle_polygon.push(p as u32);
            }
        }
        out.close_run(self.arities.len() as u32);
    }

    /// Whether the mesh has texture coordinates (on some corner at least).
    pub fn has_uvs(&self) -> bool {
        !self.corner_uvs.is_empty()
    }

    /// Corners without texture coordinates in a mesh that has them elsewhere.
    pub fn corners_without_uvs(&self) -> usize {
        self.corner_uvs.iter().filter(|&&t| t == NO_UV).count()
    }

    /// Lets the texture coordinates go: an object whose materials sample no texture draws
    /// the same without them, and its vertices are not split along their seams.
    pub fn drop_uvs(&mut self) {
        self.uvs = Vec::new();
        self.corner_uvs = Vec::new();
    }

    /// Whether every corner has a source normal.
    pub fn has_normals(&self) -> bool {
        !self.corners.is_empty() && self.corners.iter().all(|c| c[1] != NO_NORMAL)
    }
}

impl<P: Point> RenderMesh<P> {
    /// The mean of `p`'s corner positions as stored, object space, summed in f64 in corner
    /// order.
    pub fn centroid(&self, p: &Polygon<P>) -> DVec3 {
        let corners = &self.polygon_vertices[p.first as usize..(p.first + p.len) as usize];
        let sum = corners
            .iter()
            .fold(DVec3::ZERO, |s, &v| s + self.positions[v as usize].to_f64());
        sum / f64::from(p.len)
    }

    /// Per-vertex tangents from the texture coordinates, for tangent-space normal maps:
    /// each triangle's tangent `dP/du` and bitangent `dP/dv` (from its edges and their
    /// coordinate differences, unnormalized, so weighted by its area in texture space) summed
    /// at its vertices; then per vertex the tangent made orthogonal to the vertex normal
    /// and normalized, and `w` the sign of `(n x t) . b`. This is Lengyel's construction, the
    /// one MikkTSpace refines; sheen's vertices are already split where the coordinates or
    /// normals are, so no vertex mixes two charts. A vertex whose triangles give no
    /// direction gets a zero tangent (the normal map leaves its normal alone).
    pub fn tangents_from_uvs(&self) -> Vec<DVec4> {
        let n = self.positions.len();
        if self.uvs.len() != n {
            return vec![DVec4::ZERO; n];
        }
        let mut t = vec![DVec3::ZERO; n];
        let mut b = vec![DVec3::ZERO; n];
        for tri in &self.triangles {
            let [i, j, k] = tri.map(|v| v as usize);
            let (p0, p1, p2) = (
                self.positions[i].to_f64(),
                self.positions[j].to_f64(),
                self.positions[k].to_f64(),
            );
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (d1, d2) = (self.uvs[j] - self.uvs[i], self.uvs[k] - self.uvs[i]);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det == 0.0 || !det.is_finite() {
                continue;
            }
            let sign = det.signum();
            let tangent = (e1 * d2.y - e2 * d1.y) * sign;
            let bitangent = (e2 * d1.x - e1 * d2.x) * sign;
            for v in [i, j, k] {
                t[v] += tangent;
                b[v] += bitangent;
            }
        }
        (0..n)
            .map(|v| {
                let normal = self.normals[v].to_f64();
                let tangent = (t[v] - normal * normal.dot(t[v])).normalize_or_zero();
                let w = if normal.cross(tangent).dot(b[v]) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                tangent.extend(w)
            })
            .collect()
    }

    /// Number of triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Ends the last run before polygon `p`.
    fn close_run(&mut self, p: u32) {
        let t = self.triangles.len() as u32;
        if let Some(run) = self.runs.last_mut() {
            run.polygons.end = p;
            run.triangles.end = t;
        }
    }

    /// The runs by material, or one run of the whole mesh under the object's material.
    pub fn material_runs(&self) -> Vec<MaterialRun> {
        if self.runs.is_empty() {
            vec![MaterialRun {
                polygons: 0..self.polygons.len() as u32,
                triangles: 0..self.triangles.len() as u32,
                material: None,
            }]
        } else {
            self.runs.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::topology;

    fn quad_pair() -> Mesh {
        // Two unit quads folded 90 degrees along the shared edge x = 0.
        Mesh {
            positions: vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(-1.0, 0.0, 1.0),
                DVec3::new(-1.0, 0.0, 0.0),
                DVec3::new(0.0, -1.0, 0.0),
                DVec3::new(0.0, -1.0, 1.0),
            ],
            normals: vec![],
            corners: vec![
                [0, NO_NORMAL],
                [3, NO_NORMAL],
                [2, NO_NORMAL],
                [1, NO_NORMAL],
                [0, NO_NORMAL],
                [1, NO_NORMAL],
                [5, NO_NORMAL],
                [4, NO_NORMAL],
            ],
            arities: vec![4, 4],
            ..Mesh::default()
        }
    }

    #[test]
    fn average_normal_is_the_normalised_sum_of_unit_polygon_normals() {
        let r = quad_pair().resolve(NormalSource::Average);
        assert_eq!(r.polygons[0].normal, DVec3::Y);
        assert_eq!(r.polygons[1].normal, DVec3::X);
        let shared = r.polygon_vertices[0] as usize;
        let expect = DVec3::new(1.0, 1.0, 0.0).normalize();
        assert!((r.normals[shared] - expect).length() < 1e-15);
        let lone = r.polygon_vertices[1] as usize;
        assert_eq!(r.normals[lone], DVec3::Y);
    }

    #[test]
    fn quads_stay_polygons_and_fan_into_two_triangles() {
        let r = quad_pair().resolve(NormalSource::Average);
        assert_eq!(r.polygons.len(), 2);
        assert_eq!(r.triangles.len(), 4);
        assert_eq!(r.triangle_polygon, vec![0, 0, 1, 1]);
        assert_eq!(r.centroid(&r.polygons[0]), DVec3::new(-0.5, 0.0, 0.5));
    }

    #[test]
    fn cancelling_normals_fall_back_to_a_polygon_normal() {
        // A triangle and its reverse share all vertices; the sum of normals is zero.
        let m = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            normals: vec![],
            corners: vec![
                [0, NO_NORMAL],
                [1, NO_NORMAL],
                [2, NO_NORMAL],
                [0, NO_NORMAL],
                [2, NO_NORMAL],
                [1, NO_NORMAL],
            ],
            arities: vec![3, 3],
            ..Mesh::default()
        };
        let r = m.resolve(NormalSource::Average);
        assert!(r.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-12));
    }

    #[test]
    fn newell_normal_of_degenerate_polygon_is_zero() {
        assert_eq!(
            Mesh::newell_normal(&[DVec3::ZERO, DVec3::X, DVec3::X * 2.0]),
            DVec3::ZERO
        );
    }

    #[test]
    fn polygons_found_beside_the_vertices_are_the_ones_found_first() {
        use glam::Vec3;
        // Source normals with no direction take their polygon's, and two material runs.
        let mut odd = quad_pair();
        odd.positions[2].y = 0.3;
        odd.positions[5].x = 0.7;
        odd.normals = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, 1e-300), DVec3::Y];
        for (i, c) in odd.corners.iter_mut().enumerate() {
            c[1] = [0, 2, 2, 1, 2, 2, 0, 2][i];
        }
        odd.groups = vec![
            FaceGroup {
                first_polygon: 0,
                material: None,
            },
            FaceGroup {
                first_polygon: 1,
                material: Some(0),
            },
        ];
        let mut meshes = vec![odd];
        for (name, s) in [("sphere", 40), ("cube", 9), ("torus", 24)] {
            meshes.push(crate::scene::shapes::builtin(name, s).expect("a built-in shape"));
        }
        for (i, m) in meshes.iter().enumerate() {
            assert!(m.has_normals(), "mesh {i}");
            let split: RenderMesh<Vec3> = m.resolve_split(NormalSource::Source, 0);
            let serial: RenderMesh<Vec3> = m.resolve_split(NormalSource::Source, usize::MAX);
            assert_eq!(split.positions, serial.positions, "mesh {i}");
            assert_eq!(split.normals, serial.normals, "mesh {i}");
            let normals = |p: &[Polygon<Vec3>]| {
                p.iter()
                    .map(|p| (p.normal, p.first, p.len))
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                normals(&split.polygons),
                normals(&serial.polygons),
                "mesh {i}"
            );
            assert_eq!(split.triangles, serial.triangles, "mesh {i}");
            assert_eq!(split.triangle_polygon, serial.triangle_polygon, "mesh {i}");
            assert_eq!(split.polygon_vertices, serial.polygon_vertices, "mesh {i}");
            assert_eq!(split.runs, serial.runs, "mesh {i}");
        }
    }

    #[test]
    fn ids_found_while_resolving_are_the_ones_culling_would_find() {
        use glam::Vec3;
        // Positions equal in value at other indices, -0 beside 0, two that differ in f64
        // but not once stored in f32, and a position with two normals (two vertices).
        let tiny = 1e-12;
        let mesh = Mesh {
            positions: vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(-0.0, 0.0, -0.0),
                DVec3::new(1.0 + tiny, 0.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            normals: vec![DVec3::Z, DVec3::X, DVec3::Y],
            corners: vec![
                [0, 0],
                [1, 0],
                [2, 0],
                [3, 1],
                [5, 1],
                [4, 1],
                [6, 2],
                [5, 2],
                [0, 2],
                [4, 0],
            ],
            arities: vec![3, 3, 4],
            ..Mesh::default()
        };
        let mut meshes = vec![mesh];
        for (name, s) in [("sphere", 24), ("cube", 4), ("torus", 12)] {
            meshes.push(crate::scene::shapes::builtin(name, s).expect("a built-in shape"));
        }
        for (i, m) in meshes.iter().enumerate() {
            let drawn: RenderMesh<Vec3> = m.resolve_split(NormalSource::Source, 0);
            let exact: RenderMesh = m.resolve_split(NormalSource::Source, 0);
            assert_eq!(
                drawn.position_ids,
                Some(topology::position_ids(&drawn)),
                "mesh {i}"
            );
            assert_eq!(
                exact.position_ids,
                Some(topology::position_ids(&exact)),
                "mesh {i}"
            );
            let serial: RenderMesh<Vec3> = m.resolve_split(NormalSource::Source, usize::MAX);
            assert_eq!(serial.position_ids, None, "mesh {i}");
        }
        // The f32 mesh merges what f64 keeps apart.
        let (f32_ids, f64_ids) = (
            meshes[0]
                .resolve_split::<Vec3>(NormalSource::Source, 0)
                .position_ids
                .unwrap(),
            meshes[0]
                .resolve_split::<DVec3>(NormalSource::Source, 0)
                .position_ids
                .unwrap(),
        );
        assert!(f32_ids.1 < f64_ids.1, "{f32_ids:?} {f64_ids:?}");
    }

    #[test]
    fn an_f32_resolution_is_the_f64_one_rounded() {
        use glam::Vec3;
        let cancelling = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.1, 0.7, 1e-9)],
            corners: [0, 1, 2, 0, 2, 1, 1, 3, 2, 3, 3, 3]
                .iter()
                .map(|&p| [p, NO_NORMAL])
                .collect(),
            arities: vec![3, 3, 3, 3],
            ..Mesh::default()
        };
        let mut meshes = vec![quad_pair(), cancelling];
        for (name, s) in [("sphere", 7), ("cube", 3), ("torus", 9), ("plane", 2)] {
            meshes.push(crate::scene::shapes::builtin(name, s).expect("a built-in shape"));
        }
        for (i, m) in meshes.iter().enumerate() {
            for source in [NormalSource::Average, NormalSource::Source] {
                if source == NormalSource::Source && !m.has_normals() {
                    continue;
                }
                let exact = m.resolve(source);
                let drawn: RenderMesh<Vec3> = m.resolve_as(source);
                let round = |v: &[DVec3]| v.iter().map(|p| p.as_vec3()).collect::<Vec<_>>();
                let case = format!("mesh {i}, {source:?}");
                assert_eq!(drawn.positions, round(&exact.positions), "{case}");
                assert_eq!(drawn.normals, round(&exact.normals), "{case}");
                let normals = |p: &[Polygon<Vec3>]| p.iter().map(|p| p.normal).collect::<Vec<_>>();
                let exact_normals: Vec<DVec3> = exact.polygons.iter().map(|p| p.normal).collect();
                assert_eq!(normals(&drawn.polygons), round(&exact_normals), "{case}");
                assert_eq!(drawn.triangles, exact.triangles, "{case}");
                assert_eq!(drawn.triangle_polygon, exact.triangle_polygon, "{case}");
                assert_eq!(drawn.polygon_vertices, exact.polygon_vertices, "{case}");
                assert_eq!(drawn.runs, exact.runs, "{case}");
            }
        }
    }
}
