//! An object's mesh, from its `mesh` key to the triangles both renderers draw: a mesh the
//! scene holds in memory ([`Scene::meshes`]), a built-in shape (`shapes`), an OBJ file
//! (`obj`, with its MTL materials) or a PLY file (`ply`), chosen by the name's extension, then resolved (`Mesh::resolve_as`) with the normals and
//! materials the object asks for.
//!
//! This is the one module that knows every mesh source: `mesh` knows none of them, and each
//! reader builds its `Mesh` through `mesh`'s types alone.

use super::mesh::{NormalSource, Point, RenderMesh};
use super::{obj, ply, shapes, Materials, Normals, Object, Scene};
use crate::{Error, Result};
use glam::DVec3;

/// A loaded object mesh and what loading it found.
#[derive(Clone, Debug, Default)]
pub struct LoadedMesh<P = DVec3> {
    /// The resolved mesh.
    pub mesh: RenderMesh<P>,
    /// Things let through that the user should hear of: one line each.
    pub warnings: Vec<String>,
    /// What was changed or ignored (clamped values, MTL keys outside the model), for
    /// `--explain` and the report.
    pub notes: Vec<String>,
    /// The files it was read from: a mesh file and the MTL libraries it names (missing
    /// ones too), none for a built-in or in-memory mesh. The maps its materials name are
    /// the textures' own ([`super::Texture::path`]).
    pub files: Vec<std::path::PathBuf>,
}

/// The mesh formats a path may name, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
}

fn format_of(mesh: &str) -> Option<Format> {
    let lower = mesh.to_ascii_lowercase();
    if lower.ends_with(".ply") {
        Some(Format::Ply)
    } else if lower.ends_with(".obj") {
        Some(Format::Obj)
    } else {
        None
    }
}

/// Loads or tessellates object `index` of `scene`, resolves its normals and its materials,
/// storing positions and normals as `P`.
pub fn load_object_mesh<P: Point>(
    scene: &Scene,
    index: usize,
    object: &Object,
) -> Result<LoadedMesh<P>> {
    let key = |k: &str| format!("object[{index}].{k}");
    let mut loaded = obj::Loaded::default();
    let mut files = Vec::new();
    let in_memory = scene.meshes.get(&object.mesh);
    let builtin = match shapes::builtin(&object.mesh, object.subdivisions) {
        _ if in_memory.is_some() => {
            loaded.mesh = in_memory.map(|m| (**m).clone()).unwrap_or_default();
            false
        }
        Some(m) => {
            loaded.mesh = m;
            true
        }
        None => {
            let path = scene.base_dir.join(&object.mesh);
            let format = match format_of(&object.mesh) {
                Some(f) => f,
                // An existing file of another name is read as OBJ, as before PLY support.
                None if path.exists() => Format::Obj,
                None => {
                    return Err(Error::scene(
                        scene.file.clone(),
                        format!(
                            "{}: {:?} is neither a built-in shape ({}) nor an .obj or .ply file",
                            key("mesh"),
                            object.mesh,
                            shapes::NAMES.join(", ")
                        ),
                    ))
                }
            };
            match format {
                Format::Obj => {
                    loaded = obj::load_with_materials(&path, object.materials)?;
                }
                Format::Ply => loaded.mesh = ply::load(&path)?,
            }
            files.push(path);
            files.append(&mut loaded.libraries);
            false
        }
    };
    if object.materials == Materials::File && (builtin || loaded.mesh.materials.is_empty()) {
        let what = if builtin {
            format!("the built-in \"{}\" has no materials", object.mesh)
        } else {
            format!("{} names no material its faces use", object.mesh)
        };
        return Err(Error::scene(
            scene.file.clone(),
            format!("{}: \"file\" but {what}", key("materials")),
        ));
    }
    let label = |s: &String| format!("object[{index}] ({}): {s}", object.mesh);
    let warnings = loaded.warnings.iter().map(label).collect();
    let mut notes: Vec<String> = loaded.notes.iter().map(label).collect();
    let mut mesh = loaded.mesh;
    // Texture coordinates only where a material samples a map: elsewhere they would split
    // vertices along their seams for nothing.
    let textured = object.material.has_maps() || mesh.materials.iter().any(|m| m.has_maps());
    if !textured {
        mesh.drop_uvs();
    } else if mesh.corners_without_uvs() > 0 {
        notes.push(label(&format!(
            "{} of {} corners have no texture coordinates; they sample the map at (0, 0)",
            mesh.corners_without_uvs(),
            mesh.corners.len()
        )));
    }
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
                        "{}: \"file\" needs a mesh file, not the built-in \"{}\"",
                        key("normals"),
                        object.mesh
                    ),
                ));
            }
            if !mesh.has_normals() {
                return Err(Error::scene(
                    scene.file.clone(),
                    format!(
                        "{}: \"file\" but {} has no normals on every face (vn in OBJ, nx ny nz in PLY)",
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
    Ok(LoadedMesh {
        mesh: mesh.resolve_as(source),
        warnings,
        notes,
        files,
    })
}
