//! Stiff and extreme inputs: every case of `cases.rs` rendered on the GPU (f32, validation on)
//! and by the f64 reference, with every pixel of both checked finite and in [0, 1] and the
//! difference held to the case's stated bound; plus hand-computed values, invariance under
//! translation and scale, depth resolution, huge meshes and images.
//!
//! `cargo test --release --test stability -- --ignored write_stability_table` measures every
//! case again and writes `docs/stability.md`.

#[path = "stability/cases.rs"]
mod cases;
mod common;

use cases::*;
use common::*;
use sheen::compare::{compare, Comparison};
use sheen::image::{Format, Image};
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::path::PathBuf;

/// The GPU (validation on) and CPU renderers, created once per test.
struct Backends {
    gpu: Renderer,
    cpu: Renderer,
}

impl Backends {
    fn new() -> Self {
        let gpu = Renderer::new(&RenderOptions {
            backend: Backend::Gpu,
            validate: true,
            ..RenderOptions::default()
        })
        .unwrap_or_else(|e| {
            panic!("cannot create the Vulkan renderer ({e}); install mesa-vulkan-drivers, libvulkan1 and vulkan-validationlayers")
        });
        let cpu = Renderer::new(&RenderOptions {
            backend: Backend::Cpu,
            ..RenderOptions::default()
        })
        .expect("the CPU backend needs nothing");
        Backends { gpu, cpu }
    }

    fn gpu(&self, s: &Scene, f: Format, what: &str) -> Image {
        let img = self
            .gpu
            .render(s, f)
            .unwrap_or_else(|e| panic!("GPU render failed: {e}"))
            .image;
        assert_stored_values(&img, &format!("GPU, {what}"));
        img
    }

    fn cpu(&self, s: &Scene, what: &str) -> Image {
        let img = self.cpu.render(s, Format::Exr).expect("CPU render").image;
        assert_stored_values(&img, &format!("CPU, {what}"));
        img
    }
}

/// Every channel of every pixel is a finite number in [0, 1]: no NaN or infinity stored.
fn assert_stored_values(img: &Image, who: &str) {
    let bad = img
        .linear()
        .iter()
        .position(|x| !(x.is_finite() && (0.0..=1.0).contains(x)));
    if let Some(i) = bad {
        panic!(
            "{who}: pixel {} channel {} holds {}",
            i / 4,
            i % 4,
            img.linear()[i]
        );
    }
}

/// GPU vs reference on one case.
struct Measured {
    cmp: Comparison,
    /// Largest per-pixel channel difference over the pixels compared.
    max_abs: f64,
    /// Pixels compared (interior, or all when nothing is interior).
    pixels: usize,
    /// Of those, how many exceed the bound.
    over: usize,
}

fn scene_of(text: &str) -> Scene {
    scene(text)
}

fn measure(b: &Backends, case: &Case) -> Measured {
    let s = scene_of(&case.text);
    let (g, c) = (b.gpu(&s, Format::Exr, &case.name), b.cpu(&s, &case.name));
    let cmp = compare(&g, &c).expect("same size");
    let (lg, lc) = (g.linear(), c.linear());
    let interior_g = sheen::compare::interior_mask(&lg, g.width, g.height);
    let interior_c = sheen::compare::interior_mask(&lc, c.width, c.height);
    let any_interior = cmp.interior.pixels > 0;
    let (mut max_abs, mut pixels, mut over) = (0.0f64, 0, 0);
    for i in 0..g.len() {
        if any_interior && !(interior_g[i] && interior_c[i]) {
            continue;
        }
        let d = (0..4)
            .map(|k| f64::from((lg[i * 4 + k] - lc[i * 4 + k]).abs()))
            .fold(0.0, f64::max);
        max_abs = max_abs.max(d);
        pixels += 1;
        if d > case.bound {
            over += 1;
        }
    }
    Measured {
        cmp,
        max_abs,
        pixels,
        over,
    }
}

fn check(cases: &[Case]) {
    let b = Backends::new();
    for case in cases {
        let m = measure(&b, case);
        assert!(m.pixels > 0, "{}: nothing compared", case.name);
        assert!(
            m.over <= case.outliers && m.cmp.coverage_mismatch_interior == 0,
            "{}: {} of {} px beyond {:.1e} (max {:.3e}, {} allowed), {} interior coverage mismatches; expected: {}",
            case.name,
            m.over,
            m.pixels,
            case.bound,
            m.max_abs,
            case.outliers,
            m.cmp.coverage_mismatch_interior,
            case.expect
        );
    }
}

