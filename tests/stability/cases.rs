//! The stiff and extreme cases, as data: each a scene, the behaviour expected of it, and the
//! bound on |GPU - f64 reference| that the tests assert and `docs/stability.md` tabulates.

use std::path::Path;

/// One GPU-vs-reference case.
pub struct Case {
    /// Short name, unique (the table's first column).
    pub name: String,
    /// What must happen, in words.
    pub expect: String,
    /// Scene TOML (OBJ paths absolute).
    pub text: String,
    /// Bound on the interior max abs error, GPU (f32) vs CPU (f64), EXR values.
    pub bound: f64,
    /// Interior pixels allowed beyond `bound` (a discontinuity the f32 and f64 sides may
    /// put on different pixels), with the reason in `expect`.
    pub outliers: usize,
}

impl Case {
    fn new(name: impl Into<String>, expect: impl Into<String>, text: String, bound: f64) -> Self {
        Case {
            name: name.into(),
            expect: expect.into(),
            text,
            bound,
            outliers: 0,
        }
    }

    fn outliers(mut self, n: usize) -> Self {
        self.outliers = n;
        self
    }
}

/// The default bound: what f32 rounding of a well-conditioned evaluation gives (the parity
/// suite's EXR tolerance).
pub const F32_BOUND: f64 = 1e-4;

/// A sphere under one point light, seen in perspective.
pub fn sphere(shading: &str, material: &str, light: &str) -> String {
    format!(
        r#"
[output]
width = 64
height = 64
[camera]
position = [0.0, 0.0, 4.0]
fov_y_degrees = 40.0
[ambient]
intensity = [0.05, 0.05, 0.05]
{light}
[[object]]
mesh = "sphere"
subdivisions = 24
shading = "{shading}"
[object.material]
{material}
"#
    )
}

const POINT: &str = r#"[[light]]
type = "point"
position = [2.0, 2.5, 3.0]"#;

/// Orthographic, straight down onto the unit plane y = 0 (N = +y, V = +y everywhere):
/// with a directional light every pixel has the same N.L and R.V, so its value is
/// hand-computable.
pub fn plane_top_down(shading: &str, material: &str, light: &str) -> String {
    format!(
        r#"
[output]
width = 32
height = 32
[camera]
position = [0.0, 5.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
projection = "orthographic"
view_height = 1.5
[ambient]
intensity = [0.1, 0.1, 0.1]
{light}
[[object]]
mesh = "plane"
subdivisions = 4
shading = "{shading}"
[object.material]
{material}
"#
    )
}

/// A directional light travelling along `dir`.
pub fn directional(dir: [f64; 3]) -> String {
    format!(
        "[[light]]\ntype = \"directional\"\ndirection = [{:e}, {:e}, {:e}]\nintensity = [1.0, 1.0, 1.0]",
        dir[0], dir[1], dir[2]
    )
}

pub fn specular_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for model in ["phong", "blinn"] {
        for (n, bound, why) in [
            (0.0, F32_BOUND, "S = 1 wherever N.L > 0 (x^0 = 1, not GLSL's undefined pow(0, 0)); S = 0 where N.L <= 0"),
            (1e-3, F32_BOUND, "S = x^0.001 jumps from 0 to ~1 where the specular dot crosses 0: f32 and f64 may put that edge on different pixels"),
            (1e3, exponent_bound(1e3), "a highlight of a few pixels; bound 1e-4 + n x 3e-8"),
            (1e4, exponent_bound(1e4), "a highlight of about a pixel; bound 1e-4 + n x 3e-8"),
            (1e5, exponent_bound(1e5), "highlight narrower than a pixel, may fall between pixel centres; bound 1e-4 + n x 3e-8"),
            (1e6, exponent_bound(1e6), "highlight narrower than a pixel; x^1e6 underflows to 0 away from the peak in both; bound 1e-4 + n x 3e-8"),
        ] {
            for shading in ["flat", "gouraud", "phong"] {
                let material = format!(
                    "kd = [0.6, 0.4, 0.3]\nks = [0.8, 0.8, 0.8]\nshininess = {n:e}\nspecular = \"{model}\""
                );
                let mut c = Case::new(
                    format!("n = {n:e}, {model}, {shading}"),
                    why,
                    sphere(shading, &material, POINT),
                    bound,
                );
                if n == 1e-3 {
                    c = c.outliers(16);
                }
                out.push(c);
            }
        }
    }
    out
}

