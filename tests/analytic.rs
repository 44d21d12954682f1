//! The analytic backend against independent expectations: hand-computed pixels, the CPU
//! reference on a fine tessellation within a derived bound, and the convergence of each
//! technique (and of the distributed lights' quadrature) towards it.

mod common;
use common::*;
use sheen::compare::{compare, interior_mask};
use sheen::image::{Format, Image};
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::f64::consts::PI;

fn analytic(scene: &Scene, ss: u32) -> Image {
    Renderer::new(&RenderOptions {
        backend: Backend::Analytic,
        supersample: ss,
        ..RenderOptions::default()
    })
    .unwrap()
    .render(scene, Format::Exr)
    .unwrap_or_else(|e| panic!("analytic render failed: {e}"))
    .image
}

/// Orthographic, looking down -z at the origin; `view_height` 2.4 over `n` pixels.
fn front_view(n: u32) -> String {
    format!(
        r#"
[output]
width = {n}
height = {n}
[camera]
position = [0.0, 0.0, 5.0]
projection = "orthographic"
view_height = 2.4
[ambient]
intensity = [0.1, 0.1, 0.1]
"#
    )
}

/// A sphere with a highlight: point light up and to the right, no attenuation.
fn highlight_sphere(n: u32, s: u32, shading: &str, shininess: f64) -> Scene {
    scene(&format!(
        r#"{}
[[light]]
type = "point"
position = [2.0, 2.5, 4.0]
intensity = [1.0, 1.0, 1.0]
[[object]]
mesh = "sphere"
subdivisions = {s}
shading = "{shading}"
[object.material]
ka = [1.0, 1.0, 1.0]
kd = [0.6, 0.6, 0.6]
ks = [0.3, 0.3, 0.3]
shininess = {shininess}
"#,
        front_view(n)
    ))
}

/// Max abs RGB difference over pixels whose ray meets the unit sphere at incidence
/// cos α >= 0.5 (orthographic: pixel centre radius ρ <= sqrt(3)/2), the region the bound
/// below covers.
fn max_err_central(a: &Image, b: &Image, n: u32) -> f64 {
    let mut worst = 0.0f64;
    for y in 0..n {
        for x in 0..n {
            let px = |i: u32| -1.2 + (f64::from(i) + 0.5) * 2.4 / f64::from(n);
            let rho = px(x).hypot(px(y));
            if rho > 0.75f64.sqrt() {
                continue;
            }
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            for c in 0..3 {
                worst = worst.max(f64::from((p[c] - q[c]).abs()));
            }
        }
    }
    worst
}

#[test]
fn analytic_agrees_with_the_cpu_reference_on_a_fine_sphere_within_the_derived_bound() {
    // The bound. A UV sphere of s segments has angular steps h = 2π/s both ways. A facet
    // lies within the sagitta δ = 1 - cos(h/√2) <= h²/4 of the sphere (its corners are at
    // most h/√2 from its centre). Through a pixel at incidence α (cos α >= 1/2 here) the
    // facet's point is within δ/cos α <= 2δ of the sphere's along the ray, which moves the
    // surface point by δ tan α <= √3 δ across it; Phong's renormalised interpolation of the
    // exact vertex normals is within h²/4 of the exact normal across a facet. The vertices
    // are snapped to 1/256 pixel for coverage, a shift of at most half that, p = 2.4/(512 n)
    // in world units, which turns the normal by at most p / cos α = 2p. So the normal is off
    // by Δn <= (√3 + 1) h²/4 + 2p radians and the point by ΔP <= 2δ + 2p. The equation
    // changes with the normal by at most G = I_p (K_d + 2 n K_s) per radian (N.L and R.V
    // turn at most 1 and 2 radians per radian, x^n has slope <= n), and with the point by
    // G / D per unit, D >= 4 the light's distance. The bound is G (Δn + ΔP / D).
    let (n, s, shininess) = (64u32, 256u32, 8.0);
    let h = 2.0 * PI / f64::from(s);
    let delta = h * h / 4.0;
    let snap = 2.4 / (512.0 * f64::from(n));
    let g = 0.6 + 2.0 * shininess * 0.3;
    let bound = g * ((3f64.sqrt() + 1.0) * delta + 2.0 * snap + (2.0 * delta + 2.0 * snap) / 4.0);
    let scene = highlight_sphere(n, s, "phong", shininess);
    let truth = analytic(&scene, 1);
    let reference = cpu(&scene, Format::Exr);
    let err = max_err_central(&reference, &truth, n);
    println!("fine sphere (s = {s}): max error {err:.2e}, derived bound {bound:.2e}");
    assert!(
        err <= bound,
        "max error {err:.3e} exceeds the derived bound {bound:.3e}"
    );
    // And the coverage: the tessellation is inscribed, so it can only lose silhouette
    // pixels, never gain them, and none away from the silhouette.
    let c = compare(&reference, &truth).unwrap();
    assert_eq!(c.coverage_mismatch_interior, 0);
    let gained = (0..n * n)
        .filter(|&i| {
            let (x, y) = (i % n, i / n);
            reference.pixel(x, y)[3] > 0.0 && truth.pixel(x, y)[3] == 0.0
        })
        .count();
    assert_eq!(gained, 0);
}