fn rgb(img: &Image, x: u32, y: u32) -> [f64; 3] {
    let p = img.pixel(x, y);
    [p[0], p[1], p[2]].map(f64::from)
}

fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        assert!(
            (a[k] - b[k]).abs() <= tol,
            "{what}: channel {k}: {:?} vs expected {:?}",
            a,
            b
        );
    }
}

#[test]
fn specular_exponents_from_0_to_1e6() {
    check(&specular_cases());
}

#[test]
fn highlight_peaks_for_exponents_1e3_to_1e6() {
    check(&highlight_cases());
    // The reference itself against the hand value: K_a = K_d = 0, K_s = 1, so I = S = 1/e.
    let b = Backends::new();
    for model in ["phong", "blinn"] {
        for n in [1e3, 1e6] {
            let t = highlight_angle(model, n);
            let s = scene_of(&plane_top_down(
                "phong",
                &highlight_material(n, model),
                &directional([t.sin(), -t.cos(), 0.0]),
            ));
            let img = b.cpu(&s, "highlight");
            let e = (-1.0f64).exp();
            assert_close(rgb(&img, 7, 19), [e; 3], 1e-6, &format!("{model} n = {n}"));
        }
    }
}

#[test]
fn angles_at_and_past_the_limits() {
    let cases = angle_cases();
    check(&cases);
    // Hand-computed: K_a = 1, I_a = 0.1, K_d = K_s = 0.5, n = 0, V = N = +y everywhere.
    let b = Backends::new();
    let m = "kd = [0.5, 0.5, 0.5]\nks = [0.5, 0.5, 0.5]\nshininess = 0.0";
    for (dir, expect) in [
        ([1.0, 0.0, 0.0], 0.1),
        ([1.0, 1e-7, 0.0], 0.1),
        ([0.0, 1.0, 0.0], 0.1),
        // N.L = 1e-4/|(1, -1e-4, 0)|, S = 1 (n = 0): 0.1 + 0.5 N.L + 0.5.
        (
            [1.0, -1e-4, 0.0],
            0.1 + 0.5 * 1e-4 / (1.0f64 + 1e-8).sqrt() + 0.5,
        ),
    ] {
        for shading in ["flat", "gouraud", "phong"] {
            let s = scene_of(&plane_top_down(shading, m, &directional(dir)));
            for img in [b.gpu(&s, Format::Exr, "s"), b.cpu(&s, "s")] {
                for (x, y) in [(16, 16), (3, 28), (29, 2)] {
                    assert_close(
                        rgb(&img, x, y),
                        [expect; 3],
                        1e-6,
                        &format!("{dir:?} {shading}"),
                    );
                }
            }
        }
    }
}

