//! The scene: plain data that says what to render, with no Vulkan in sight.
//!
//! A [`Scene`] comes from a TOML file ([`Scene::load`]) or is built in code; either way
//! [`Scene::validate`] checks every value before anything is rendered, so a bad value is
//! reported by key instead of surfacing later as NaN pixels or a Vulkan error.

mod animation;
mod arrays;
mod camera;
mod default_scene;
mod file;
mod file_material;
mod layer;
mod light;
mod lines;
mod load;
mod mesh;
mod mtl;
mod obj;
mod obj_text;
mod ply;
pub(crate) mod shapes;
pub(crate) use shapes::cube_face_axes;
mod study;
mod test_table;
pub mod texture;
pub mod tiling;
pub mod topology;
mod validate;

pub use animation::{Animation, CameraKey};
pub use camera::{CameraFrame, PoseConvention, Projection};
pub use file_material::{FileMaterial, Illum, MapKind, TextureMap, MAP_KINDS};
pub use layer::{Layer, NormalSpace};
pub use light::{
    expand_lights, quadrature_grid, sample_counts, shadow_slots, Cone, LightSample, SampleKind,
};
pub use load::LoadedMesh;
pub use mesh::{FaceGroup, MaterialRun, Mesh, NormalSource, Point, Polygon, RenderMesh, NO_UV};
pub use mtl::parse as parse_mtl;
pub use obj::parse as parse_obj;
pub use ply::parse as parse_ply;
pub use study::{Metric, Study};
pub use test_table::{LayerThresholds, Thresholds};
pub use texture::{Filter, MipLevel, Texture, TextureKind, Wrap, MAX_TEXTURE_SIZE};

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A whole scene: output settings, camera, lights and objects.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Image size, background and encoding.
    #[serde(default)]
    pub output: Output,
    /// The viewer.
    #[serde(default)]
    pub camera: Camera,
    /// The ambient term `I_a`.
    #[serde(default)]
    pub ambient: Ambient,
    /// Light sources; none is allowed (ambient only).
    #[serde(default, rename = "light")]
    pub lights: Vec<Light>,
    /// Objects; none is allowed (an image of the background).
    #[serde(default, rename = "object")]
    pub objects: Vec<Object>,
    /// Golden-image thresholds for `sheen test` (`[test]`, an extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test: Option<Thresholds>,
    /// How the GPU's shadow maps are made (`[shadows]`, an extension); `None` for the
    /// defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadows: Option<Shadows>,
    /// A camera path for batch rendering (`[animation]`, an extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<Animation>,
    /// What `sheen study` sweeps (`[study]`, an extension); `None` for the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<Study>,
    /// Meshes held in memory (an extension for scenes built in code: from arrays, an
    /// engine's buffers, the Python package's `Mesh`), by name. An object whose `mesh` is
    /// one of these names draws it; the names of built-in shapes are refused.
    #[serde(skip)]
    pub meshes: BTreeMap<String, Arc<Mesh>>,
    /// Where relative OBJ paths are resolved from (the scene file's folder).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The file the scene was read from, for error messages.
    #[serde(skip)]
    pub file: Option<PathBuf>,
}

/// How the stored intensity is encoded in an 8-bit image.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// The clamped intensity is stored as is (the classic rule).
    #[default]
    Linear,
    /// Encoded with the sRGB transfer curve when writing 8 bits.
    Srgb,
}

/// The `[output]` table.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Width in pixels, 1 ..= 16384.
    pub width: u32,
    /// Height in pixels, 1 ..= 16384.
    pub height: u32,
    /// Linear RGB of pixels no object covers.
    pub background: [f64; 3],
    /// Encoding of 8-bit output.
    pub encoding: Encoding,
    /// Samples per pixel: 1, 2, 4 or 8, as the device supports.
    pub msaa: u32,
    /// Layers to render besides colour (`["depth", "normal", "object_id"]`, an extension;
    /// see [`crate::layers`]). Empty: colour only.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<Layer>,
    /// The space of the `normal` layer.
    #[serde(skip_serializing_if = "is_world")]
    pub normal_space: NormalSpace,
    /// What `depth` and `distance` hold where nothing was drawn (default `+inf`; 0 in
    /// 16-bit PNG files either way).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub background_depth: Option<f64>,
}