/// The bound on |S_f32 - S_f64| for exponent n at S ~ 1/e: x^n turns an error dx in x into
/// n x^(n-1) dx. In f32, x near 1 is known to half an ulp (3e-8), and `pow` = exp2(n log2 x)
/// adds an absolute error of the same order in log2 x; so |dS| ~ n x 3e-8 x S, plus the default
/// bound for the rest. (The sphere cases rarely put the peak on a pixel centre; the
/// highlight cases put it on every pixel.)
pub fn exponent_bound(n: f64) -> f64 {
    F32_BOUND + n * 6e-8 * 0.5
}

/// The highlight's peak placed on every pixel: top-down plane, V = N, directional light at
/// angle theta from N so that S = cos(theta)^n = 1/e for Phong (R.V = N.L when V = N) and
/// (N.H)^n = cos(theta/2)^n = 1/e for Blinn. The value is hand-computable: `highlight_value`.
pub fn highlight_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for model in ["phong", "blinn"] {
        for n in [1e3, 1e4, 1e5, 1e6] {
            let theta = highlight_angle(model, n);
            let dir = [theta.sin(), -theta.cos(), 0.0];
            for shading in ["flat", "phong"] {
                out.push(Case::new(
                    format!("highlight peak, n = {n:e}, {model}, {shading}"),
                    format!("S = 1/e on every pixel; |dS| <= n x 3e-8 x S (f32 rounding of x near 1, and pow = exp2(n log2 x) near x = 1): bound 1e-4 + n x 3e-8 = {:.1e}", exponent_bound(n)),
                    plane_top_down(shading, &highlight_material(n, model), &directional(dir)),
                    exponent_bound(n),
                ));
            }
        }
    }
    out
}

/// The light's angle from N that puts S at 1/e for exponent `n`.
pub fn highlight_angle(model: &str, n: f64) -> f64 {
    let phong = (-1.0 / n).exp().acos();
    if model == "blinn" {
        2.0 * phong
    } else {
        phong
    }
}

pub fn highlight_material(n: f64, model: &str) -> String {
    format!("kd = [0.0, 0.0, 0.0]\nks = [1.0, 1.0, 1.0]\nka = [0.0, 0.0, 0.0]\nshininess = {n:e}\nspecular = \"{model}\"")
}

