//! Properties of the three techniques on the GPU, against hand-computed values and
//! independent expectations (not the reference renderer).

mod common;
use common::*;
use sheen::image::{Format, Image};

fn rgb(img: &Image, x: u32, y: u32) -> [f64; 3] {
    let p = img.pixel(x, y);
    [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]
}

/// Orthographic view straight down onto the plane: a 64x64 image whose pixel (i, j) sees the
/// plane at x = -1 + (i + 0.5)/32, z = -1 + (j + 0.5)/32 (up = -z, so row 0 is z = -1).
const TOP_DOWN: &str = r#"
[output]
width = 64
height = 64
[camera]
position = [0.0, 5.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
projection = "orthographic"
view_height = 2.0
[ambient]
intensity = [0.1, 0.1, 0.1]
"#;

fn world_of_pixel(i: u32, j: u32) -> (f64, f64) {
    (
        -1.0 + (f64::from(i) + 0.5) / 32.0,
        -1.0 + (f64::from(j) + 0.5) / 32.0,
    )
}

#[test]
fn hand_computed_pixels() {
    // Point light at (0, 2, 0), I_p = 1, attenuation [1, 0, 0.25]; K_a = 1, I_a = 0.1,
    // K_d = 0.5, K_s = 0.4, n = 4, V = +y (orthographic). At (x, 0, z):
    // L = (-x, 2, -z)/d, d = sqrt(x^2 + 4 + z^2), N.L = 2/d, R = 2(N.L)N - L = (x, 2, z)/d,
    // R.V = 2/d; I = 0.1 + (0.5 (2/d) + 0.4 (2/d)^4) / (1 + 0.25 d^2).
    let text = format!(
        "{TOP_DOWN}{}",
        r#"
[[light]]
type = "point"
position = [0.0, 2.0, 0.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [1.0, 0.0, 0.25]
[[object]]
mesh = "plane"
subdivisions = 64
shading = "phong"
[object.material]
ka = [1.0, 1.0, 1.0]
kd = [0.5, 0.5, 0.5]
ks = [0.4, 0.4, 0.4]
shininess = 4.0
"#
    );
    let img = gpu(&scene(&text), Format::Exr);
    let expect = |x: f64, z: f64| {
        let d = (x * x + 4.0 + z * z).sqrt();
        let c = 2.0 / d;
        0.1 + (0.5 * c + 0.4 * c.powi(4)) / (1.0 + 0.25 * d * d)
    };
    let mut worst = 0.0f64;
    for (i, j) in [(31, 31), (0, 0), (63, 10), (20, 50), (45, 45)] {
        let (x, z) = world_of_pixel(i, j);
        let got = rgb(&img, i, j);
        worst = worst.max((got[0] - expect(x, z)).abs());
    }
    assert!(
        worst < 2e-5,
        "phong pixels differ from the hand computation by {worst:e}"
    );

    // Directional light along (0, -1, -1)/sqrt2 onto the plane, viewed from above: L =
    // (0, 1, 1)/sqrt2, N.L = 0.7071, R = (0, 1, -1)/sqrt2, R.V = 0.7071, S = 0.7071^4 = 0.25.
    // I = 0.1 + 0.8 (0.5 (0.7071) + 0.4 (0.25)) = 0.48284 everywhere, for every technique.
    for shading in ["flat", "gouraud", "phong"] {
        let text = TOP_DOWN.to_string()
            + &format!(
                r#"
[[light]]
type = "directional"
direction = [0.0, -1.0, -1.0]
intensity = [0.8, 0.8, 0.8]
[[object]]
mesh = "plane"
subdivisions = 5
shading = "{shading}"
[object.material]
kd = [0.5, 0.5, 0.5]
ks = [0.4, 0.4, 0.4]
shininess = 4.0
"#
            );
        let img = gpu(&scene(&text), Format::Exr);
        let expect = 0.1 + 0.8 * (0.5 * std::f64::consts::FRAC_1_SQRT_2 + 0.4 * 0.25);
        for (i, j) in [(3, 3), (32, 32), (60, 17)] {
            let got = rgb(&img, i, j)[1];
            assert!(
                (got - expect).abs() < 2e-6,
                "{shading}: pixel ({i}, {j}) = {got}, expected {expect}"
            );
        }
    }
}

#[test]
fn flat_gives_one_colour_per_polygon_at_its_centroid() {
    // 4x4 quads, each 16x16 pixels; a close point light makes every quad a different colour.
    let text = format!(
        "{TOP_DOWN}{}",
        r#"
[[light]]
type = "point"
position = [0.3, 0.8, -0.2]
[[object]]
mesh = "plane"
subdivisions = 4
shading = "flat"
[object.material]
kd = [0.6, 0.6, 0.6]
ks = [0.0, 0.0, 0.0]
"#
    );
    let img = gpu(&scene(&text), Format::Exr);
    let mut colours = Vec::new();
    for qj in 0..4u32 {
        for qi in 0..4u32 {
            let first = img.pixel(qi * 16, qj * 16);
            for j in qj * 16..qj * 16 + 16 {
                for i in qi * 16..qi * 16 + 16 {
                    assert_eq!(
                        img.pixel(i, j),
                        first,
                        "quad ({qi}, {qj}) is not one colour at pixel ({i}, {j})"
                    );
                }
            }
            // Centroid (cx, 0, cz), N = +y: I = 0.1 + 0.6 (N.L) with L towards the light.
            let (cx, cz) = (-0.75 + 0.5 * f64::from(qi), -0.75 + 0.5 * f64::from(qj));
            let l = [0.3 - cx, 0.8, -0.2 - cz];
            let d = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
            let expect = 0.1 + 0.6 * l[1] / d;
            assert!(
                (f64::from(first[0]) - expect).abs() < 1e-6,
                "quad ({qi}, {qj}): {} vs {expect}",
                first[0]
            );
            colours.push(first);
        }
    }
    colours.sort_by(|a, b| a[0].total_cmp(&b[0]));
    colours.dedup();
    assert!(
        colours.len() >= 8,
        "the light should give the quads distinct colours"
    );
}

#[test]
fn flat_obj_quad_is_one_polygon() {
    // A single OBJ quad whose two fan triangles have different centroids: flat shading must
    // still give it one colour (that of the quad's centroid).
    let dir = std::env::temp_dir().join(format!("sheen-quad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "v -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nf 1 2 3 4\n",
    )
    .unwrap();
    let text = format!(
        "{TOP_DOWN}{}",
        r#"
[[light]]
type = "point"
position = [0.9, 0.5, 0.9]
[[object]]
mesh = "quad.obj"
shading = "flat"
"#
    );
    let s = sheen::Scene::from_toml(&text, Some(&dir.join("s.toml"))).unwrap();
    let img = gpu(&s, Format::Exr);
    let a = img.pixel(5, 58);
    let b = img.pixel(58, 5);
    assert_eq!(a, b, "both triangles of the quad have the quad's colour");
    assert_eq!(img.pixel(32, 32), a);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gouraud_is_exactly_linear_inside_a_triangle_under_screen_interpolation() {
    // One big tilted triangle in perspective; with "screen" the intensity is an affine
    // function of the window position, so any pixel is predicted by three others.
    let dir = std::env::temp_dir().join(format!("sheen-tri-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tri.obj"), "v -2 -1.5 -1\nv 2 -1.5 -3\nv 0 2 -0.5\nvn -0.6 0 1\nvn 0.8 0.2 1\nvn 0 0.9 1\nf 1//1 2//2 3//3\n").unwrap();
    let body = |interp: &str| {
        format!(
            r#"
[output]
width = 96
height = 96
[[light]]
type = "point"
position = [0.0, 0.0, 3.0]
[[object]]
mesh = "tri.obj"
shading = "gouraud"
interpolation = "{interp}"
"#
        )
    };
    let residual = |interp: &str| {
        let s = sheen::Scene::from_toml(&body(interp), Some(&dir.join("s.toml"))).unwrap();
        let img = gpu(&s, Format::Exr);
        let pts = [(40u32, 50u32), (55, 50), (48, 35)];
        let v: Vec<f64> = pts.iter().map(|&(x, y)| rgb(&img, x, y)[0]).collect();
        // Solve v = a + b x + c y from the three samples.
        let (x0, y0) = (f64::from(pts[0].0), f64::from(pts[0].1));
        let (dx1, dy1) = (f64::from(pts[1].0) - x0, f64::from(pts[1].1) - y0);
        let (dx2, dy2) = (f64::from(pts[2].0) - x0, f64::from(pts[2].1) - y0);
        let det = dx1 * dy2 - dx2 * dy1;
        let b = ((v[1] - v[0]) * dy2 - (v[2] - v[0]) * dy1) / det;
        let c = (dx1 * (v[2] - v[0]) - dx2 * (v[1] - v[0])) / det;
        let mut worst = 0.0f64;
        for y in 38..56u32 {
            for x in 42..54u32 {
                assert!(
                    img.pixel(x, y)[3] > 0.0,
                    "pixel ({x}, {y}) should be inside the triangle"
                );
                let predicted = v[0] + b * (f64::from(x) - x0) + c * (f64::from(y) - y0);
                worst = worst.max((rgb(&img, x, y)[0] - predicted).abs());
            }
        }
        worst
    };
    let screen = residual("screen");
    let perspective = residual("perspective");
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        screen < 2e-6,
        "screen interpolation is not affine: residual {screen:e}"
    );
    assert!(
        perspective > 1e-4,
        "perspective interpolation should not be affine here: residual {perspective:e}"
    );
}

#[test]
fn highlight_inside_a_large_polygon_phong_shows_gouraud_misses() {
    // A plane of 3x3 quads; the mirror direction of the light hits the centre of the
    // middle quad, 0.47 from its nearest vertex. Phong finds the peak; Gouraud, which only
    // evaluates the model at vertices, cannot.
    let body = |shading: &str| {
        TOP_DOWN.to_string()
            + &format!(
                r#"
[[light]]
type = "point"
position = [0.0, 1.0, 0.0]
[[object]]
mesh = "plane"
subdivisions = 3
shading = "{shading}"
[object.material]
kd = [0.3, 0.3, 0.3]
ks = [0.7, 0.7, 0.7]
shininess = 50.0
"#
            )
    };
    let peak = |shading: &str| {
        let img = gpu(&scene(&body(shading)), Format::Exr);
        let mut m = 0.0f64;
        for j in 24..40 {
            for i in 24..40 {
                m = m.max(rgb(&img, i, j)[0]);
            }
        }
        m
    };
    // At the point under the light: N.L = 1, R = V, S = 1: I = 0.1 + 0.3 + 0.7 = 1.1 -> 1.
    // At the quad's corners (+-1/3, 0, +-1/3): N.L = R.V = 1/1.1055 = 0.905, S = 0.905^50
    // = 0.0068, I = 0.1 + 0.3 (0.905) + 0.7 (0.0068) = 0.376: all Gouraud can interpolate.
    let (phong, gouraud) = (peak("phong"), peak("gouraud"));
    assert!(phong > 0.99, "phong peak {phong}");
    assert!(
        gouraud < 0.6,
        "gouraud peak {gouraud} should miss the highlight"
    );
}

#[test]
fn row_zero_is_the_top_and_x_grows_right() {
    let text = r#"
[output]
width = 64
height = 48
[camera]
projection = "orthographic"
view_height = 4.0
[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
[[object]]
mesh = "cube"
subdivisions = 3
scale = [0.4, 0.4, 0.4]
translate = [1.5, 1.2, 0.0]
"#;
    for format in [Format::Png, Format::Exr] {
        let img = gpu(&scene(text), format);
        // The cube sits up and to the right: covered pixels only in the top-right quadrant.
        let mut covered = 0;
        for y in 0..48 {
            for x in 0..64 {
                if img.pixel(x, y)[3] > 0.0 {
                    covered += 1;
                    assert!(
                        x >= 32 && y < 24,
                        "{format:?}: pixel ({x}, {y}) covered, outside the top-right quadrant"
                    );
                }
            }
        }
        assert!(covered > 20, "{format:?}: the cube covers {covered} px");
        // And the same holds in the written file.
        let dir = std::env::temp_dir().join(format!("sheen-orient-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(if format == Format::Png {
            "o.png"
        } else {
            "o.exr"
        });
        img.save(&path).unwrap();
        let back = Image::load(&path).unwrap();
        assert_eq!(back.pixel(48, 12)[3], 1.0);
        assert_eq!(back.pixel(16, 36)[3], 0.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
