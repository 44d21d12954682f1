//! Polygon meshes, and their resolution into the triangles both renderers draw.
//!
//! A [`Mesh`] keeps polygons whole (an OBJ quad stays one polygon) with separate position
//! and normal indices, as OBJ files have them. [`Mesh::resolve`] picks the vertex normals the
//! object asks for and fans each polygon into triangles `(v0, vi, vi+1)`; flat shading keeps
//! the polygon list beside the triangles.

use super::{shapes, Normals, Object, Scene};
use crate::{Error, Result};
use glam::DVec3;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Marks a corner without a source normal.
pub const NO_NORMAL: u32 = u32::MAX;

/// Polygons with positions and (optional) source normals, indexed separately.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions, object space.
    pub positions: Vec<DVec3>,
    /// Source normals (analytic or from the file), object space; may be empty.
    pub normals: Vec<DVec3>,
    /// Per polygon corner: `[position index, normal index or NO_NORMAL]`.
    pub corners: Vec<[u32; 2]>,
    /// Corners per polygon, in order.
    pub arities: Vec<u32>,
}

/// Which source the vertex normals of a resolved mesh came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSource {
    /// The mesh's own normals (OBJ `vn` or a built-in's exact normals).
    Source,
    /// The seed's average of polygon normals.
    Average,
}

/// One polygon of a resolved mesh.
#[derive(Clone, Copy, Debug)]
pub struct Polygon {
    /// Mean of the corner positions, object space.
    pub centroid: DVec3,
    /// Geometric unit normal (Newell's method; counter-clockwise is the front); zero for a
    /// polygon without area.
    pub normal: DVec3,
    /// First corner in [`RenderMesh::polygon_vertices`].
    pub first: u32,
    /// Number of corners.
    pub len: u32,
}

/// Triangles ready to draw, with one normal per vertex.
#[derive(Clone, Debug, Default)]
pub struct RenderMesh {
    /// Vertex positions, object space.
    pub positions: Vec<DVec3>,
    /// Unit vertex normals, object space.
    pub normals: Vec<DVec3>,
    /// Triangles as vertex indices, fanned from each polygon's first corner.
    pub triangles: Vec<[u32; 3]>,
    /// The polygon each triangle belongs to.
    pub triangle_polygon: Vec<u32>,
    /// Whole polygons, for flat shading.
    pub polygons: Vec<Polygon>,
    /// Vertex indices of every polygon's corners, in order.
    pub polygon_vertices: Vec<u32>,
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

    /// Chooses vertex normals (`source` or `average`) and fans polygons into triangles.
    pub fn resolve(&self, normals: NormalSource) -> RenderMesh {
        let mut out = RenderMesh::default();
        let mut offsets = Vec::with_capacity(self.arities.len());
        let mut at = 0usize;
        for &n in &self.arities {
            offsets.push(at);
            at += n as usize;
        }
        // Polygon normals first: the average rule needs all of them.
        let poly_normals: Vec<DVec3> = self
            .arities
            .iter()
            .zip(&offsets)
            .map(|(&n, &o)| {
                let corners = &self.corners[o..o + n as usize];
                newell(corners.len(), |i| self.positions[corners[i][0] as usize])
            })
            .collect();
        let averaged = match normals {
            NormalSource::Average => Some(self.average_normals(&poly_normals, &offsets)),
            NormalSource::Source => None,
        };
        let mut vertex_of = VertexTable::new(self.positions.len());
        for (p, (&n, &o)) in self.arities.iter().zip(&offsets).enumerate() {
            let first = out.polygon_vertices.len() as u32;
            let mut centroid = DVec3::ZERO;
            for corner in &self.corners[o..o + n as usize] {
                let key = match normals {
                    NormalSource::Average => [corner[0], NO_NORMAL],
                    NormalSource::Source => *corner,
                };
                let v = vertex_of.get_or_insert(key, || {
                    let pos = self.positions[corner[0] as usize];
                    let nrm = match &averaged {
                        Some(avg) => avg[corner[0] as usize],
                        None => self.normals[corner[1] as usize]
                            .try_normalize()
                            .unwrap_or(poly_normals[p]),
                    };
                    out.positions.push(pos);
                    out.normals.push(nrm);
                    (out.positions.len() - 1) as u32
                });
                centroid += self.positions[corner[0] as usize];
                out.polygon_vertices.push(v);
            }
            let verts = &out.polygon_vertices[first as usize..];
            for i in 1..verts.len().saturating_sub(1) {
                out.triangles.push([verts[0], verts[i], verts[i + 1]]);
                out.triangle_polygon.push(p as u32);
            }
            out.polygons.push(Polygon {
                centroid: centroid / f64::from(n),
                normal: poly_normals[p],
                first,
                len: n,
            });
        }
        out
    }