pub fn angle_cases() -> Vec<Case> {
    let m = "kd = [0.5, 0.5, 0.5]\nks = [0.5, 0.5, 0.5]\nshininess = 0.0";
    let mut out = Vec::new();
    for (name, dir, why) in [
        (
            "N.L = 0 exactly",
            [1.0, 0.0, 0.0],
            "ambient only: S = 0 where N.L <= 0 even with n = 0",
        ),
        ("N.L = -1e-7", [1.0, 1e-7, 0.0], "ambient only"),
        (
            "N.L = +1e-4 (grazing light)",
            [1.0, -1e-4, 0.0],
            "ambient + K_d 1e-4 + K_s (n = 0: S = 1)",
        ),
        ("light behind (N.L = -1)", [0.0, 1.0, 0.0], "ambient only"),
    ] {
        for shading in ["flat", "gouraud", "phong"] {
            out.push(Case::new(
                format!("{name}, {shading}"),
                why,
                plane_top_down(shading, m, &directional(dir)),
                F32_BOUND,
            ));
        }
    }
    // R.V exactly 0 and negative: the viewer at 45 degrees, V = (-1, 1, 0)/sqrt2, so
    // R.V = 2 (N.L)(N.V) - L.V. L = V gives 2 (1/2) - 1 = 0; L = (-1, 0.5, 0)/|.| gives
    // 2 (0.447)(0.707) - 0.949 = -0.316.
    for (name, dir) in [
        ("R.V = 0 (L = V at 45 deg)", [1.0, -1.0, 0.0]),
        ("R.V = -0.316", [1.0, -0.5, 0.0]),
    ] {
        for shading in ["flat", "phong"] {
            let text = plane_top_down(
                shading,
                "kd = [0.5, 0.5, 0.5]\nks = [0.5, 0.5, 0.5]\nshininess = 3.0",
                &directional(dir),
            )
            .replace("position = [0.0, 5.0, 0.0]", "position = [-5.0, 5.0, 0.0]");
            out.push(Case::new(
                format!("{name}, {shading}"),
                "S = max(R.V, 0)^n: 0 where R.V <= 0 for n > 0, no NaN from pow of a negative",
                text,
                F32_BOUND,
            ));
        }
    }
    // Viewer at a grazing angle: the plane seen from 1 degree above it.
    for model in ["phong", "blinn"] {
        let text = format!(
            r#"
[output]
width = 64
height = 32
[camera]
position = [0.0, 0.05236, 3.0]
look_at = [0.0, 0.0, 0.0]
fov_y_degrees = 10.0
{POINT}
[[object]]
mesh = "plane"
subdivisions = 16
shading = "phong"
scale = [4.0, 1.0, 4.0]
[object.material]
ks = [0.8, 0.8, 0.8]
shininess = 20.0
specular = "{model}"
"#
        );
        out.push(Case::new(
            format!("viewer 1 deg above the plane, {model}"),
            "V nearly perpendicular to N: finite, parity",
            text,
            F32_BOUND,
        ));
    }
    out
}

pub fn attenuation_cases() -> Vec<Case> {
    let m = "ka = [1.0, 1.0, 1.0]\nkd = [1.0, 0.0, 0.5]\nks = [0.0, 0.0, 0.5]\nshininess = 8.0";
    let point = |pos: &str, att: &str, intensity: &str| {
        format!("[[light]]\ntype = \"point\"\nposition = {pos}\nintensity = {intensity}\nattenuation = {att}")
    };
    let mut out = Vec::new();
    for (name, light, why, outliers) in [
        (
            "K_c = 0, light on the surface",
            point("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]", "[1.0, 1.0, 1.0]"),
            "f_att = +inf at d = 0 stores 1 where K_d or K_s > 0; the green channel (K_d = K_s = 0) stays at ambient (0 x inf = 0)",
            4,
        ),
        (
            "K_c = 0, light 1e-20 above",
            point("[0.0, 1e-20, 0.0]", "[0.0, 0.0, 1.0]", "[1.0, 1.0, 1.0]"),
            "N.L/d^2 ~ 1/d^3 below the light: saturates to 1 there; finite everywhere",
            4,
        ),
        (
            "K_c = 0, light 1e-3 above",
            point("[0.0, 1e-3, 0.0]", "[0.0, 0.0, 1.0]", "[1.0, 1.0, 1.0]"),
            "a 1/d^3 spike one pixel wide; elsewhere h/d^3",
            4,
        ),
        (
            "tiny K = [1e-30, 0, 0]",
            point("[0.0, 1.0, 0.0]", "[1e-30, 0.0, 0.0]", "[1.0, 1.0, 1.0]"),
            "f_att = 1e30: every lit channel stores 1",
            0,
        ),
        (
            "subnormal K = [1e-40, 0, 1e-45]",
            point("[0.0, 1.0, 0.0]", "[1e-40, 0.0, 1e-45]", "[1.0, 1.0, 1.0]"),
            "the GPU may flush the f32 denominator to 0: f_att = 1/FLT_MIN, still stores 1",
            0,
        ),
        (
            "huge K = [3e38, 0, 0]",
            point("[0.0, 1.0, 0.0]", "[3e38, 0.0, 0.0]", "[1.0, 1.0, 1.0]"),
            "f_att ~ 3e-39: ambient only",
            0,
        ),
        (
            "huge K_q = 1e38",
            point("[0.0, 1.0, 0.0]", "[1.0, 0.0, 1e38]", "[1.0, 1.0, 1.0]"),
            "K_q d^2 overflows f32 to inf: f_att = 0 on the GPU, ~1e-38 in f64: ambient only",
            0,
        ),
        (
            "I_p = FLT_MAX",
            point("[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]", "[3.4028234e38, 3.4028234e38, 3.4028234e38]"),
            "I_p (K_d N.L + K_s S) overflows f32: capped at FLT_MAX, stores 1; K_d = K_s = 0 channel stays ambient",
            0,
        ),
        (
            "I_p = FLT_MAX, f_att = 1e-38",
            point("[0.0, 1.0, 0.0]", "[1e38, 0.0, 0.0]", "[3.4028234e38, 3.4028234e38, 3.4028234e38]"),
            "3.4 x (K_d N.L + K_s S): saturates to 1 in both",
            0,
        ),
        (
            "I_p = 1e-40 (subnormal)",
            point("[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]", "[1e-40, 1e-40, 1e-40]"),
            "ambient only (the GPU may flush 1e-40 to 0; |diff| < 1e-39)",
            0,
        ),
        (
            "I_a = FLT_MAX",
            format!(
                "{}\n[ambient]\nintensity = [3.4028234e38, 0.0, 0.0]",
                point("[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]", "[1.0, 1.0, 1.0]")
            ),
            "K_a I_a is finite (K_a <= 1) and stores 1",
            0,
        ),
    ] {
        for shading in ["flat", "gouraud", "phong"] {
            let mut text = plane_top_down(shading, m, &light);
            if light.contains("[ambient]") {
                // The light block carries its own ambient table: drop the default one.
                text = text.replace("[ambient]\nintensity = [0.1, 0.1, 0.1]\n", "");
            }
            out.push(
                Case::new(format!("{name}, {shading}"), why, text, F32_BOUND).outliers(outliers),
            );
        }
    }
    out
}