#[test]
fn attenuation_and_intensity_extremes() {
    check(&attenuation_cases());
    // Hand-computed: K_a = 1, I_a = 0.1, K_d = (1, 0, 0.5), K_s = (0, 0, 0.5).
    let b = Backends::new();
    let m = "ka = [1.0, 1.0, 1.0]\nkd = [1.0, 0.0, 0.5]\nks = [0.0, 0.0, 0.5]\nshininess = 8.0";
    let point = |pos: &str, att: &str, i: &str| {
        format!(
            "[[light]]\ntype = \"point\"\nposition = {pos}\nintensity = {i}\nattenuation = {att}"
        )
    };
    for (light, at, expect) in [
        // f_att = 1e30: lit channels store 1, green (K_d = K_s = 0) stays at ambient.
        (
            point("[0.0, 1.0, 0.0]", "[1e-30, 0.0, 0.0]", "[1.0, 1.0, 1.0]"),
            (16, 16),
            [1.0, 0.1, 1.0],
        ),
        (
            point("[0.0, 1.0, 0.0]", "[1e-40, 0.0, 1e-45]", "[1.0, 1.0, 1.0]"),
            (5, 20),
            [1.0, 0.1, 1.0],
        ),
        (
            point(
                "[0.0, 1.0, 0.0]",
                "[1.0, 0.0, 0.0]",
                "[3.4028234e38, 3.4028234e38, 3.4028234e38]",
            ),
            (30, 1),
            [1.0, 0.1, 1.0],
        ),
        (
            point("[0.0, 1.0, 0.0]", "[3e38, 0.0, 0.0]", "[1.0, 1.0, 1.0]"),
            (16, 16),
            [0.1, 0.1, 0.1],
        ),
        (
            point(
                "[0.0, 1.0, 0.0]",
                "[1.0, 0.0, 1e-40]",
                "[1e-40, 1e-40, 1e-40]",
            ),
            (16, 16),
            [0.1, 0.1, 0.1],
        ),
    ] {
        for shading in ["flat", "gouraud", "phong"] {
            let s = scene_of(&plane_top_down(shading, m, &light));
            for img in [b.gpu(&s, Format::Exr, "s"), b.cpu(&s, "s")] {
                assert_close(rgb(&img, at.0, at.1), expect, 1e-6, &light);
            }
        }
    }
    // A light exactly on the surface, at the plane's vertex (-0.5, 0, -0.5), K_c = 0: Gouraud
    // shades that vertex at d = 0 exactly, f_att = +inf, so it stores 1 in red and blue
    // (K_d, K_s > 0) and keeps green at the ambient 0.1 (0 x inf = 0); its neighbours see the
    // light in their plane (N.L = 0) and get 0.1. Pixel (5, 5) lies 0.008 from the vertex in x
    // and z, so it carries ~97% of the vertex's colour.
    let s = scene_of(&plane_top_down(
        "gouraud",
        m,
        &point("[-0.5, 0.0, -0.5]", "[0.0, 0.0, 1.0]", "[1.0, 1.0, 1.0]"),
    ));
    for img in [b.gpu(&s, Format::Exr, "s"), b.cpu(&s, "s")] {
        let p = rgb(&img, 5, 5);
        assert!(
            p[0] > 0.9 && p[2] > 0.9 && (p[1] - 0.1).abs() < 1e-6,
            "{p:?}"
        );
    }
}

/// The same scene with every position scaled by `k` and moved by `t` along (1, 1, 1).
fn placed(t: f64, k: f64) -> Scene {
    let p = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x * k + t, y * k + t, z * k + t);
    let text = format!(
        r#"
[output]
width = 64
height = 48
[camera]
position = {eye}
look_at = {at}
near = {near:?}
far = {far:?}
[[light]]
type = "point"
position = {light}
[[light]]
type = "directional"
direction = [-1.0, -0.5, -0.8]
intensity = [0.3, 0.3, 0.3]
[[object]]
mesh = "sphere"
subdivisions = 16
shading = "phong"
translate = {sphere}
scale = [{k:?}, {k:?}, {k:?}]
[object.material]
ks = [0.6, 0.6, 0.6]
shininess = 30.0
[[object]]
mesh = "plane"
subdivisions = 4
shading = "gouraud"
translate = {plane}
scale = [{s3:?}, {k:?}, {s3:?}]
"#,
        eye = p(0.5, 1.0, 4.0),
        at = p(0.0, -0.3, 0.0),
        light = p(2.0, 2.5, 3.0),
        sphere = p(0.0, 0.0, 0.0),
        plane = p(0.0, -1.0, 0.0),
        near = 0.1 * k,
        far = 100.0 * k,
        s3 = 3.0 * k,
    );
    Scene::from_toml(&text, None).expect("placed scene parses")
}

/// Largest difference over pixels interior to both images, and interior coverage mismatches.
fn diff(a: &Image, b: &Image) -> (f64, usize) {
    let c = compare(a, b).expect("same size");
    (c.interior.max_abs, c.coverage_mismatch_interior)
}

/// Bound on |image(T) - image(0)| for translations up to 1e6: positions are made camera-relative
/// in f64 (ulp(1e6) = 1.2e-10), so what reaches f32 is the same small numbers; the residue is a
/// few f32 ulps of the stored values.
const TRANSLATION_BOUND: f64 = 1e-5;

