//! The subset of sheen's scene format (docs: /work/shared/spec/scene-format.md) that the
//! benchmark scenes use, with sheen's defaults. Anything else is an error, never ignored:
//! a key this comparator does not know would otherwise be drawn differently from sheen.

use crate::shapes::SHAPES;
use glam::{DMat4, DQuat, DVec3, EulerRot};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The scene file's folder, which a texture's path is relative to.
    #[serde(skip)]
    pub dir: std::path::PathBuf,
    #[serde(default)]
    pub output: Output,
    #[serde(default)]
    pub camera: Camera,
    #[serde(default)]
    pub ambient: Ambient,
    #[serde(default, rename = "light")]
    pub lights: Vec<Light>,
    #[serde(default, rename = "object")]
    pub objects: Vec<Object>,
    #[serde(default)]
    pub shadows: Shadows,
}

/// The `[shadows]` table (sheen's extension): the maps' size and how they are read.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Shadows {
    pub resolution: Resolution,
    pub filter: Filter,
}

/// `resolution = N | "auto"`.
#[derive(Deserialize, Default, Clone, Copy)]
#[serde(try_from = "RawResolution")]
pub enum Resolution {
    Texels(u32),
    #[default]
    Auto,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawResolution {
    Texels(u32),
    Name(String),
}

impl TryFrom<RawResolution> for Resolution {
    type Error = String;
    fn try_from(r: RawResolution) -> Result<Self, String> {
        match r {
            RawResolution::Texels(n) => Ok(Resolution::Texels(n)),
            RawResolution::Name(v) if v == "auto" => Ok(Resolution::Auto),
            RawResolution::Name(v) => {
                Err(format!("unknown resolution {v:?}: \"auto\" or a number"))
            }
        }
    }
}

/// `filter = "hard" | "pcf"`: read as one comparison of the nearest texel, or as the
/// comparison sampler's bilinear blend of the four around the point (what wgpu's shadow
/// example does), not sheen's 4x4 tent.
#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    Hard,
    #[default]
    Pcf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    pub width: u32,
    pub height: u32,
    pub background: [f64; 3],
    pub encoding: String,
    pub msaa: u32,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            width: 640,
            height: 480,
            background: [0.0; 3],
            encoding: "linear".into(),
            msaa: 1,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Camera {
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    pub up: [f64; 3],
    pub projection: String,
    pub fov_y_degrees: f64,
    pub near: f64,
    pub far: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            position: [0.0, 0.0, 5.0],
            look_at: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            projection: "perspective".into(),
            fov_y_degrees: 45.0,
            near: 0.1,
            far: 100.0,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ambient {
    #[serde(default = "tenth3")]
    pub intensity: [f64; 3],
}

impl Default for Ambient {
    fn default() -> Self {
        Ambient {
            intensity: tenth3(),
        }
    }
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum Light {
    Point {
        #[serde(default = "light_position")]
        position: [f64; 3],
        #[serde(default = "one3")]
        intensity: [f64; 3],
        #[serde(default = "no_attenuation")]
        attenuation: [f64; 3],
        #[serde(default)]
        shadows: bool,
    },
    Directional {
        #[serde(default = "light_direction")]
        direction: [f64; 3],
        #[serde(default = "half3")]
        intensity: [f64; 3],
        #[serde(default)]
        shadows: bool,
    },
}

impl Light {
    /// Whether it casts shadows (`shadows = true`).
    pub fn shadowed(&self) -> bool {
        match *self {
            Light::Point { shadows, .. } | Light::Directional { shadows, .. } => shadows,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub mesh: String,
    #[serde(default = "subdivisions")]
    pub subdivisions: u32,
    #[serde(default = "phong")]
    pub shading: String,
    #[serde(default = "auto")]
    pub normals: String,
    #[serde(default = "perspective")]
    pub interpolation: String,
    #[serde(default)]
    pub translate: [f64; 3],
    #[serde(default)]
    pub rotate_degrees: [f64; 3],
    #[serde(default = "one3")]
    pub scale: [f64; 3],
    #[serde(default)]
    pub material: Material,
    #[serde(default = "yes")]
    pub cast_shadows: bool,
    #[serde(default = "yes")]
    pub receive_shadows: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    pub ka: [f64; 3],
    pub kd: [f64; 3],
    pub ks: [f64; 3],
    pub shininess: f64,
    pub specular: String,
    /// A colour map multiplying kd (sheen's extension), sampled at the sphere's (u, v).
    pub kd_texture: Option<String>,
    pub texture_filter: String,
    pub texture_wrap: String,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ka: [1.0; 3],
            kd: [0.8, 0.2, 0.2],
            ks: [0.5; 3],
            shininess: 32.0,
            specular: "phong".into(),
            kd_texture: None,
            texture_filter: "trilinear".into(),
            texture_wrap: "repeat".into(),
        }
    }
}

fn yes() -> bool {
    true
}
fn one3() -> [f64; 3] {
    [1.0; 3]
}
fn half3() -> [f64; 3] {
    [0.5; 3]
}
fn tenth3() -> [f64; 3] {
    [0.1; 3]
}
fn no_attenuation() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn light_position() -> [f64; 3] {
    [2.0, 3.0, 4.0]
}
fn light_direction() -> [f64; 3] {
    [-1.0, -1.0, -1.0]
}
fn subdivisions() -> u32 {
    32
}
fn phong() -> String {
    "phong".into()
}
fn auto() -> String {
    "auto".into()
}
fn perspective() -> String {
    "perspective".into()
}

impl Scene {
    /// Reads a scene file and refuses what this comparator does not draw as sheen does.
    pub fn load(path: &str) -> Result<Scene, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
        let mut s: Scene = toml::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
        s.dir = std::path::Path::new(path)
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let unsupported =
            |what: &str| Err(format!("{path}: {what} is not supported by wgpu-sheen"));
        let o = &s.output;
        if o.width == 0 || o.height == 0 || o.width > 16384 || o.height > 16384 {
            return unsupported("an output size outside 1..=16384");
        }
        if o.encoding != "linear" || o.msaa != 1 {
            return unsupported(
                "output.encoding other than \"linear\" or output.msaa other than 1",
            );
        }
        if s.camera.projection != "perspective" {
            return unsupported("camera.projection other than \"perspective\"");
        }
        if s.objects.is_empty() || s.objects.len() > crate::MAX_OBJECTS {
            return unsupported("a scene without 1 ..= 16 objects");
        }
        for ob in &s.objects {
            if !SHAPES.contains(&ob.mesh.as_str()) || !(3..=4096).contains(&ob.subdivisions) {
                return unsupported(
                    "a mesh other than \"sphere\", \"plane\", \"cube\" or \"torus\" with subdivisions 3..=4096",
                );
            }
            if ob.shading != "phong"
                || !matches!(ob.normals.as_str(), "auto" | "analytic")
                || ob.interpolation != "perspective"
            {
                return unsupported(
                    "shading other than phong with analytic normals, perspective interpolation",
                );
            }
            if !matches!(ob.material.specular.as_str(), "phong" | "blinn") {
                return unsupported("material.specular other than \"phong\" or \"blinn\"");
            }
            if !matches!(
                ob.material.texture_filter.as_str(),
                "nearest" | "bilinear" | "trilinear"
            ) || !matches!(ob.material.texture_wrap.as_str(), "repeat" | "clamp")
            {
                return unsupported("a texture_filter or texture_wrap sheen does not name");
            }
            if ob.material.kd_texture.is_some() && (s.objects.len() != 1 || ob.mesh != "sphere") {
                return unsupported("a kd_texture other than on the only object, a sphere");
            }
        }
        if s.lights.len() > crate::MAX_LIGHTS {
            return unsupported("more than 8 lights");
        }
        if s.lights.iter().filter(|l| l.shadowed()).count() > crate::MAX_SHADOWED_LIGHTS {
            return unsupported("more than 4 lights with shadows");
        }
        if let Resolution::Texels(n) = s.shadows.resolution {
            if !(1..=16384).contains(&n) {
                return Err(format!(
                    "{path}: shadows.resolution {n} is outside 1 ..= 16384"
                ));
            }
        }
        Ok(s)
    }

    pub fn eye(&self) -> DVec3 {
        DVec3::from(self.camera.position)
    }

    /// Camera-relative world space to clip space, as sheen: the eye at the origin, reverse-Z
    /// (near at depth 1). wgpu's clip y points up, so unlike sheen's Vulkan matrix there is
    /// no y flip; wgpu flips the viewport itself.
    pub fn view_proj(&self) -> DMat4 {
        let c = &self.camera;
        let forward = (DVec3::from(c.look_at) - self.eye()).normalize();
        let view = DMat4::look_to_rh(DVec3::ZERO, forward, DVec3::from(c.up));
        let aspect = f64::from(self.output.width) / f64::from(self.output.height);
        DMat4::perspective_rh(c.fov_y_degrees.to_radians(), aspect, c.far, c.near) * view
    }

    /// Object `o` to camera-relative world: `T(translate - eye) * Rz * Ry * Rx * S`.
    pub fn model(&self, o: &Object) -> DMat4 {
        let [rx, ry, rz] = o.rotate_degrees.map(f64::to_radians);
        let rotation = DQuat::from_euler(EulerRot::ZYX, rz, ry, rx);
        DMat4::from_scale_rotation_translation(
            o.scale.into(),
            rotation,
            DVec3::from(o.translate) - self.eye(),
        )
    }
}