fn is_world(s: &NormalSpace) -> bool {
    *s == NormalSpace::World
}

impl Default for Output {
    fn default() -> Self {
        Output {
            width: 640,
            height: 480,
            background: [0.0; 3],
            encoding: Encoding::Linear,
            msaa: 1,
            layers: Vec::new(),
            normal_space: NormalSpace::World,
            background_depth: None,
        }
    }
}

/// The `[camera]` table.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Camera {
    /// Eye position.
    pub position: [f64; 3],
    /// The point looked at.
    pub look_at: [f64; 3],
    /// Up direction (need not be orthogonal to the view direction, only not parallel).
    pub up: [f64; 3],
    /// Perspective or orthographic.
    pub projection: Projection,
    /// Perspective: full vertical field of view in degrees.
    pub fov_y_degrees: f64,
    /// Orthographic: height of the view volume in world units.
    pub view_height: f64,
    /// Near plane distance (> 0).
    pub near: f64,
    /// Far plane distance (> near).
    pub far: f64,
    /// Perspective only: pinhole intrinsics `[fx, fy, cx, cy]` in pixels (an extension),
    /// in OpenCV's convention (x right, y down, the centre of the top-left pixel at (0, 0),
    /// so a centred camera has `cx = (width - 1) / 2`). Given, they replace
    /// `fov_y_degrees`; the principal point may lie off centre and `fx` differ from `fy`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intrinsics: Option<[f64; 4]>,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            position: [0.0, 0.0, 5.0],
            look_at: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            projection: Projection::Perspective,
            fov_y_degrees: 45.0,
            view_height: 2.0,
            near: 0.1,
            far: 100.0,
            intrinsics: None,
        }
    }
}

/// The `[ambient]` table.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Ambient {
    /// `I_a`, linear RGB.
    pub intensity: [f64; 3],
}

impl Default for Ambient {
    fn default() -> Self {
        Ambient {
            intensity: [0.1; 3],
        }
    }
}

/// One `[[light]]` entry.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum Light {
    /// A point source.
    Point {
        /// Where it is.
        #[serde(default = "default_light_position")]
        position: [f64; 3],
        /// `I_p`.
        #[serde(default = "one3")]
        intensity: [f64; 3],
        /// `[K_c, K_l, K_q]`.
        #[serde(default = "no_attenuation")]
        attenuation: [f64; 3],
        /// Whether nearby surfaces block it (an extension, docs/shadows.md): each of its
        /// point sources lights a point only where the open segment to it meets no
        /// shadow-casting surface.
        #[serde(default, skip_serializing_if = "is_false")]
        shadows: bool,
    },
    /// A parallel source: no position, no attenuation.
    Directional {
        /// The direction in which the light travels.
        #[serde(default = "default_direction")]
        direction: [f64; 3],
        /// `I_p`.
        #[serde(default = "half3")]
        intensity: [f64; 3],
        /// Whether nearby surfaces block it, as for a point light.
        #[serde(default, skip_serializing_if = "is_false")]
        shadows: bool,
    },
    /// A one-sided Lambertian rectangle.
    Rect {
        /// Centre of the panel.
        #[serde(default = "default_rect_center")]
        center: [f64; 3],
        /// Full edge vector along u.
        #[serde(default = "unit_x")]
        edge_u: [f64; 3],
        /// Full edge vector along v; the panel emits on the side of `edge_u x edge_v`.
        #[serde(default = "unit_z")]
        edge_v: [f64; 3],
        /// Total `I_p` of the whole source.
        #[serde(default = "one3")]
        intensity: [f64; 3],
        /// `[K_c, K_l, K_q]`, applied per quadrature point.
        #[serde(default = "no_attenuation")]
        attenuation: [f64; 3],
        /// Quadrature points over the area.
        #[serde(default = "default_samples")]
        samples: u32,
        /// Whether nearby surfaces block it, as for a point light.
        #[serde(default, skip_serializing_if = "is_false")]
        shadows: bool,
    },
    /// A line segment (a tube light).
    Tube {
        /// One end.
        #[serde(default = "default_tube_from")]
        from: [f64; 3],
        /// The other end.
        #[serde(default = "default_tube_to")]
        to: [f64; 3],
        /// Total `I_p` of the whole source.
        #[serde(default = "one3")]
        intensity: [f64; 3],
        /// `[K_c, K_l, K_q]`, applied per quadrature point.
        #[serde(default = "no_attenuation")]
        attenuation: [f64; 3],
        /// Quadrature points along the length.
        #[serde(default = "default_samples")]
        samples: u32,
        /// Whether nearby surfaces block it, as for a point light.
        #[serde(default, skip_serializing_if = "is_false")]
        shadows: bool,
    },
    /// A point source with a cone (an extension, docs/shadows.md): glTF
    /// `KHR_lights_punctual`'s spot, full intensity inside `inner_cone_degrees` of its
    /// axis, none outside `outer_cone_degrees`, and glTF's smooth falloff between.
    Spot {
        /// Where it is.
        #[serde(default = "default_spot_position")]
        position: [f64; 3],
        /// The cone's axis: the direction in which the light travels.
        #[serde(default = "down")]
        direction: [f64; 3],
        /// Half-angle of full intensity, degrees, `0 ..= outer_cone_degrees`.
        #[serde(default = "default_inner_cone")]
        inner_cone_degrees: f64,
        /// Half-angle beyond which nothing is emitted, degrees, below 90.
        #[serde(default = "default_outer_cone")]
        outer_cone_degrees: f64,
        /// `I_p` on the axis.
        #[serde(default = "one3")]
        intensity: [f64; 3],
        /// `[K_c, K_l, K_q]`.
        #[serde(default = "no_attenuation")]
        attenuation: [f64; 3],
        /// Whether nearby surfaces block it, as for a point light.
        #[serde(default, skip_serializing_if = "is_false")]
        shadows: bool,
    },
}

