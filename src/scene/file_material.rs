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
    /// Its maps (`map_Ka`, `map_Kd`, `map_Ks`, `map_Ns`, `map_d`, `norm`), by [`MapKind`].
    pub maps: [Option<TextureMap>; MAP_KINDS],
    /// What sheen did to the values as written: clamping, `illum` above 2.
    pub notes: Vec<String>,
    /// Keys present that the classic model has no use for (sorted, each once).
    pub ignored: Vec<String>,
}

/// What a map multiplies or replaces, in the order of the maps' bindings on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapKind {
    /// `map_Ka`: multiplies `K_a`.
    Ka,
    /// `map_Kd` (`kd_texture`): multiplies `K_d`.
    Kd,
    /// `map_Ks` (`ks_texture`): multiplies `K_s`.
    Ks,
    /// `map_Ns`: its red channel multiplies `n`.
    Ns,
    /// `map_d`: its alpha (or, without alpha, its red) is the coverage; below 0.5 the
    /// surface is cut out.
    D,
    /// `norm`, `map_Bump` or `bump` (`normal_texture`): a tangent-space normal map.
    Normal,
}

/// How many kinds of map there are.
pub const MAP_KINDS: usize = 6;

impl MapKind {
    /// Every kind, in binding order.
    pub const ALL: [MapKind; MAP_KINDS] = [
        MapKind::Ka,
        MapKind::Kd,
        MapKind::Ks,
        MapKind::Ns,
        MapKind::D,
        MapKind::Normal,
    ];

    /// Its bit in a mask of kinds.
    pub fn bit(self) -> u32 {
        1 << self as u32
    }

    /// The MTL statement that names it.
    pub fn key(self) -> &'static str {
        match self {
            MapKind::Ka => "map_Ka",
            MapKind::Kd => "map_Kd",
            MapKind::Ks => "map_Ks",
            MapKind::Ns => "map_Ns",
            MapKind::D => "map_d",
            MapKind::Normal => "norm",
        }
    }

    /// Whether its values are colours, sRGB-encoded in the file (the reflectivities), or
    /// numbers taken as they are (exponent, coverage, normals).
    pub fn is_color(self) -> bool {
        matches!(self, MapKind::Ka | MapKind::Kd | MapKind::Ks)
    }

    /// Whether it needs the model run per fragment (Phong): a normal or an exponent cannot
    /// be applied after per-vertex or per-polygon lighting, as a reflectivity can.
    pub fn per_fragment_only(self) -> bool {
        matches!(self, MapKind::Ns | MapKind::Normal)
    }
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
    /// Whether it names any map.
    pub fn has_maps(&self) -> bool {
        self.maps.iter().any(Option::is_some)
    }

    /// The illumination model: 0 constant, 1 no specular, 2 and above (and none) as written.
    pub fn illum_model(&self) -> Illum {
        match self.illum {
            Some(0) => Illum::Constant,
            Some(1) => Illum::Diffuse,
            _ => Illum::Specular,
        }
    }
}