#[test]
fn far_from_the_origin_the_image_is_the_same() {
    let b = Backends::new();
    let (g0, c0) = (
        b.gpu(&placed(0.0, 1.0), Format::Exr, "at the origin"),
        b.cpu(&placed(0.0, 1.0), "at the origin"),
    );
    for t in [1e4, 1e5, 1e6] {
        let s = placed(t, 1.0);
        for (name, img, base) in [
            ("GPU", b.gpu(&s, Format::Exr, "s"), &g0),
            ("CPU", b.cpu(&s, "s"), &c0),
        ] {
            let (d, mismatch) = diff(&img, base);
            assert!(
                d <= TRANSLATION_BOUND && mismatch == 0,
                "{name} at {t:e}: max {d:.3e}, {mismatch} coverage mismatches"
            );
        }
    }
}

/// Scaling every length by k (attenuation [1, 0, 0] is scale-free) changes only rounding.
const SCALE_BOUND: f64 = 1e-5;

#[test]
fn scaled_by_1e_minus_4_and_1e4_the_image_is_the_same() {
    let b = Backends::new();
    let (g0, c0) = (
        b.gpu(&placed(0.0, 1.0), Format::Exr, "at the origin"),
        b.cpu(&placed(0.0, 1.0), "at the origin"),
    );
    for k in [1e-4, 1e4] {
        let s = placed(0.0, k);
        for (name, img, base) in [
            ("GPU", b.gpu(&s, Format::Exr, "s"), &g0),
            ("CPU", b.cpu(&s, "s"), &c0),
        ] {
            let (d, mismatch) = diff(&img, base);
            assert!(
                d <= SCALE_BOUND && mismatch == 0,
                "{name} scaled {k:e}: max {d:.3e}, {mismatch} coverage mismatches"
            );
        }
    }
}

/// Two planes facing the eye, at distance `far_d` and `far_d - gap`, near = 1e-3, far = 1e3
/// (ratio 1e-6). Ambient only: the far one red, the near one green. Returns the pixels where
/// the far plane wins, on the GPU and on the CPU.
fn z_fight(b: &Backends, far_d: f64, gap: f64) -> (usize, usize) {
    let plane = |z: f64, c: &str| {
        format!(
            "[[object]]\nmesh = \"plane\"\nsubdivisions = 3\nshading = \"flat\"\nrotate_degrees = [90.0, 0.0, 0.0]\ntranslate = [0.0, 0.0, {z:?}]\nscale = [{s:?}, 1.0, {s:?}]\n[object.material]\nka = {c}\nkd = [0.0, 0.0, 0.0]\nks = [0.0, 0.0, 0.0]\n",
            s = far_d
        )
    };
    let text = format!(
        "[output]\nwidth = 32\nheight = 32\n[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nnear = 1e-3\nfar = 1e3\n[ambient]\nintensity = [1.0, 1.0, 1.0]\n{}{}",
        plane(-far_d, "[1.0, 0.0, 0.0]"),
        plane(-far_d + gap, "[0.0, 1.0, 0.0]")
    );
    let s = scene_of(&text);
    let red = |img: &Image| {
        (0..img.len() as u32)
            .filter(|&i| img.pixel(i % 32, i / 32)[0] > 0.5)
            .count()
    };
    (red(&b.gpu(&s, Format::Exr, "s")), red(&b.cpu(&s, "s")))
}

/// The smallest gap (halving from `far_d / 100`) at which no pixel z-fights, on the GPU.
fn smallest_resolved_gap(b: &Backends, far_d: f64) -> f64 {
    let mut gap = far_d / 100.0;
    while gap > far_d * 1e-9 && z_fight(b, far_d, gap / 2.0).0 == 0 {
        gap /= 2.0;
    }
    gap
}

