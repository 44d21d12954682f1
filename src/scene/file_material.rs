//! The materials a mesh's faces name: an MTL library's entries as the classic model reads
//! them. Plain data, known to no file format: `mtl` reads it, `Mesh` and `RenderMesh`
//! carry it, `shading` turns it into a surface.

/// One `newmtl` entry, with only what the classic model uses. `None` where the file does not
/// set the key: the object's own `material` fills it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FileMaterial {
    /// The name after `newmtl`.
    pub name: String,
    /// `Ka`, clamped to 0 ..= 1.
    pub ka: Option<[f64; 3]>,
    /// `Kd`, clamped to 0 ..= 1.
    pub kd: Option<[f64; 3]>,
    /// `Ks`, clamped to 0 ..= 1.
    pub ks: Option<[f64; 3]>,
    /// `Ns`, at least 0.
    pub shininess: Option<f64>,
    /// `illum`.
    pub illum: Option<u8>,
    /// `map_Kd`: the colour map that multiplies `Kd`.
    pub kd_map: Option<TextureMap>,
    /// What sheen did to the values as written: clamping, `illum` above 2.
    pub notes: Vec<String>,
    /// Keys present that the classic model has no use for (sorted, each once).
    pub ignored: Vec<String>,
}

/// A map an MTL material names, with the options of it that sheen reads.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureMap {
    /// The image file, resolved against the MTL file's folder.
    pub path: std::path::PathBuf,
    /// `-s u v`: the texture coordinates' scale, `(1, 1)` unless given.
    pub scale: [f64; 2],
    /// `-o u v`: their offset, `(0, 0)` unless given; `(u, v) * scale + offset` is sampled.
    pub offset: [f64; 2],
    /// `-clamp on`: clamped to the edge outside [0, 1] instead of repeated.
    pub clamp: bool,
}

/// How a material's `illum` maps onto the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Illum {
    /// `illum 0`: the colour `Kd`, no lighting.
    Constant,
    /// `illum 1`: ambient and diffuse, no specular term.
    Diffuse,
    /// `illum 2` (and above, and absent): the whole equation as written.
    Specular,
}

impl FileMaterial {
    /// The illumination model: 0 constant, 1 no specular, 2 and above (and none) as written.
    pub fn illum_model(&self) -> Illum {
        match self.illum {
            Some(0) => Illum::Constant,
            Some(1) => Illum::Diffuse,
            _ => Illum::Specular,
        }
    }
}
