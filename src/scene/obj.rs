//! Wavefront OBJ files through tobj, keeping polygons whole, with their MTL materials.
//!
//! tobj reads the geometry. `mtllib` and `usemtl` lines are taken out of its input by a
//! line-counting reader (`lines.rs`) and resolved here, so that materials never split the
//! mesh (a vertex shared by two materials stays one vertex, and averaged normals do not
//! change with the materials) and every missing library or unknown name has its line.

use super::lines::{Counted, Line};
use super::mesh::{FaceGroup, Mesh, NO_NORMAL};
use super::mtl::{self, FileMaterial};
use super::validate::MAX_COORD;
use super::Materials;
use crate::{Error, Result};
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;

/// The largest OBJ (or PLY) file sheen reads. tobj keeps the whole file's numbers in memory
/// and the mesh and its triangles take a few times that again, so the bound keeps a stray
/// multi-GB file from exhausting memory; 512 MiB is about 20 million triangles.
pub const MAX_OBJ_BYTES: u64 = 512 << 20;

/// What the file says about materials, before any library is read.
#[derive(Clone, Debug, Default)]
pub(super) struct MaterialRefs {
    /// `mtllib` lines: line number and the rest of the line.
    pub libraries: Vec<(usize, String)>,
    /// `usemtl` lines: line number, material name, first polygon under it.
    pub uses: Vec<(usize, String, u32)>,
}

/// A mesh with its materials resolved, and what the user should hear about them.
#[derive(Clone, Debug, Default)]
pub(super) struct Loaded {
    pub mesh: Mesh,
    /// Missing libraries and unknown names that `materials = "auto"` let through.
    pub warnings: Vec<String>,
    /// Values sheen changed or ignored (for `--explain` and the report).
    pub notes: Vec<String>,
}

/// Opens `path` after checking its size against [`MAX_OBJ_BYTES`].
pub(super) fn open_bounded(path: &Path) -> Result<std::fs::File> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > MAX_OBJ_BYTES {
        return Err(Error::mesh(
            path,
            None,
            format!(
                "{len} bytes is larger than the {} MiB sheen reads; decimate or split the mesh",
                MAX_OBJ_BYTES >> 20
            ),
        ));
    }
    Ok(file)
}

