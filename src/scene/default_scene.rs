//! The scene `sheen render` draws when given none: flat, Gouraud and Phong side by side on the
//! same coarse sphere, lit by a point, a directional and a rect light, so the difference
//! between the techniques (facets, a smeared highlight, a round one) is visible at a glance.

use super::*;

pub fn build() -> Scene {
    let material = Material {
        ka: [1.0, 1.0, 1.0],
        kd: [0.75, 0.22, 0.18],
        ks: [0.6, 0.6, 0.6],
        shininess: 40.0,
        specular: SpecularModel::Phong,
        ..Material::default()
    };
    let sphere = |x: f64, shading: Shading| Object {
        subdivisions: 12,
        shading,
        translate: [x, 0.0, 0.0],
        material: material.clone(),
        ..Object::new("sphere")
    };
    Scene {
        output: Output {
            width: 960,
            height: 360,
            background: [0.05, 0.05, 0.07],
            ..Output::default()
        },
        camera: Camera {
            position: [0.0, 0.6, 6.0],
            look_at: [0.0, 0.0, 0.0],
            fov_y_degrees: 30.0,
            ..Camera::default()
        },
        ambient: Ambient {
            intensity: [0.08, 0.08, 0.1],
        },
        lights: vec![
            Light::Point {
                position: [3.0, 3.0, 4.0],
                intensity: [0.9, 0.85, 0.8],
                attenuation: [1.0, 0.0, 0.01],
                shadows: false,
            },
            Light::Directional {
                direction: [1.0, -0.3, -0.6],
                intensity: [0.25, 0.3, 0.45],
                shadows: false,
            },
            Light::Rect {
                center: [0.0, 4.0, 1.0],
                edge_u: [2.0, 0.0, 0.0],
                edge_v: [0.0, 0.0, 1.0],
                intensity: [0.5, 0.5, 0.5],
                attenuation: [1.0, 0.0, 0.0],
                samples: 16,
                shadows: false,
            },
        ],
        objects: vec![
            sphere(-2.4, Shading::Flat),
            sphere(0.0, Shading::Gouraud),
            sphere(2.4, Shading::Phong),
        ],
        test: None,
        shadows: None,
        animation: None,
        study: None,
        meshes: Default::default(),
        base_dir: PathBuf::new(),
        file: None,
    }
}