impl Light {
    /// Whether it casts shadows (`shadows = true`).
    pub fn shadows(&self) -> bool {
        match self {
            Light::Point { shadows, .. }
            | Light::Directional { shadows, .. }
            | Light::Rect { shadows, .. }
            | Light::Tube { shadows, .. }
            | Light::Spot { shadows, .. } => *shadows,
        }
    }

    /// Its `I_p` (a distributed light's total).
    pub fn intensity(&self) -> [f64; 3] {
        match self {
            Light::Point { intensity, .. }
            | Light::Directional { intensity, .. }
            | Light::Rect { intensity, .. }
            | Light::Tube { intensity, .. }
            | Light::Spot { intensity, .. } => *intensity,
        }
    }

    /// The name of its `type`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Light::Point { .. } => "point",
            Light::Directional { .. } => "directional",
            Light::Rect { .. } => "rect",
            Light::Tube { .. } => "tube",
            Light::Spot { .. } => "spot",
        }
    }
}

/// The most lights of a scene that may cast shadows: flat and Gouraud shading interpolate
/// each one's share of the light apart (docs/shadows.md), and the `shadow` layer holds one
/// channel per light in one four-channel attachment.
pub const MAX_SHADOWED_LIGHTS: usize = 4;

/// The `[shadows]` table (an extension, docs/shadows.md): how the GPU approximates
/// visibility. The references compute it exactly and ignore it, except the f64 mirror of
/// the GPU's maps, which follows it.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Shadows {
    /// Texels per side of each map, or "auto".
    pub resolution: ShadowResolution,
    /// How a map is read.
    pub filter: ShadowFilter,
}

/// A shadow map's side in texels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShadowResolution {
    /// Chosen from the image size and the light (docs/shadows.md).
    #[default]
    Auto,
    /// This many texels per side.
    Texels(u32),
}

impl Serialize for ShadowResolution {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            ShadowResolution::Auto => s.serialize_str("auto"),
            ShadowResolution::Texels(n) => s.serialize_u32(*n),
        }
    }
}