    /// The seed's rule: the normalised sum of the unit normals of all polygons sharing a
    /// vertex. Where that sum vanishes (polygons facing opposite ways cancel), the vertex
    /// takes the normal of the first polygon that has one, so it still faces somewhere.
    fn average_normals(&self, poly_normals: &[DVec3], offsets: &[usize]) -> Vec<DVec3> {
        let mut sum = vec![DVec3::ZERO; self.positions.len()];
        let mut first = vec![DVec3::ZERO; self.positions.len()];
        for (p, (&n, &o)) in self.arities.iter().zip(offsets).enumerate() {
            for c in &self.corners[o..o + n as usize] {
                let i = c[0] as usize;
                sum[i] += poly_normals[p];
                if first[i] == DVec3::ZERO {
                    first[i] = poly_normals[p];
                }
            }
        }
        sum.iter()
            .zip(&first)
            .map(|(s, f)| if s.length() > 1e-9 { s.normalize() } else { *f })
            .collect()
    }

    /// Whether every corner has a source normal.
    pub fn has_normals(&self) -> bool {
        !self.corners.is_empty() && self.corners.iter().all(|c| c[1] != NO_NORMAL)
    }
}

impl RenderMesh {
    /// Number of triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// Loads or tessellates object `index` of `scene` and resolves its normals.
pub fn load_object_mesh(scene: &Scene, index: usize, object: &Object) -> Result<RenderMesh> {
    let key = |k: &str| format!("object[{index}].{k}");
    let (mesh, builtin) = match shapes::builtin(&object.mesh, object.subdivisions) {
        Some(m) => (m, true),
        None => {
            let path = scene.base_dir.join(&object.mesh);
            if !path.exists() && !object.mesh.to_ascii_lowercase().ends_with(".obj") {
                return Err(Error::scene(
                    scene.file.clone(),
                    format!(
                        "{}: {:?} is neither a built-in shape ({}) nor an .obj file",
                        key("mesh"),
                        object.mesh,
                        shapes::NAMES.join(", ")
                    ),
                ));
            }
            (super::obj::load(&path)?, false)
        }
    };
    let source = match object.normals {
        Normals::Auto => {
            if mesh.has_normals() {
                NormalSource::Source
            } else {
                NormalSource::Average
            }
        }
        Normals::File => {
            if builtin {
                return Err(Error::scene(
                    scene.file.clone(),
                    format!(
                        "{}: \"file\" needs an OBJ mesh, not the built-in \"{}\"",
                        key("normals"),
                        object.mesh
                    ),
                ));
            }
            if !mesh.has_normals() {
                return Err(Error::scene(
                    scene.file.clone(),
                    format!(
                        "{}: \"file\" but {} has no vn normals on every face",
                        key("normals"),
                        object.mesh
                    ),
                ));
            }
            NormalSource::Source
        }
        Normals::Analytic => {
            if !builtin {
                return Err(Error::scene(
                    scene.file.clone(),
                    format!(
                        "{}: \"analytic\" needs a built-in shape, not {}",
                        key("normals"),
                        object.mesh
                    ),
                ));
            }
            NormalSource::Source
        }
        Normals::Average => NormalSource::Average,
    };
    Ok(mesh.resolve(source))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(r.polygons[0].centroid, DVec3::new(-0.5, 0.0, 0.5));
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
}