#[test]
fn reverse_z_resolves_close_surfaces_far_away() {
    let b = Backends::new();
    // Reverse-Z D32_SFLOAT stores depth ~ near/z with f32's relative precision, so a gap of
    // 1e-5 of the distance resolves with a wide margin; the measured limit (docs/stability.md)
    // is what the f32 vertex positions themselves allow.
    for far_d in [10.0, 500.0] {
        let (gpu, cpu) = z_fight(&b, far_d, far_d * 1e-5);
        assert_eq!(
            (gpu, cpu),
            (0, 0),
            "z-fighting at {far_d} with gap {}",
            far_d * 1e-5
        );
    }
    // And the test can fail: the far plane really is behind, not hidden by accident.
    let (gpu, _) = z_fight(&b, 500.0, -1.0);
    assert_eq!(
        gpu,
        32 * 32,
        "swapping the planes must show the red one everywhere"
    );
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-stability-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn degenerate_and_extreme_geometry() {
    let dir = temp("geometry");
    check(&geometry_cases(&dir));
    // Non-unit file normals give exactly the image of unit ones.
    let b = Backends::new();
    let quad = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n";
    std::fs::write(
        dir.join("unit.obj"),
        format!("{quad}vn 0.6 0 0.8\nf 1//1 2//1 3//1 4//1\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("long.obj"),
        format!("{quad}vn 3 0 4\nf 1//1 2//1 3//1 4//1\n"),
    )
    .unwrap();
    let s = |f: &str| {
        let text = cases_front(&dir.join(f));
        scene_of(&text)
    };
    assert_eq!(
        b.cpu(&s("unit.obj"), "unit.obj"),
        b.cpu(&s("long.obj"), "long.obj")
    );
    assert_eq!(
        b.gpu(&s("unit.obj"), Format::Exr, "unit.obj"),
        b.gpu(&s("long.obj"), Format::Exr, "long.obj")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn cases_front(obj: &std::path::Path) -> String {
    format!(
        "[output]\nwidth = 32\nheight = 32\n[camera]\nposition = [0.0, 0.0, 3.0]\n[[light]]\ntype = \"point\"\nposition = [1.0, 2.0, 3.0]\n[[object]]\nmesh = {:?}\nshading = \"phong\"\nnormals = \"file\"\n",
        obj.display().to_string()
    )
}

#[test]
fn a_mesh_of_two_million_triangles() {
    // A UV sphere of 1448 segments: 1448 x 724 polygons, 2,093,808 triangles, most smaller
    // than a pixel at 64 x 64. Expected: the same image as the reference, within the f32
    // bound, and coverage agreeing away from the silhouette.
    let (d, mismatch) = two_million_triangles(&Backends::new());
    assert!(
        d <= F32_BOUND && mismatch == 0,
        "max {d:.3e}, {mismatch} mismatches"
    );
}

/// Renders the 2,093,808-triangle sphere on both sides: (max interior difference, interior
/// coverage mismatches).
fn two_million_triangles(b: &Backends) -> (f64, usize) {
    let s = scene_of(
        &sphere(
            "gouraud",
            "kd = [0.6, 0.4, 0.3]\nks = [0.5, 0.5, 0.5]",
            "[[light]]\ntype = \"point\"\nposition = [2.0, 2.5, 3.0]",
        )
        .replace("subdivisions = 24", "subdivisions = 1448"),
    );
    let r = b.gpu.render(&s, Format::Exr).expect("GPU render");
    assert_eq!(r.report.triangles, 2_093_808);
    assert_stored_values(&r.image, "GPU, 2M triangles");
    diff(&r.image, &b.cpu(&s, "2M triangles"))
}

#[test]
fn image_sizes_and_counts() {
    check(&count_cases());
}

/// The largest image the suite renders: 4096 x 4096 PNG-format (64 MiB of RGBA8, the same
/// again of depth). The 16384 limit itself needs 1 GiB per target and minutes on lavapipe's
/// two cores; its error path beyond the limit is checked instead.
#[test]
fn a_4096_square_image_and_an_error_beyond_the_limit() {
    let b = Backends::new();
    // Ambient only over a plane filling the view: every pixel K_a I_a = (0.2, 0.4, 0.6).
    let text = plane_top_down(
        "flat",
        "ka = [0.2, 0.4, 0.6]\nkd = [0.0, 0.0, 0.0]\nks = [0.0, 0.0, 0.0]",
        "[ambient]\nintensity = [1.0, 1.0, 1.0]",
    )
    .replace("[ambient]\nintensity = [0.1, 0.1, 0.1]\n", "")
    .replace("width = 32\nheight = 32", "width = 4096\nheight = 4096")
    .replace("view_height = 1.5", "view_height = 1.9");
    let img = b.gpu(&scene_of(&text), Format::Png, "4096 square");
    let expect = [51u8, 102, 153, 255];
    let bytes = img.rgba8();
    assert_eq!(bytes.len(), 4096 * 4096 * 4);
    let wrong = bytes.chunks_exact(4).filter(|p| *p != expect).count();
    assert_eq!(wrong, 0, "pixels other than K_a I_a");
    // Beyond 16384 the scene is refused before anything is allocated, naming the key.
    let too_big = Renderer::new(&RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        width: Some(16385),
        ..RenderOptions::default()
    })
    .expect("renderer")
    .render(&scene_of(&text), Format::Png);
    let e = too_big.err().expect("16385 wide must fail").to_string();
    assert!(e.contains("output.width") && e.contains("16385"), "{e}");
}

/// Text for a Markdown table cell: `|` would end the cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// Measures every case and writes `docs/stability.md`.
#[test]
#[ignore = "writes docs/stability.md; run with --ignored write_stability_table"]
fn write_stability_table() {
    let b = Backends::new();
    let dir = temp("table");
    let mut md = String::from(include_str!("stability/header.md"));
    let groups: Vec<(&str, Vec<Case>)> = vec![
        ("Specular exponent", specular_cases()),
        ("Specular highlight peak on every pixel", highlight_cases()),
        ("Angles at and past the limits", angle_cases()),
        ("Attenuation and intensity", attenuation_cases()),
        ("Geometry", geometry_cases(&dir)),
        ("Sizes and counts", count_cases()),
    ];
    for (title, cases) in &groups {
        md.push_str(&format!(
            "\n### {title}\n\n| case | expected | max abs GPU−f64 | px compared | px beyond bound | bound |\n|---|---|---|---|---|---|\n"
        ));
        for case in cases {
            let m = measure(&b, case);
            md.push_str(&format!(
                "| {} | {} | {:.2e} | {} | {} (≤ {}) | {:.1e} |\n",
                cell(&case.name),
                cell(&case.expect),
                m.max_abs,
                m.pixels,
                m.over,
                case.outliers,
                case.bound
            ));
        }
    }
    md.push_str("\n### Coordinates (image vs the same scene at the origin, unscaled)\n\n| case | GPU max abs | CPU max abs | interior coverage mismatches (GPU, CPU) | bound |\n|---|---|---|---|---|\n");
    let (g0, c0) = (
        b.gpu(&placed(0.0, 1.0), Format::Exr, "at the origin"),
        b.cpu(&placed(0.0, 1.0), "at the origin"),
    );
    for (name, t, k, bound) in [
        ("translated 1e4", 1e4, 1.0, TRANSLATION_BOUND),
        ("translated 1e5", 1e5, 1.0, TRANSLATION_BOUND),
        ("translated 1e6", 1e6, 1.0, TRANSLATION_BOUND),
        ("scaled 1e-4", 0.0, 1e-4, SCALE_BOUND),
        ("scaled 1e4", 0.0, 1e4, SCALE_BOUND),
    ] {
        let s = placed(t, k);
        let (dg, mg) = diff(&b.gpu(&s, Format::Exr, "s"), &g0);
        let (dc, mc) = diff(&b.cpu(&s, "s"), &c0);
        md.push_str(&format!(
            "| {name} | {dg:.2e} | {dc:.2e} | {mg}, {mc} | {bound:.1e} |\n"
        ));
    }
    md.push_str("\n### Depth (near 1e-3, far 1e3: ratio 1e-6; reverse-Z, D32_SFLOAT)\n\n| distance | smallest gap resolved on the GPU (halving from distance/100) | relative | gap 1e-5 × distance: far-plane pixels GPU, CPU |\n|---|---|---|---|\n");
    for far_d in [10.0, 100.0, 500.0] {
        let gap = smallest_resolved_gap(&b, far_d);
        let (g, c) = z_fight(&b, far_d, far_d * 1e-5);
        md.push_str(&format!(
            "| {far_d} | {gap:.2e} | {:.1e} | {g}, {c} |\n",
            gap / far_d
        ));
    }
    let t = std::time::Instant::now();
    let (d, mismatch) = two_million_triangles(&b);
    md.push_str(&format!(
        "\n### A large mesh\n\n| case | max abs GPU−f64 | interior coverage mismatches | bound | wall time, both renders |\n|---|---|---|---|---|\n| UV sphere, 1448 segments: 2,093,808 triangles at 64x64, Gouraud | {d:.2e} | {mismatch} | {F32_BOUND:.1e} | {:.1} s |\n",
        t.elapsed().as_secs_f64()
    ));
    md.push_str(include_str!("stability/footer.md"));
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/stability.md");
    sheen::image::write_atomic(&out, md.as_bytes()).expect("docs/ is writable");
    std::fs::remove_dir_all(&dir).unwrap();
}