impl<'de> Deserialize<'de> for ShadowResolution {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = ShadowResolution;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a number of texels")
            }
            fn visit_str<E: serde::de::Error>(
                self,
                v: &str,
            ) -> std::result::Result<Self::Value, E> {
                if v == "auto" {
                    Ok(ShadowResolution::Auto)
                } else {
                    Err(E::custom(format!(
                        "unknown resolution {v:?}: \"auto\" or a number of texels"
                    )))
                }
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Self::Value, E> {
                u32::try_from(v).map(ShadowResolution::Texels).map_err(|_| {
                    E::custom(format!(
                        "resolution {v} is outside 1 ..= {MAX_SHADOW_RESOLUTION}"
                    ))
                })
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Self::Value, E> {
                self.visit_i64(i64::try_from(v).unwrap_or(-1))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The largest `[shadows] resolution` a scene may ask for; a device may allow less
/// (`maxImageDimension2D`), which the GPU checks when it prepares the scene.
pub const MAX_SHADOW_RESOLUTION: u32 = 65536;

/// How a shadow map is read at a point.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum ShadowFilter {
    /// One comparison, with the texel the point falls in.
    Hard,
    /// Percentage-closer filtering: the comparisons of the 4x4 texels around the point,
    /// weighted by a bilinear tent over 3x3 taps (docs/shadows.md).
    #[default]
    Pcf,
}

impl ShadowFilter {
    /// The name used in scene files and reports.
    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Hard => "hard",
            ShadowFilter::Pcf => "pcf",
        }
    }
}

/// The shading technique of an object.
#[derive(
    Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord,
)]
#[serde(rename_all = "lowercase")]
pub enum Shading {
    /// The model once per polygon.
    Flat,
    /// The model once per vertex; intensities interpolated.
    Gouraud,
    /// Normals interpolated; the model once per fragment.
    #[default]
    Phong,
}

impl Shading {
    /// The name used in scene files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }

    /// All techniques, in the order of the classic texts.
    pub const ALL: [Shading; 3] = [Shading::Flat, Shading::Gouraud, Shading::Phong];
}

/// Where vertex normals come from.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Normals {
    /// "file" for OBJ files with normals, "analytic" for built-ins, else "average".
    #[default]
    Auto,
    /// The OBJ's own `vn` normals.
    File,
    /// The normalised sum of the unit normals of the polygons sharing the vertex.
    Average,
    /// The exact normal of a built-in shape.
    Analytic,
}

/// Where the materials of a mesh file's faces come from.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Materials {
    /// The OBJ's MTL material for faces under a `usemtl` that resolves, the object's
    /// `material` for the rest; a missing library or unknown name is a warning.
    #[default]
    Auto,
    /// As `auto`, but a missing library or unknown name is an error.
    File,
    /// The object's `material` for every face; the MTL files are not read.
    Scene,
}

/// How vertex outputs are interpolated across a triangle.
#[derive(
    Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord,
)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Perspective-correct.
    #[default]
    Perspective,
    /// Linear in window coordinates (the classic scan-line rule).
    Screen,
}

impl Interpolation {
    /// The name used in scene files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Perspective => "perspective",
            Interpolation::Screen => "screen",
        }
    }
}

/// The specular term's model.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SpecularModel {
    /// `max(R.V, 0)^n`.
    #[default]
    Phong,
    /// `max(N.H, 0)^n`, `H = normalize(L + V)`.
    Blinn,
}

/// One `[[object]]` entry.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// "sphere", "plane", "cube", "torus", or a path to a `.obj` or `.ply` file relative to
    /// the scene.
    pub mesh: String,
    /// What the report's ids call it (an extension); the mesh by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Tessellation level of built-in shapes, 3 ..= 4096.
    #[serde(default = "default_subdivisions")]
    pub subdivisions: u32,
    /// The technique.
    #[serde(default)]
    pub shading: Shading,
    /// Where vertex normals come from.
    #[serde(default)]
    pub normals: Normals,
    /// Interpolation of vertex outputs.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Translation, applied last.
    #[serde(default)]
    pub translate: [f64; 3],
    /// Rotation in degrees about X, then Y, then Z.
    #[serde(default)]
    pub rotate_degrees: [f64; 3],
    /// Scale, applied first.
    #[serde(default = "one3")]
    pub scale: [f64; 3],
    /// Reflectivities: of every face, or (see `materials`) of those the file's own
    /// materials do not cover.
    #[serde(default)]
    pub material: Material,
    /// Where face materials come from: the OBJ's MTL libraries or `material`.
    #[serde(default)]
    pub materials: Materials,
    /// Whether it blocks the light of lights with shadows (an extension).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub cast_shadows: bool,
    /// Whether lights with shadows can be blocked from it (an extension): `false` lights it
    /// as if nothing stood in the way.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub receive_shadows: bool,
}

