//! GPU against the f64 reference rasterizer, for every technique over built-ins and OBJ
//! meshes, each light type, both specular models, both interpolation modes, attenuation,
//! both projections, MSAA and both output formats.

mod common;
use common::*;
use sheen::image::Format;

const TECHNIQUES: [&str; 3] = ["flat", "gouraud", "phong"];

fn check(name: &str, body: &str) {
    for shading in TECHNIQUES {
        let text = body.replace("SHADING", shading);
        let s = scene(&text);
        assert_parity(&format!("{name}-{shading}-png"), &s, Format::Png, PNG_TOL);
        assert_parity(&format!("{name}-{shading}-exr"), &s, Format::Exr, EXR_TOL);
    }
}

#[test]
fn sphere_point_light_phong_specular_with_attenuation() {
    check(
        "sphere-point",
        r#"
[output]
width = 96
height = 72
[[light]]
type = "point"
position = [2.0, 2.5, 3.0]
intensity = [1.0, 0.9, 0.8]
attenuation = [0.5, 0.1, 0.02]
[[object]]
mesh = "sphere"
subdivisions = 12
shading = "SHADING"
[object.material]
kd = [0.7, 0.3, 0.2]
ks = [0.6, 0.6, 0.6]
shininess = 24.0
"#,
    );
}

#[test]
fn torus_directional_light_blinn() {
    check(
        "torus-directional",
        r#"
[output]
width = 96
height = 72
background = [0.1, 0.2, 0.3]
[camera]
position = [0.0, 2.0, 3.0]
[[light]]
type = "directional"
direction = [-0.5, -1.0, -0.4]
intensity = [0.9, 0.9, 1.0]
[[object]]
mesh = "torus"
subdivisions = 24
shading = "SHADING"
rotate_degrees = [20.0, 0.0, 10.0]
[object.material]
specular = "blinn"
shininess = 60.0
"#,
    );
}

#[test]
fn cube_rect_light_screen_interpolation() {
    check(
        "cube-rect-screen",
        r#"
[output]
width = 96
height = 96
[camera]
position = [2.5, 2.0, 3.5]
fov_y_degrees = 50.0
[ambient]
intensity = [0.2, 0.15, 0.1]
[[light]]
type = "rect"
center = [0.0, 3.0, 1.0]
edge_u = [1.5, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
intensity = [2.0, 2.0, 2.0]
attenuation = [0.0, 0.0, 1.0]
samples = 6
[[object]]
mesh = "cube"
subdivisions = 3
shading = "SHADING"
interpolation = "screen"
normals = "average"
rotate_degrees = [0.0, 30.0, 0.0]
"#,
    );
}

#[test]
fn plane_tube_light_orthographic() {
    check(
        "plane-tube-ortho",
        r#"
[output]
width = 80
height = 64
[camera]
position = [0.0, 3.0, 3.0]
projection = "orthographic"
view_height = 2.5
[[light]]
type = "tube"
from = [-1.0, 0.6, 0.0]
to = [1.0, 0.6, 0.5]
intensity = [1.5, 1.2, 1.0]
attenuation = [1.0, 0.5, 0.5]
samples = 8
[[object]]
mesh = "plane"
subdivisions = 6
shading = "SHADING"
[object.material]
ks = [0.8, 0.8, 0.8]
shininess = 8.0
"#,
    );
}

#[test]
fn obj_meshes_averaged_and_file_normals() {
    check(
        "obj",
        r#"
[output]
width = 96
height = 72
[camera]
position = [1.5, 2.0, 4.0]
look_at = [0.0, 0.3, 0.0]
[[light]]
type = "point"
position = [-2.0, 3.0, 3.0]
[[light]]
type = "directional"
direction = [1.0, -0.5, -1.0]
intensity = [0.3, 0.3, 0.3]
[[object]]
mesh = "pyramid.obj"
shading = "SHADING"
translate = [-0.9, 0.0, 0.0]
scale = [0.8, 0.8, 0.8]
[[object]]
mesh = "quad_normals.obj"
shading = "SHADING"
normals = "file"
interpolation = "screen"
translate = [1.0, 0.6, 0.0]
scale = [0.6, 0.6, 0.6]
[object.material]
specular = "blinn"
"#,
    );
}

#[test]
fn msaa_and_srgb_output() {
    check(
        "msaa-srgb",
        r#"
[output]
width = 64
height = 64
msaa = 4
encoding = "srgb"
[[light]]
type = "point"
position = [1.0, 2.0, 4.0]
[[object]]
mesh = "sphere"
subdivisions = 10
shading = "SHADING"
"#,
    );
}
