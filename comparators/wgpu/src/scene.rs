//! The subset of sheen's scene format (docs: /work/shared/spec/scene-format.md) that the
//! benchmark scenes use, with sheen's defaults. Anything else is an error, never ignored:
//! a key this comparator does not know would otherwise be drawn differently from sheen.

use glam::{DMat4, DQuat, DVec3, EulerRot};
use serde::Deserialize;
use std::f64::consts::{PI, TAU};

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
    },
    Directional {
        #[serde(default = "light_direction")]
        direction: [f64; 3],
        #[serde(default = "half3")]
        intensity: [f64; 3],
    },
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
        if s.objects.len() != 1 {
            return unsupported("a scene without exactly one object");
        }
        let ob = &s.objects[0];
        if ob.mesh != "sphere" || !(3..=4096).contains(&ob.subdivisions) {
            return unsupported("a mesh other than \"sphere\" with subdivisions 3..=4096");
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
        if !matches!(ob.material.texture_filter.as_str(), "nearest" | "bilinear" | "trilinear")
            || !matches!(ob.material.texture_wrap.as_str(), "repeat" | "clamp")
        {
            return unsupported("a texture_filter or texture_wrap sheen does not name");
        }
        if s.lights.len() > crate::MAX_LIGHTS {
            return unsupported("more than 8 lights");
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

    /// Object to camera-relative world: `T(translate - eye) * Rz * Ry * Rx * S`.
    pub fn model(&self) -> DMat4 {
        let o = &self.objects[0];
        let [rx, ry, rz] = o.rotate_degrees.map(f64::to_radians);
        let rotation = DQuat::from_euler(EulerRot::ZYX, rz, ry, rx);
        DMat4::from_scale_rotation_translation(
            o.scale.into(),
            rotation,
            DVec3::from(o.translate) - self.eye(),
        )
    }
}

/// [`sphere`] with sheen's texture coordinates (docs/textures.md): `u = phi / 2 pi`,
/// `v = 1 - theta / pi`, a pole's corner in segment j at `u = (j + 1/2) / s`. The seam and
/// poles split the vertices, so the vertex order differs from [`sphere`]'s; the triangles
/// are the same, in the same order. Vertices: position, normal, (u, v).
pub fn textured_sphere(s: u32) -> (Vec<[f32; 8]>, Vec<u32>) {
    let rings = s.div_ceil(2);
    let point = |i: u32, j: u32| {
        let (theta, phi) = (
            PI * f64::from(i) / f64::from(rings),
            TAU * f64::from(j % s) / f64::from(s),
        );
        if i == 0 {
            DVec3::Y
        } else if i == rings {
            -DVec3::Y
        } else {
            DVec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos())
        }
    };
    let mut vertices: Vec<[f32; 8]> = Vec::new();
    let mut index: std::collections::HashMap<(u32, u32, bool), u32> = Default::default();
    let mut vertex = |i: u32, j: u32, pole: bool| -> u32 {
        *index.entry((i, j, pole)).or_insert_with(|| {
            let p = point(i, j);
            let u = if pole {
                (f64::from(j) + 0.5) / f64::from(s)
            } else {
                f64::from(j) / f64::from(s)
            };
            let v = 1.0 - f64::from(i) / f64::from(rings);
            let (x, y, z) = (p.x as f32, p.y as f32, p.z as f32);
            vertices.push([x, y, z, x, y, z, u as f32, v as f32]);
            (vertices.len() - 1) as u32
        })
    };
    let mut indices = Vec::with_capacity(6 * (s * rings) as usize);
    for i in 0..rings {
        for j in 0..s {
            if i == 0 {
                let t = [vertex(0, j, true), vertex(1, j, false), vertex(1, j + 1, false)];
                indices.extend_from_slice(&t);
            } else if i + 1 == rings {
                let t = [vertex(i, j, false), vertex(rings, j, true), vertex(i, j + 1, false)];
                indices.extend_from_slice(&t);
            } else {
                let (a, b, c, d) = (
                    vertex(i, j, false),
                    vertex(i + 1, j, false),
                    vertex(i + 1, j + 1, false),
                    vertex(i, j + 1, false),
                );
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    (vertices, indices)
}

/// sheen's UV sphere: `s` segments around y, `ceil(s/2)` rings from pole to pole, welded
/// (one vertex per pole), triangles at the poles and quads elsewhere, each quad drawn as the
/// fan (a, b, c), (a, c, d) from its first corner, counter-clockwise from outside. Vertices
/// are interleaved position and normal (the exact normal equals the position). That makes
/// 2 s (ceil(s/2) - 1) triangles.
pub fn sphere(s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    let rings = s.div_ceil(2);
    let point = |theta: f64, phi: f64| {
        DVec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            theta.sin() * phi.cos(),
        )
    };
    let mut positions = vec![DVec3::Y];
    for i in 1..rings {
        let theta = PI * f64::from(i) / f64::from(rings);
        for j in 0..s {
            positions.push(point(theta, TAU * f64::from(j) / f64::from(s)));
        }
    }
    positions.push(-DVec3::Y);
    let south = (positions.len() - 1) as u32;
    let at = |i: u32, j: u32| match i {
        0 => 0,
        i if i == rings => south,
        i => 1 + (i - 1) * s + j % s,
    };
    let mut indices = Vec::with_capacity(6 * (s * rings) as usize);
    for i in 0..rings {
        for j in 0..s {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if i == 0 {
                indices.extend_from_slice(&[a, b, c]);
            } else if i + 1 == rings {
                indices.extend_from_slice(&[a, b, d]);
            } else {
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    let vertices = positions
        .iter()
        .map(|p| {
            let (x, y, z) = (p.x as f32, p.y as f32, p.z as f32);
            [x, y, z, x, y, z]
        })
        .collect();
    (vertices, indices)
}