/// Loads every object and group of the file into one mesh, with its materials as `mode`
/// asks.
pub(super) fn load_with_materials(path: &Path, mode: Materials) -> Result<Loaded> {
    let mut reader = std::io::BufReader::new(open_bounded(path)?);
    let (mut mesh, refs) = parse_with_refs(&mut reader, path)?;
    if mode == Materials::Scene {
        return Ok(Loaded {
            mesh,
            ..Loaded::default()
        });
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut out = Loaded::default();
    resolve_materials(&mut mesh, &refs, path, mode, &mut out, |file| {
        mtl::load(&dir.join(file))
    })?;
    out.mesh = mesh;
    Ok(out)
}

/// The library files of one `mtllib` line: the whole rest of the line if that names a file
/// beside the OBJ (names may hold spaces), else each word (the spec's list of names).
fn library_names(dir: &Path, rest: &str) -> Vec<String> {
    if dir.join(rest).is_file() || !rest.contains(char::is_whitespace) {
        vec![rest.to_string()]
    } else {
        rest.split_whitespace().map(str::to_string).collect()
    }
}

/// Reads the libraries of `refs` with `read` and gives `mesh` its face groups.
pub(super) fn resolve_materials(
    mesh: &mut Mesh,
    refs: &MaterialRefs,
    path: &Path,
    mode: Materials,
    out: &mut Loaded,
    read: impl Fn(&str) -> Result<Vec<FileMaterial>>,
) -> Result<()> {
    let strict = mode == Materials::File;
    let here = |line: usize| format!("{}:{line}", path.display());
    if strict && refs.libraries.is_empty() {
        return Err(Error::mesh(
            path,
            None,
            "names no mtllib, and `materials = \"file\"` asks for its materials",
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut library: Vec<FileMaterial> = Vec::new();
    let mut read_names: Vec<String> = Vec::new();
    // Names a missing library would have defined are covered by its warning.
    let mut missing_library = false;
    for (line, rest) in &refs.libraries {
        for name in library_names(dir, rest) {
            match read(&name) {
                Ok(materials) => {
                    read_names.push(name);
                    for m in materials {
                        if !library.iter().any(|l| l.name == m.name) {
                            library.push(m);
                        }
                    }
                }
                Err(Error::Io { path: p, error }) => {
                    let message = format!("mtllib {name:?}: cannot read {} ({error})", p.display());
                    if strict {
                        return Err(Error::mesh(path, Some(*line), message));
                    }
                    out.warnings.push(format!(
                        "{}: {message}; faces under its materials use the object's material",
                        here(*line)
                    ));
                    missing_library = true;
                }
                Err(e) => return Err(e),
            }
        }
    }
    let mut used: Vec<FileMaterial> = Vec::new();
    let mut index_of: HashMap<&str, u32> = HashMap::new();
    let mut unknown: Vec<&str> = Vec::new();
    let mut groups: Vec<FaceGroup> = Vec::new();
    for (line, name, first) in &refs.uses {
        let material = match index_of.get(name.as_str()) {
            Some(&i) => Some(i),
            None => match library.iter().find(|m| m.name == *name) {
                Some(m) => {
                    let i = used.len() as u32;
                    used.push(m.clone());
                    index_of.insert(name, i);
                    Some(i)
                }
                None => {
                    let message = format!(
                        "usemtl {name:?}: no such material in {}",
                        if read_names.is_empty() {
                            "any library read".to_string()
                        } else {
                            read_names.join(", ")
                        }
                    );
                    if strict {
                        return Err(Error::mesh(path, Some(*line), message));
                    }
                    if !missing_library && !unknown.contains(&name.as_str()) {
                        unknown.push(name);
                        out.warnings.push(format!(
                            "{}: {message}; its faces use the object's material",
                            here(*line)
                        ));
                    }
                    None
                }
            },
        };
        // A later group starting at the same polygon replaces an empty one.
        if groups.last().is_some_and(|g| g.first_polygon == *first) {
            groups.pop();
        }
        if groups.last().is_none_or(|g| g.material != material) {
            groups.push(FaceGroup {
                first_polygon: *first,
                material,
            });
        }
    }
    groups.retain(|g| (g.first_polygon as usize) < mesh.polygon_count());
    if groups.iter().all(|g| g.material.is_none()) {
        groups.clear();
    } else if groups.first().is_some_and(|g| g.first_polygon > 0) {
        groups.insert(
            0,
            FaceGroup {
                first_polygon: 0,
                material: None,
            },
        );
    }
    for m in &used {
        out.notes.extend(m.notes.iter().cloned());
        if !m.ignored.is_empty() {
            out.notes.push(format!(
                "material {:?}: ignored (outside the classic model): {}",
                m.name,
                m.ignored.join(", ")
            ));
        }
    }
    mesh.materials = used;
    mesh.groups = groups;
    Ok(())
}

/// Parses OBJ text from `reader`, ignoring materials; `path` names it in errors.
pub fn parse(reader: &mut impl std::io::BufRead, path: &Path) -> Result<Mesh> {
    parse_with_refs(reader, path).map(|(mesh, _)| mesh)
}

/// The rest of a line after its first word (`mtllib`, `usemtl`), trimmed.
fn rest_of(text: &str, keyword: &str) -> String {
    text.trim_start()[keyword.len()..].trim().to_string()
}

/// Parses OBJ text and notes its `mtllib` and `usemtl` lines.
pub(super) fn parse_with_refs(
    reader: &mut impl std::io::BufRead,
    path: &Path,
) -> Result<(Mesh, MaterialRefs)> {
    let fail = |message: String| Error::mesh(path, None, message);
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ..Default::default()
    };
    let mut refs = MaterialRefs::default();
    // Polygons so far: tobj keeps every `f` (or `l`) line of three or more corners, in file
    // order, and drops shorter ones.
    let mut polygons = 0u32;
    let mut lines = Counted::new(reader, |line: &mut Line<'_>| {
        // Most lines are `v`, `vn` or `vt`: their first byte tells them from the keywords
        // below without splitting them into words.
        let first = line.text.bytes().find(|&b| !is_space(b));
        if first.is_some_and(|b| b.is_ascii() && !matches!(b, b'f' | b'l' | b'm' | b'u')) {
            return Ok(());
        }
        let mut words = line.text.split_whitespace();
        match words.next() {
            Some("f" | "l") if words.nth(2).is_some() => {
                polygons = polygons.saturating_add(1);
            }
            Some("mtllib") => {
                refs.libraries
                    .push((line.number, rest_of(line.text, "mtllib")));
                *line.replace = Some("\n".into());
            }
            Some("usemtl") => {
                let name = rest_of(line.text, "usemtl");
                // A nameless usemtl goes on to tobj, which refuses it.
                if !name.is_empty() {
                    refs.uses.push((line.number, name, polygons));
                    *line.replace = Some("\n".into());
                }
            }
            _ => {}
        }
        Ok(())
    });
    // tobj never sees an mtllib line, so its material loader is never called.
    let loaded = tobj::load_obj_buf(&mut lines, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    });
    let stopped_at = lines.line();
    drop(lines);
    let (models, _materials) = loaded.map_err(|e| {
        Error::mesh(
            path,
            Some(stopped_at),
            format!("not a usable OBJ file ({e})"),
        )
    })?;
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
    Ok((mesh, refs))
}

/// Whether `b` is an ASCII character that `split_whitespace` (tobj's splitting) skips:
/// `u8::is_ascii_whitespace` leaves out the vertical tab.
fn is_space(b: u8) -> bool {
    b == b' ' || (b'\t'..=b'\r').contains(&b)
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

    fn with_materials(obj: &str, mtl: &str, mode: Materials) -> Result<Loaded> {
        let path = Path::new("m.obj");
        let (mut mesh, refs) = parse_with_refs(&mut obj.as_bytes(), path)?;
        let mut out = Loaded::default();
        resolve_materials(&mut mesh, &refs, path, mode, &mut out, |name| {
            if name == "m.mtl" {
                mtl::parse(&mut mtl.as_bytes(), Path::new("m.mtl"))
            } else {
                Err(Error::io(
                    name,
                    std::io::Error::from(std::io::ErrorKind::NotFound),
                ))
            }
        })?;
        out.mesh = mesh;
        Ok(out)
    }

    const TWO_MATERIALS: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
        f 1 2 3\nusemtl red\nf 1 3 4\nf 1 2 4\nusemtl nope\nf 2 3 4\nusemtl blue\nf 1 2 3\n";
    const LIBRARY: &str = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n";

    #[test]
    fn usemtl_runs_become_face_groups_without_splitting_the_mesh() {
        let l = with_materials(TWO_MATERIALS, LIBRARY, Materials::Auto).unwrap();
        let m = &l.mesh;
        // Four positions, shared by every material: materials do not split the mesh.
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.arities.len(), 5);
        let names: Vec<&str> = m.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["red", "blue"]);
        let g: Vec<(u32, Option<u32>)> = m
            .groups
            .iter()
            .map(|g| (g.first_polygon, g.material))
            .collect();
        assert_eq!(g, [(0, None), (1, Some(0)), (3, None), (4, Some(1))]);
        assert_eq!(l.warnings.len(), 1);
        assert!(
            l.warnings[0].starts_with("m.obj:10: usemtl \"nope\""),
            "{:?}",
            l.warnings
        );
        // The same file without its materials is the same geometry.
        let plain = parse(&mut TWO_MATERIALS.as_bytes(), Path::new("m.obj")).unwrap();
        assert_eq!(plain.corners, m.corners);
        assert!(plain.groups.is_empty());
    }

    #[test]
    fn file_mode_refuses_what_auto_warns_of() {
        let e = with_materials(TWO_MATERIALS, LIBRARY, Materials::File).unwrap_err();
        assert!(
            e.to_string().starts_with("m.obj:10: usemtl \"nope\""),
            "{e}"
        );
        let missing = TWO_MATERIALS.replace("mtllib m.mtl", "mtllib gone.mtl");
        let l = with_materials(&missing, LIBRARY, Materials::Auto).unwrap();
        assert!(
            l.warnings[0].starts_with("m.obj:1: mtllib \"gone.mtl\""),
            "{:?}",
            l.warnings
        );
        assert!(l.mesh.groups.is_empty());
        let e = with_materials(&missing, LIBRARY, Materials::File).unwrap_err();
        assert!(
            e.to_string().starts_with("m.obj:1: mtllib \"gone.mtl\""),
            "{e}"
        );
        // A bad library is an error in either mode.
        let e = with_materials(TWO_MATERIALS, "newmtl red\nKd 1 0\n", Materials::Auto).unwrap_err();
        assert!(e.to_string().starts_with("m.mtl:2: "), "{e}");
    }

    #[test]
    fn usemtl_counts_faces_however_their_lines_begin() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\u{b}f 1 2 3\n\u{a0}f 1 2 3\n  l 1 2 3\n\
            vn 0 0 1\nusemtl red\nf 1 2 3\n";
        let (mesh, refs) = parse_with_refs(&mut obj.as_bytes(), Path::new("m.obj")).unwrap();
        assert_eq!(mesh.arities.len(), 4);
        assert_eq!(refs.uses, [(8, "red".to_string(), 3)]);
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
            assert!(e.starts_with("m.obj:"), "{bad:?} -> {e}");
        }
    }
}
