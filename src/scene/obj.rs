//! Wavefront OBJ files through tobj, keeping polygons whole.

use super::mesh::{Mesh, NO_NORMAL};
use super::validate::MAX_COORD;
use crate::{Error, Result};
use glam::DVec3;
use std::path::Path;

/// The largest OBJ file sheen reads. tobj keeps the whole file's numbers in memory and the
/// mesh and its triangles take a few times that again, so the bound keeps a stray multi-GB
/// file from exhausting memory; 512 MiB is about 20 million triangles.
pub const MAX_OBJ_BYTES: u64 = 512 << 20;

/// Loads every object and group of the file into one mesh.
pub fn load(path: &Path) -> Result<Mesh> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > MAX_OBJ_BYTES {
        return Err(Error::Obj {
            path: path.to_path_buf(),
            message: format!(
                "{len} bytes is larger than the {} MiB sheen reads; decimate or split the mesh",
                MAX_OBJ_BYTES >> 20
            ),
        });
    }
    let mut reader = std::io::BufReader::new(file);
    parse(&mut reader, path)
}

/// Parses OBJ text from `reader`; `path` names it in errors.
pub fn parse(reader: &mut impl std::io::BufRead, path: &Path) -> Result<Mesh> {
    let fail = |message: String| Error::Obj {
        path: path.to_path_buf(),
        message,
    };
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ..Default::default()
    };
    // Materials are not part of sheen's model; a missing .mtl must not fail the mesh.
    let (models, _materials) =
        tobj::load_obj_buf(reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| fail(format!("not a usable OBJ file ({e})")))?;
    let mut mesh = Mesh::default();
    let mut any_without_normals = false;
    for model in &models {
        let m = &model.mesh;
        let base_p = mesh.positions.len() as u32;
        let base_n = mesh.normals.len() as u32;
        for p in m.positions.chunks_exact(3) {
            let v = DVec3::new(p[0], p[1], p[2]);
            if !v.is_finite() {
                return Err(fail(format!(
                    "vertex {} has a non-finite coordinate {:?}",
                    mesh.positions.len() + 1,
                    [p[0], p[1], p[2]]
                )));
            }
            if v.abs().max_element() > MAX_COORD {
                return Err(fail(format!(
                    "vertex {} has a coordinate beyond ±{MAX_COORD:e}: {:?}",
                    mesh.positions.len() + 1,
                    [p[0], p[1], p[2]]
                )));
            }
            mesh.positions.push(v);
        }
        for n in m.normals.chunks_exact(3) {
            let v = DVec3::new(n[0], n[1], n[2]);
            if !v.is_finite() {
                return Err(fail(format!(
                    "normal {} has a non-finite component",
                    mesh.normals.len() + 1
                )));
            }
            mesh.normals.push(v);
        }
        let has_normals = m.normal_indices.len() == m.indices.len() && !m.indices.is_empty();
        any_without_normals |= !has_normals;
        let arities: Vec<u32> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.clone()
        };
        let mut at = 0usize;
        for &n in &arities {
            if n < 3 {
                return Err(fail(format!(
                    "face {} has {n} vertices; a polygon needs at least 3",
                    mesh.arities.len() + 1
                )));
            }
            for k in at..at + n as usize {
                let p = *m
                    .indices
                    .get(k)
                    .ok_or_else(|| fail("face list is truncated".into()))?;
                let nrm = if has_normals {
                    base_n + m.normal_indices[k]
                } else {
                    NO_NORMAL
                };
                mesh.corners.push([base_p + p, nrm]);
            }
            mesh.arities.push(n);
            at += n as usize;
        }
    }
    if mesh.arities.is_empty() {
        return Err(fail("has no faces".into()));
    }
    let np = mesh.positions.len() as u32;
    let nn = mesh.normals.len() as u32;
    if let Some(c) = mesh
        .corners
        .iter()
        .find(|c| c[0] >= np || (c[1] != NO_NORMAL && c[1] >= nn))
    {
        return Err(fail(format!(
            "a face refers to vertex {} or normal {} beyond the {np} vertices and {nn} normals",
            c[0] + 1,
            c[1].wrapping_add(1)
        )));
    }
    if any_without_normals {
        for c in &mut mesh.corners {
            c[1] = NO_NORMAL;
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<Mesh> {
        parse(&mut s.as_bytes(), Path::new("m.obj"))
    }

    #[test]
    fn quads_keep_their_arity() {
        let m = parse_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(m.arities, vec![4]);
        assert!(!m.has_normals());
    }

    #[test]
    fn normals_follow_their_own_indices() {
        let m = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").unwrap();
        assert!(m.has_normals());
        assert_eq!(m.corners, vec![[0, 0], [1, 0], [2, 0]]);
    }

    #[test]
    fn bad_files_name_the_file() {
        for bad in [
            "v 0 0 0\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nf 1 2\n",
            "v 0 0 0\nv 2e15 0 0\nv 0 1 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn inf 0 0\nf 1//1 2//1 3//1\n",
            "\u{0}\u{7f}garbage\nf x y z\n",
        ] {
            let e = parse_str(bad).unwrap_err().to_string();
            assert!(e.starts_with("m.obj: "), "{bad:?} -> {e}");
        }
    }
}