impl Object {
    /// An object of the given mesh with every other field at its default.
    pub fn new(mesh: impl Into<String>) -> Self {
        Object {
            mesh: mesh.into(),
            name: None,
            subdivisions: default_subdivisions(),
            shading: Shading::default(),
            normals: Normals::default(),
            interpolation: Interpolation::default(),
            translate: [0.0; 3],
            rotate_degrees: [0.0; 3],
            scale: one3(),
            material: Material::default(),
            materials: Materials::default(),
            cast_shadows: true,
            receive_shadows: true,
        }
    }

    /// Its `name`, or its mesh where it has none: what reports call it.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.mesh.clone())
    }
}

/// The `[object.material]` table.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Ambient reflectivity `K_a`, 0 ..= 1.
    pub ka: [f64; 3],
    /// Diffuse reflectivity `K_d`, 0 ..= 1.
    pub kd: [f64; 3],
    /// Specular reflectivity `K_s` (`W(theta)` taken constant), 0 ..= 1.
    pub ks: [f64; 3],
    /// Specular exponent `n`, >= 0.
    pub shininess: f64,
    /// Phong or Blinn.
    pub specular: SpecularModel,
    /// A colour map that multiplies `K_d` (an extension, docs/textures.md): a PNG or JPEG
    /// file relative to the scene, sampled at the mesh's texture coordinates.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kd_texture: Option<String>,
    /// A colour map that multiplies `K_s` (an extension, as `kd_texture`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ks_texture: Option<String>,
    /// A tangent-space normal map (an extension; Phong shading): linear RGB `c` is the
    /// normal `2c - 1` in the frame of the surface's tangent, bitangent and normal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_texture: Option<String>,
    /// How this object's maps (`kd_texture`, and its MTL materials' `map_Kd` without
    /// `-clamp`) are addressed outside [0, 1]: "repeat" or "clamp".
    pub texture_wrap: Wrap,
    /// How this object's maps are filtered: "nearest", "bilinear" or "trilinear".
    pub texture_filter: Filter,
    /// Anisotropic filtering of this object's maps on the GPU, `maxAnisotropy` (1 ..= 16; 1,
    /// the default, is off); refused on a device without it. The f64 reference samples
    /// isotropically (docs/textures.md).
    pub texture_anisotropy: f64,
}

impl Material {
    /// Its maps by kind, as the scene file names them (relative to the scene).
    pub fn maps(&self) -> [(MapKind, Option<&String>); 3] {
        [
            (MapKind::Kd, self.kd_texture.as_ref()),
            (MapKind::Ks, self.ks_texture.as_ref()),
            (MapKind::Normal, self.normal_texture.as_ref()),
        ]
    }

    /// Whether it names any map.
    pub fn has_maps(&self) -> bool {
        self.maps().iter().any(|m| m.1.is_some())
    }
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ka: [1.0; 3],
            kd: [0.8, 0.2, 0.2],
            ks: [0.5; 3],
            shininess: 32.0,
            specular: SpecularModel::Phong,
            kd_texture: None,
            ks_texture: None,
            normal_texture: None,
            texture_wrap: Wrap::default(),
            texture_filter: Filter::default(),
            texture_anisotropy: 1.0,
        }
    }
}

