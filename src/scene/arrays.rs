//! Meshes from indexed arrays: what numpy, trimesh and an engine's vertex buffers hold.
//!
//! The arrays are checked as a file is: every position finite, every index in range, one
//! normal per position where normals are given. A bad value is named by the argument and
//! its first bad index (`faces[7][2]`), since an array has no lines to point at.

use super::mesh::{Mesh, NO_NORMAL};
use crate::{Error, Result};
use glam::DVec3;

impl Mesh {
    /// The same mesh with texture coordinates, one `(u, v)` per position (`v` up, as OBJ's
    /// `vt`; [Textures](../../docs/textures.md)): what a material's maps are sampled at.
    /// Every value must be finite and there must be one per position.
    pub fn with_uvs(mut self, uvs: &[[f64; 2]]) -> Result<Mesh> {
        if uvs.len() != self.positions.len() {
            return Err(Error::Value(format!(
                "uvs: {} rows for {} vertices; expected one per vertex",
                uvs.len(),
                self.positions.len()
            )));
        }
        if let Some(i) = uvs.iter().position(|t| !t.iter().all(|c| c.is_finite())) {
            return Err(Error::Value(format!(
                "uvs[{i}]: {:?} is not finite",
                uvs[i]
            )));
        }
        self.uvs = uvs.iter().map(|t| glam::DVec2::from(*t)).collect();
        self.corner_uvs = self.corners.iter().map(|c| c[0]).collect();
        Ok(self)
    }