fn sci(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Interior RMSE of a CPU render against the analytic image.
fn interior_rmse(scene: &Scene, truth: &Image) -> f64 {
    compare(&cpu(scene, Format::Exr), truth)
        .unwrap()
        .interior
        .rmse
}

#[test]
fn error_falls_with_tessellation_and_phong_beats_gouraud_beats_flat() {
    let n = 96;
    let steps = [8u32, 16, 32, 64];
    let truth = analytic(&highlight_sphere(n, 8, "phong", 32.0), 1);
    let mut table = Vec::new();
    for shading in ["flat", "gouraud", "phong"] {
        let errs: Vec<f64> = steps
            .iter()
            .map(|&s| interior_rmse(&highlight_sphere(n, s, shading, 32.0), &truth))
            .collect();
        table.push(errs);
    }
    let [flat, gouraud, phong] = [&table[0], &table[1], &table[2]];
    for (name, e) in [("gouraud", gouraud), ("phong", phong)] {
        assert!(
            e.windows(2).all(|w| w[1] < w[0]),
            "{name}: error must fall as s doubles: {e:?}"
        );
    }
    for i in 0..steps.len() {
        assert!(
            phong[i] < gouraud[i] && gouraud[i] < flat[i],
            "s = {}: phong {:.3e}, gouraud {:.3e}, flat {:.3e}",
            steps[i],
            phong[i],
            gouraud[i],
            flat[i]
        );
    }
    // Observed order of Phong in the tessellation step h ∝ 1/s: log2(e(s) / e(2s)).
    let orders: Vec<f64> = phong.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("interior RMSE vs analytic, s = {steps:?}");
    println!("  flat    {}", sci(flat));
    println!("  gouraud {}", sci(gouraud));
    println!("  phong   {}", sci(phong));
    println!("  phong order per doubling: {orders:.2?}");
    let last = orders[orders.len() - 1];
    assert!(
        (1.6..=2.6).contains(&last),
        "Phong's order in h should be about 2, measured {orders:.2?}"
    );
}

/// Orthographic, straight down on the plane: 65 x 65 pixels, the centre pixel at (0, 0, 0).
fn under_panel(samples: u32, shading: &str) -> Scene {
    scene(&format!(
        r#"
[output]
width = 65
height = 65
[camera]
position = [0.0, 5.0, 0.0]
up = [0.0, 0.0, -1.0]
projection = "orthographic"
view_height = 2.0
[ambient]
intensity = [0.0, 0.0, 0.0]
[[light]]
type = "rect"
center = [0.0, 1.0, 0.0]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [0.0, 0.0, 1.0]
samples = {samples}
[[object]]
mesh = "plane"
subdivisions = 4
shading = "{shading}"
[object.material]
kd = [0.5, 0.5, 0.5]
ks = [0.0, 0.0, 0.0]
"#
    ))
}

#[test]
fn rect_light_sample_error_falls_against_the_exact_polygon_irradiance() {
    let truth = analytic(&under_panel(1, "phong"), 1);
    // The centre pixel, by the closed form for a parallel square of side 2a at height h
    // centred above the point: F = 4 (1/2π) 2 X/sqrt(1+X²) atan(X/sqrt(1+X²)), X = a/h.
    let x: f64 = 0.5;
    let r = x / (1.0 + x * x).sqrt();
    let f = 4.0 * 2.0 * r * r.atan() / (2.0 * PI);
    let expect = 0.5 * PI * f; // K_d I_p π F / area, area 1
    let centre = f64::from(truth.pixel(32, 32)[0]);
    assert!((centre - expect).abs() < 1e-6, "{centre} vs {expect}");
    let counts = [1u32, 4, 16, 64, 256];
    let errs: Vec<f64> = counts
        .iter()
        .map(|&n| {
            compare(&cpu(&under_panel(n, "phong"), Format::Exr), &truth)
                .unwrap()
                .all
                .rmse
        })
        .collect();
    println!("rect samples {counts:?}: RMSE vs exact {}", sci(&errs));
    assert!(errs.windows(2).all(|w| w[1] < w[0]), "{errs:?}");
    // The midpoint rule on a smooth integrand: error ∝ 1/samples (h² with h ∝ 1/√samples),
    // so each factor of 4 in samples gains about 4; at least 3 is required.
    let gains: Vec<f64> = errs.windows(2).map(|w| w[0] / w[1]).collect();
    assert!(gains[1..].iter().all(|&g| g > 3.0), "{gains:.2?}");
    assert!(errs[4] < 2e-4, "{errs:?}");
}

#[test]
fn torus_from_above_covers_the_annulus_with_exact_normals() {
    let text = r#"
[output]
width = 64
height = 64
[camera]
position = [0.0, 5.0, 0.0]
up = [0.0, 0.0, -1.0]
projection = "orthographic"
view_height = 2.8
[ambient]
intensity = [0.0, 0.0, 0.0]
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
intensity = [1.0, 1.0, 1.0]
[[object]]
mesh = "torus"
[object.material]
kd = [1.0, 1.0, 1.0]
ks = [0.0, 0.0, 0.0]
"#;
    let img = analytic(&scene(text), 1);
    for y in 0..64 {
        for x in 0..64 {
            let w = |i: u32| -1.4 + (f64::from(i) + 0.5) * 2.8 / 64.0;
            let rho = w(x).hypot(w(y));
            let p = img.pixel(x, y);
            let inside = (0.75..=1.25).contains(&rho);
            assert_eq!(p[3] == 1.0, inside, "pixel ({x}, {y}) at radius {rho}");
            if inside {
                // The top of the tube seen from above: with q = ρ - 1 the offset from the
                // tube's centre line, N = (q, sqrt(r² - q²)) / r in (radial, y), so the
                // diffuse term under light from +y is N.y = sqrt(r² - q²) / r.
                let q = rho - 1.0;
                let expect = (0.0625 - q * q).max(0.0).sqrt() / 0.25;
                assert!(
                    (f64::from(p[0]) - expect).abs() < 1e-5,
                    "({x}, {y}): {} vs {expect}",
                    p[0]
                );
            }
        }
    }
}

#[test]
fn supersampling_gives_fractional_coverage_at_silhouettes_only() {
    let scene = highlight_sphere(32, 8, "phong", 8.0);
    let one = analytic(&scene, 1);
    let four = analytic(&scene, 4);
    let lin = four.linear();
    let fractional = lin
        .chunks_exact(4)
        .filter(|p| p[3] > 0.0 && p[3] < 1.0)
        .count();
    assert!(fractional > 0);
    // Interior pixels keep full coverage, and the centre pixel changes only by shading
    // averaged over its area (small on a smooth surface).
    let mask = interior_mask(&one.linear(), 32, 32);
    for (i, inner) in mask.iter().enumerate() {
        if *inner {
            assert_eq!(lin[i * 4 + 3], 1.0);
        }
    }
    let (a, b) = (one.pixel(16, 16), four.pixel(16, 16));
    assert!((a[0] - b[0]).abs() < 0.02, "{a:?} {b:?}");
}

#[test]
fn obj_scenes_are_refused_naming_the_object() {
    let s = scene(
        r#"
[[object]]
mesh = "sphere"
[[object]]
mesh = "pyramid.obj"
"#,
    );
    let e = Renderer::new(&RenderOptions {
        backend: Backend::Analytic,
        ..RenderOptions::default()
    })
    .unwrap()
    .render(&s, Format::Png)
    .err()
    .expect("an OBJ scene is refused")
    .to_string();
    assert!(
        e.ends_with(
            "object[1].mesh: \"pyramid.obj\": the analytic backend draws only built-in shapes"
        ),
        "{e}"
    );
}

#[test]
fn each_pixel_sees_the_object_a_fine_tessellation_shows_in_perspective() {
    // Ambient only, one colour per object, so the colour names the object a pixel sees.
    // Overlapping shapes, a tilted perspective view and a plane seen from above test the ray
    // set-up, the object-space transforms and nearest-hit selection against the rasterizer.
    let obj = |mesh: &str, t: [f64; 3], r: [f64; 3], s: f64, c: [f64; 3]| {
        format!(
            "[[object]]\nmesh = \"{mesh}\"\nsubdivisions = 256\ntranslate = {t:?}\n\
             rotate_degrees = {r:?}\nscale = [{s}, {s}, {s}]\n[object.material]\nka = {c:?}\n\
             kd = [0.0, 0.0, 0.0]\nks = [0.0, 0.0, 0.0]\n"
        )
    };
    let text = [
        "[output]\nwidth = 80\nheight = 60\n[camera]\nposition = [1.5, 2.5, 5.0]\n\
         fov_y_degrees = 40.0\n[ambient]\nintensity = [1.0, 1.0, 1.0]\n"
            .to_string(),
        obj(
            "plane",
            [0.0, -1.0, 0.0],
            [0.0, 20.0, 0.0],
            3.0,
            [1.0, 0.0, 0.0],
        ),
        obj(
            "cube",
            [-0.8, -0.4, -0.5],
            [0.0, 30.0, 10.0],
            0.6,
            [0.0, 1.0, 0.0],
        ),
        obj("sphere", [0.3, 0.0, 0.2], [0.0; 3], 0.8, [0.0, 0.0, 1.0]),
        obj(
            "torus",
            [0.6, 0.1, 0.6],
            [70.0, 0.0, 20.0],
            1.0,
            [1.0, 1.0, 0.0],
        ),
    ]
    .concat();
    let s = scene(&text);
    let truth = analytic(&s, 1);
    let raster = cpu(&s, Format::Exr);
    let (w, h) = (80i64, 60i64);
    let colour = |img: &Image, x: i64, y: i64| img.pixel(x as u32, y as u32);
    let mut checked = 0;
    let mut seen = std::collections::HashMap::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            // Only where the truth's 3x3 neighbourhood shows one object: a fine tessellation
            // may move an edge by a fraction of a pixel, never further.
            let c = colour(&truth, x, y);
            let uniform = (-1..=1).all(|dy| (-1..=1).all(|dx| colour(&truth, x + dx, y + dy) == c));
            if !uniform {
                continue;
            }
            checked += 1;
            *seen.entry(c.map(f32::to_bits)).or_insert(0) += 1;
            assert_eq!(colour(&raster, x, y), c, "pixel ({x}, {y})");
        }
    }
    assert!(checked > 2000, "{checked}");
    // Every object and the background are seen somewhere.
    assert_eq!(seen.len(), 5, "{seen:?}");
    assert!(seen.values().all(|&n| n >= 30), "{seen:?}");
}