fn one3() -> [f64; 3] {
    [1.0; 3]
}
fn half3() -> [f64; 3] {
    [0.5; 3]
}
fn no_attenuation() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn default_light_position() -> [f64; 3] {
    [2.0, 3.0, 4.0]
}
fn default_direction() -> [f64; 3] {
    [-1.0, -1.0, -1.0]
}
fn default_rect_center() -> [f64; 3] {
    [0.0, 4.0, 0.0]
}
fn unit_x() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn unit_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn default_tube_from() -> [f64; 3] {
    [-1.0, 4.0, 0.0]
}
fn default_tube_to() -> [f64; 3] {
    [1.0, 4.0, 0.0]
}
fn default_spot_position() -> [f64; 3] {
    [0.0, 4.0, 0.0]
}
fn down() -> [f64; 3] {
    [0.0, -1.0, 0.0]
}
fn default_inner_cone() -> f64 {
    20.0
}
fn default_outer_cone() -> f64 {
    30.0
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn is_true(b: &bool) -> bool {
    *b
}
fn yes() -> bool {
    true
}
fn default_samples() -> u32 {
    16
}
fn default_subdivisions() -> u32 {
    32
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> crate::Result<Scene> {
        file::load(path)
    }

    /// Parses and validates scene text; `file` names it in errors and anchors OBJ paths.
    pub fn from_toml(text: &str, file: Option<&Path>) -> crate::Result<Scene> {
        file::parse(text, file)
    }

    /// The built-in default scene: the three techniques side by side on one shape.
    pub fn default_scene() -> Scene {
        default_scene::build()
    }

    /// Checks every value; the error names the key and the value at fault.
    pub fn validate(&self) -> crate::Result<()> {
        validate::scene(self)?;
        match self.study.as_ref().map(Study::check) {
            Some(Err((key, message))) => Err(crate::Error::scene(
                self.file.clone(),
                format!("{key}: {message}"),
            )),
            _ => Ok(()),
        }
    }

    /// A stable hash of what the scene says (every table, through its serialized form) and
    /// of the bytes of every OBJ file it uses, so a changed scene or mesh file changes the
    /// hash while the file's path, layout and comments do not. FNV-1a (see [`fnv1a`]).
    pub fn content_hash(&self) -> u64 {
        let mut h = fnv1a(
            serde_json::to_string(self).unwrap_or_default().as_bytes(),
            FNV_OFFSET,
        );
        for o in &self.objects {
            if let Some(m) = self.meshes.get(&o.mesh) {
                h = m.content_hash(h);
            } else if let Ok(bytes) = std::fs::read(self.base_dir.join(&o.mesh)) {
                h = fnv1a(&bytes, h);
            }
        }
        h
    }

    /// Holds `mesh` in memory under `name`, for objects to draw with `mesh = name`
    /// ([`Scene::meshes`]); replaces a mesh of that name. A built-in shape's name is refused.
    pub fn add_mesh(
        &mut self,
        name: impl Into<String>,
        mesh: impl Into<Arc<Mesh>>,
    ) -> crate::Result<()> {
        let name = name.into();
        if shapes::NAMES.contains(&name.as_str()) {
            return Err(crate::Error::Value(format!(
                "mesh name {name:?} is a built-in shape's: choose another"
            )));
        }
        self.meshes.insert(name, mesh.into());
        Ok(())
    }

    /// Parses and validates a scene from a TOML value (a table with the scene file's
    /// keys), as a front end that holds the keys in its own types builds it (the Python
    /// package's `Scene.from_dict`); relative mesh paths are resolved from `base_dir`.
    pub fn from_value(value: toml::Value, base_dir: &Path) -> crate::Result<Scene> {
        file::from_value(value, base_dir)
    }

    /// Loads (or tessellates) every object's mesh, in scene order, with what loading each
    /// found (warnings, notes).
    pub fn load_meshes(&self) -> crate::Result<Vec<LoadedMesh>> {
        self.load_meshes_as()
    }

    /// [`Scene::load_meshes`], storing positions and normals as `P` (f32 for a renderer that
    /// reads nothing else: [`mesh::Point`]).
    pub fn load_meshes_as<P: Point>(&self) -> crate::Result<Vec<LoadedMesh<P>>> {
        self.objects
            .iter()
            .enumerate()
            .map(|(i, o)| load::load_object_mesh(self, i, o))
            .collect()
    }
}

/// The built-in shape `name` (sphere, plane, cube, torus) tessellated at `subdivisions`, as
/// an object of that mesh draws it; `None` for any other name.
pub fn builtin_mesh(name: &str, subdivisions: u32) -> Option<Mesh> {
    shapes::builtin(name, subdivisions)
}

/// Whether an object's `mesh = name` is a built-in shape (tessellated, never read from a
/// file).
pub fn is_builtin(name: &str) -> bool {
    shapes::NAMES.contains(&name)
}

/// The FNV-1a offset basis: the hash of no bytes.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a over `bytes`, continuing from `h` ([`FNV_OFFSET`] to start): small and stable
/// across builds and platforms, so names and manifests keyed on it do not change. Not a
/// cryptographic hash: it detects changes, it does not resist forgery.
pub fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}