    /// A mesh of `positions` and polygons of `arity` corners each (3 for triangles, 4 for
    /// quads): `faces` holds `arity` position indices per polygon, counter-clockwise seen
    /// from the front. `normals`, where given, holds one per position (per-vertex normals,
    /// as trimesh's `vertex_normals`), used with `normals = "auto"` or `"file"`; without
    /// them the renderers average the polygons' normals as for any mesh without normals.
    pub fn from_arrays(
        positions: &[[f64; 3]],
        faces: &[u32],
        arity: usize,
        normals: Option<&[[f64; 3]]>,
    ) -> Result<Mesh> {
        let bad = |m: String| Err(Error::Value(m));
        if arity < 3 {
            return bad(format!(
                "faces: polygons of {arity} corners; a face needs at least 3"
            ));
        }
        if faces.is_empty() || faces.len() % arity != 0 {
            return bad(format!(
                "faces: {} indices are not a whole number of {arity}-corner faces, or none",
                faces.len()
            ));
        }
        if let Some(i) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return bad(format!("vertices[{i}]: {:?} is not finite", positions[i]));
        }
        if let Some(k) = faces.iter().position(|&v| v as usize >= positions.len()) {
            return bad(format!(
                "faces[{}][{}]: index {} is out of range ({} vertices)",
                k / arity,
                k % arity,
                faces[k],
                positions.len()
            ));
        }
        if let Some(n) = normals {
            if n.len() != positions.len() {
                return bad(format!(
                    "normals: {} rows for {} vertices; give one normal per vertex",
                    n.len(),
                    positions.len()
                ));
            }
            if let Some(i) = n
                .iter()
                .position(|v| !(v.iter().all(|c| c.is_finite()) && DVec3::from(*v).length() > 0.0))
            {
                return bad(format!(
                    "normals[{i}]: {:?} is not a finite, non-zero vector",
                    n[i]
                ));
            }
        }
        let normal_of = |v: u32| if normals.is_some() { v } else { NO_NORMAL };
        Ok(Mesh {
            positions: positions.iter().map(|p| DVec3::from(*p)).collect(),
            normals: normals
                .map(|n| n.iter().map(|v| DVec3::from(*v).normalize()).collect())
                .unwrap_or_default(),
            corners: faces.iter().map(|&v| [v, normal_of(v)]).collect(),
            arities: vec![arity as u32; faces.len() / arity],
            materials: Vec::new(),
            groups: Vec::new(),
            uvs: Vec::new(),
            corner_uvs: Vec::new(),
        })
    }

    /// The polygons fanned into triangles `(v0, vi, vi+1)` as the renderers fan them, as
    /// position indices: with [`Mesh::positions`], the arrays another renderer needs to
    /// draw the same triangles.
    pub fn fan_triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        let mut first = 0usize;
        for &n in &self.arities {
            let c = &self.corners[first..first + n as usize];
            for i in 1..c.len().saturating_sub(1) {
                out.push([c[0][0], c[i][0], c[i + 1][0]]);
            }
            first += n as usize;
        }
        out
    }

    /// The bytes its vertex and polygon arrays hold: what a cache that keeps a mesh alive
    /// counts against its bound.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.positions.as_slice())
            + size_of_val(self.normals.as_slice())
            + size_of_val(self.corners.as_slice())
            + size_of_val(self.arities.as_slice())
            + size_of_val(self.groups.as_slice())
            + size_of_val(self.uvs.as_slice())
            + size_of_val(self.corner_uvs.as_slice())
    }

    /// Continues FNV-1a hash `h` over the mesh's positions, normals and polygons (and its
    /// texture coordinates, where it has them: a mesh without hashes as it did before they
    /// existed), for [`super::Scene::content_hash`].
    pub fn content_hash(&self, mut h: u64) -> u64 {
        let bytes = |v: &[DVec3]| -> Vec<u8> {
            v.iter()
                .flat_map(|p| p.to_array())
                .flat_map(f64::to_le_bytes)
                .collect()
        };
        h = super::fnv1a(&bytes(&self.positions), h);
        h = super::fnv1a(&bytes(&self.normals), h);
        let ints: Vec<u8> = self
            .corners
            .iter()
            .flatten()
            .chain(&self.arities)
            .flat_map(|v| v.to_le_bytes())
            .collect();
        h = super::fnv1a(&ints, h);
        if !self.uvs.is_empty() {
            let uvs: Vec<u8> = self
                .uvs
                .iter()
                .flat_map(|t| t.to_array())
                .flat_map(f64::to_le_bytes)
                .chain(self.corner_uvs.iter().flat_map(|v| v.to_le_bytes()))
                .collect();
            h = super::fnv1a(&uvs, h);
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];

    fn err(r: Result<Mesh>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn triangles_and_quads_keep_their_polygons() {
        let quad = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3], 4, None).unwrap();
        assert_eq!(quad.arities, vec![4]);
        assert!(quad.corners.iter().all(|c| c[1] == NO_NORMAL));
        let tris = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 0, 2, 3], 3, None).unwrap();
        assert_eq!((tris.arities.len(), tris.polygon_count()), (2, 2));
        // Normals are per vertex: the corner's normal index is its position index.
        let n = [[0.0, 0.0, 2.0]; 4];
        let lit = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3], 4, Some(&n)).unwrap();
        assert_eq!(lit.corners[2], [2, 2]);
        assert_eq!(lit.normals[0], DVec3::Z, "normals are normalized");
        assert!(lit.has_normals() && !tris.has_normals());
    }

    #[test]
    fn bad_arrays_name_the_argument_and_the_first_bad_index() {
        let e = err(Mesh::from_arrays(&SQUARE, &[0, 1, 2, 0, 2, 4], 3, None));
        assert_eq!(e, "faces[1][2]: index 4 is out of range (4 vertices)");
        let mut p = SQUARE;
        p[2][1] = f64::NAN;
        let e = err(Mesh::from_arrays(&p, &[0, 1, 2], 3, None));
        assert!(e.starts_with("vertices[2]: "), "{e}");
        let e = err(Mesh::from_arrays(
            &SQUARE,
            &[0, 1, 2],
            3,
            Some(&[[0.0, 0.0, 1.0]; 3]),
        ));
        assert!(e.starts_with("normals: 3 rows for 4 vertices"), "{e}");
        let mut n = [[0.0, 0.0, 1.0]; 4];
        n[3] = [0.0; 3];
        let e = err(Mesh::from_arrays(&SQUARE, &[0, 1, 2], 3, Some(&n)));
        assert!(e.starts_with("normals[3]: "), "{e}");
        let e = err(Mesh::from_arrays(&SQUARE, &[], 3, None));
        assert!(e.starts_with("faces: 0 indices"), "{e}");
        let e = err(Mesh::from_arrays(&SQUARE, &[0, 1], 2, None));
        assert!(e.starts_with("faces: polygons of 2 corners"), "{e}");
    }

    #[test]
    fn fans_are_the_renderers_fans() {
        let quad = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3, 0, 2, 3], 4, None);
        assert!(quad.is_err(), "7 indices are not whole quads");
        let m = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3], 4, None).unwrap();
        assert_eq!(m.fan_triangles(), vec![[0, 1, 2], [0, 2, 3]]);
        let r = m.resolve(crate::scene::NormalSource::Average);
        assert_eq!(r.triangle_count(), m.fan_triangles().len());
    }

    #[test]
    fn the_hash_follows_the_contents() {
        let a = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3], 4, None).unwrap();
        let mut moved = SQUARE;
        moved[1][0] = 1.5;
        let b = Mesh::from_arrays(&moved, &[0, 1, 2, 3], 4, None).unwrap();
        let h = crate::scene::FNV_OFFSET;
        assert_eq!(a.content_hash(h), a.clone().content_hash(h));
        assert_ne!(a.content_hash(h), b.content_hash(h));
        // Texture coordinates count, where there are any.
        let mut textured = a.clone();
        textured.uvs = vec![glam::DVec2::ZERO, glam::DVec2::X];
        textured.corner_uvs = vec![0, 1, 1, 0];
        let mut other = textured.clone();
        other.corner_uvs[2] = 0;
        let hashes = [&a, &textured, &other].map(|m| m.content_hash(h));
        assert!(
            hashes[0] != hashes[1] && hashes[1] != hashes[2],
            "{hashes:?}"
        );
        assert!(textured.heap_bytes() > a.heap_bytes());
    }

    #[test]
    fn texture_coordinates_go_with_their_vertices_and_bad_ones_are_named() {
        let quad = Mesh::from_arrays(&SQUARE, &[0, 1, 2, 3], 4, None).unwrap();
        let uvs = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let m = quad.clone().with_uvs(&uvs).unwrap();
        assert_eq!(m.corner_uvs, [0, 1, 2, 3]);
        assert_eq!(m.uvs[2], glam::DVec2::ONE);
        let h = crate::scene::FNV_OFFSET;
        assert_ne!(m.content_hash(h), quad.content_hash(h));
        let e = err(quad.clone().with_uvs(&uvs[..3]));
        assert!(e.contains("uvs: 3 rows for 4 vertices"), "{e}");
        let e = err(quad.with_uvs(&[[0.0, 0.0], [1.0, f64::NAN], [1.0, 1.0], [0.0, 1.0]]));
        assert!(e.starts_with("uvs[1]:"), "{e}");
    }
}