/// Writes `name` into `dir` and returns its absolute path as a TOML string.
fn obj(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).expect("the temp folder is writable");
    format!("{:?}", p.display().to_string())
}

/// A camera looking down -z at the unit square of z = 0.
fn front(mesh: &str, shading: &str, normals: &str) -> String {
    format!(
        r#"
[output]
width = 48
height = 48
[camera]
position = [0.3, 0.2, 3.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "point"
position = [1.0, 2.0, 3.0]
[[object]]
mesh = {mesh}
shading = "{shading}"
normals = "{normals}"
[object.material]
kd = [0.7, 0.5, 0.3]
ks = [0.4, 0.4, 0.4]
shininess = 16.0
"#
    )
}

pub fn geometry_cases(dir: &Path) -> Vec<Case> {
    let good = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n";
    let files = [
        (
            "degenerate.obj",
            "zero-area, repeated-index and collinear faces beside a good quad",
            format!("{good}v 0.5 0.5 0.5\nv 0.2 0.2 0.2\nv 0.4 0.4 0.4\nf 1 2 3 4\nf 5 5 5\nf 1 1 2\nf 5 6 7\n"),
            "degenerate faces draw nothing (no coverage), have a zero normal and get ambient in flat shading; average normals ignore them",
        ),
        (
            "cancel.obj",
            "two triangles sharing an edge, facing +z and -z",
            "v -1 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nf 1 2 3\nf 1 2 4\n".to_string(),
            "at the shared vertices the averaged normals sum to 0: each takes its first polygon's normal (+z); across the second triangle the interpolated normal passes through 0 (normalize_or_zero: ambient), never NaN",
        ),
        (
            "zero-vn.obj",
            "vn 0 0 0 on every corner",
            format!("{good}vn 0 0 0\nf 1//1 2//1 3//1 4//1\n"),
            "a zero-length file normal falls back to the polygon's normal",
        ),
        (
            "long-vn.obj",
            "vn of length 5 and 1e-30",
            format!("{good}vn 0 0 5\nvn 0 0 1e-30\nf 1//1 2//2 3//1 4//2\n"),
            "non-unit file normals are normalised (same image as unit normals)",
        ),
        (
            "thin.obj",
            "a sliver 1e-6 wide and 2 long",
            "v -1 -1 0\nv 1 1 0\nv -0.999999 -1 0\nf 1 3 2\n".to_string(),
            "top-left rule on exact edges: the same few (or no) pixels covered as the reference",
        ),
        (
            "huge.obj",
            "one triangle with corners 1e6 away, crossing the near plane",
            "v -1e6 -1e6 -1 \nv 1e6 -1e6 -1\nv 0 1e6 1e6\nf 1 2 3\n".to_string(),
            "clipped in f64 / by the GPU: covers the view; values finite and equal",
        ),
    ];
    let mut out = Vec::new();
    for (file, what, body, why) in files {
        let mesh = obj(dir, file, &body);
        for shading in ["flat", "gouraud", "phong"] {
            let normals = if file.contains("vn") {
                "file"
            } else {
                "average"
            };
            out.push(Case::new(
                format!("{what}, {shading}"),
                why,
                front(&mesh, shading, normals),
                F32_BOUND,
            ));
        }
    }
    out
}

pub fn count_cases() -> Vec<Case> {
    let mut out = Vec::new();
    let m = "kd = [0.6, 0.4, 0.3]\nks = [0.5, 0.5, 0.5]\nshininess = 10.0";
    out.push(Case::new(
        "zero lights",
        "K_a I_a only",
        sphere("phong", m, ""),
        F32_BOUND,
    ));
    let lights: String = (0..96)
        .map(|i| {
            let a = f64::from(i) * 0.37;
            format!(
                "[[light]]\ntype = \"point\"\nposition = [{:.4}, {:.4}, 3.0]\nintensity = [0.02, 0.015, 0.01]\n",
                3.0 * a.cos(),
                3.0 * a.sin()
            )
        })
        .collect();
    out.push(Case::new(
        "96 point lights",
        "the sum of 96 terms, in the same order on both sides",
        sphere("phong", m, &lights),
        F32_BOUND,
    ));
    let rect = "[[light]]\ntype = \"rect\"\ncenter = [0.0, 3.0, 2.0]\nedge_u = [2.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, 2.0]\nintensity = [1.5, 1.5, 1.5]\nsamples = 1024";
    out.push(Case::new(
        "rect light of 1024 samples",
        "1024 light samples",
        sphere("phong", m, rect),
        F32_BOUND,
    ));
    out.push(Case::new(
        "empty scene",
        "background everywhere, coverage 0",
        "[output]\nwidth = 16\nheight = 16\nbackground = [0.2, 0.4, 0.6]\n".to_string(),
        0.0,
    ));
    out.push(Case::new(
        "1x1 image",
        "one pixel, the sphere's centre",
        sphere("phong", m, POINT).replace("width = 64\nheight = 64", "width = 1\nheight = 1"),
        F32_BOUND,
    ));
    let mut many = String::from(
        "[output]\nwidth = 96\nheight = 96\n[camera]\nposition = [0.0, 0.0, 30.0]\n[[light]]\ntype = \"directional\"\ndirection = [-1.0, -1.0, -1.0]\n",
    );
    for i in 0..400 {
        let (x, y) = (f64::from(i % 20) - 9.5, f64::from(i / 20) - 9.5);
        many.push_str(&format!(
            "[[object]]\nmesh = \"sphere\"\nsubdivisions = 6\nshading = \"gouraud\"\ntranslate = [{x}, {y}, 0.0]\nscale = [0.4, 0.4, 0.4]\n"
        ));
    }
    out.push(Case::new(
        "400 objects",
        "each object drawn with its own transform",
        many,
        F32_BOUND,
    ));
    out
}
