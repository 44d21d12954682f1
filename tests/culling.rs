//! Leaving out back faces that cannot be seen changes no pixel: over closed and open meshes
//! (built-ins, OBJ and PLY files, a closed OBJ with a hole cut in it, a mirrored scale),
//! cameras outside, grazing a face's plane, on the bounding box, inside, with the near plane
//! cutting the mesh and orthographic, every technique and MSAA 1 and 4, each image is
//! compared bit for bit with the same scene rendered with `--no-cull`. Each case also checks
//! the decision the report states, so that a case meant to cull cannot pass by drawing
//! everything, and that the object is in view.

use sheen::gpu::ObjectCulling;
use sheen::image::{Format, Pixels};
use sheen::{RenderOptions, Renderer, Scene};
use std::path::Path;

fn renderer(no_cull: bool) -> Renderer {
    Renderer::new(&RenderOptions {
        validate: true,
        no_cull,
        ..RenderOptions::default()
    })
    .expect("a Vulkan device with validation (mesa-vulkan-drivers, vulkan-validationlayers)")
}

/// A camera: position, look-at point, orthographic view height (perspective without), near.
struct View {
    name: &'static str,
    position: [f64; 3],
    look_at: [f64; 3],
    ortho: Option<f64>,
    near: f64,
    /// Whether the mesh's hidden back faces can be left out (for a closed mesh).
    culls: bool,
}

const fn view(name: &'static str, position: [f64; 3], look_at: [f64; 3], culls: bool) -> View {
    View {
        name,
        position,
        look_at,
        ortho: None,
        near: 0.1,
        culls,
    }
}

/// Cameras around a mesh of about unit size centred at the origin, its bounding box within
/// [-1, 1]^3 (the built-in shapes' box is [-1, 1]^3 or inside it).
fn views() -> Vec<View> {
    vec![
        view("outside", [0.7, 1.3, 3.6], [0.0, 0.0, 0.0], true),
        // In the plane of the box's top face (y = 1) and of the cube's: edge-on, so its
        // triangles have no area on screen.
        view("grazing", [0.4, 1.0, 3.5], [0.0, 1.0, 0.0], true),
        view("on its box", [0.3, 0.2, 1.0], [0.0, 0.0, -1.0], false),
        view("inside", [0.1, 0.05, 0.2], [0.3, -0.2, -1.0], false),
        View {
            near: 3.3,
            ..view(
                "near plane cutting",
                [0.2, 0.4, 3.9],
                [0.0, 0.0, 0.0],
                false,
            )
        },
        View {
            ortho: Some(3.0),
            ..view("orthographic", [-2.5, 1.8, 3.0], [0.0, 0.0, 0.0], true)
        },
    ]
}

struct Mesh {
    mesh: String,
    extra: &'static str,
    /// Closed and wound outwards.
    closed: bool,
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

/// A cube of OBJ quads (four per face), outward, optionally with one face left out.
fn cube_obj(dir: &Path, holed: bool) -> String {
    let mut text = String::new();
    let n = 2usize;
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[usize; 4]> = Vec::new();
    // For each axis and sign, a grid of (n+1)^2 vertices spanning the face, wound outwards.
    for axis in 0..3 {
        for sign in [-1.0f64, 1.0] {
            if holed && axis == 1 && sign > 0.0 {
                continue;
            }
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = verts.len();
            for i in 0..=n {
                for j in 0..=n {
                    let mut p = [0.0; 3];
                    p[axis] = sign * 0.9;
                    p[u] = -0.9 + 1.8 * i as f64 / n as f64;
                    p[v] = -0.9 + 1.8 * j as f64 / n as f64;
                    verts.push(p);
                }
            }
            for i in 0..n {
                for j in 0..n {
                    let at = |a: usize, b: usize| base + a * (n + 1) + b + 1;
                    let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                    // u x v = axis direction; reverse on the negative side.
                    faces.push(if sign > 0.0 {
                        q
                    } else {
                        [q[3], q[2], q[1], q[0]]
                    });
                }
            }
        }
    }
    for p in &verts {
        text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for f in &faces {
        text += &format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
    // Coincident corners of adjacent faces are separate `v` lines: connectivity is by
    // position.
    let path = dir.join(if holed { "holed.obj" } else { "closed.obj" });
    std::fs::write(&path, text).expect("write the OBJ");
    path.display().to_string()
}

fn meshes(dir: &Path) -> Vec<Mesh> {
    let builtin = |name: &str, s: u32, closed| Mesh {
        mesh: name.to_string(),
        extra: match s {
            24 => "subdivisions = 24\n",
            16 => "subdivisions = 16\n",
            _ => "subdivisions = 3\n",
        },
        closed,
    };
    vec![
        builtin("sphere", 24, true),
        builtin("cube", 3, true),
        builtin("torus", 16, true),
        builtin("plane", 3, false),
        Mesh {
            extra:
                "scale = [-1.0, 1.0, 1.0]\nrotate_degrees = [0.0, 30.0, 0.0]\nsubdivisions = 16\n",
            ..builtin("torus", 16, true)
        },
        Mesh {
            mesh: cube_obj(dir, false),
            extra: "",
            closed: true,
        },
        Mesh {
            mesh: cube_obj(dir, true),
            extra: "",
            closed: false,
        },
        Mesh {
            mesh: cube_obj(dir, false),
            extra: "scale = [1.0, -1.0, 1.0]\n",
            closed: true,
        },
        Mesh {
            // The Stanford bunny has holes in its base: open.
            mesh: data("bun_zipper_res4.ply"),
            extra: "scale = [9.0, 9.0, 9.0]\ntranslate = [0.15, -0.9, 0.0]\n",
            closed: false,
        },
    ]
}

fn scene(m: &Mesh, v: &View, shading: &str, msaa: u32) -> Scene {
    let camera = match v.ortho {
        Some(h) => format!("projection = \"orthographic\"\nview_height = {h:?}\n"),
        None => "fov_y_degrees = 50.0\n".into(),
    };
    let text = format!(
        "[output]\nwidth = 72\nheight = 56\nmsaa = {msaa}\n\
         [camera]\nposition = {:?}\nlook_at = {:?}\nnear = {:?}\nfar = 40.0\n{camera}\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
         [[light]]\ntype = \"directional\"\ndirection = [0.3, -1.0, -0.4]\n\
         [[object]]\nmesh = {:?}\nshading = \"{shading}\"\n{}\
         [object.material]\nks = [0.5, 0.5, 0.5]\nshininess = 20.0\n",
        v.position, v.look_at, v.near, m.mesh, m.extra
    );
    Scene::from_toml(&text, None).unwrap_or_else(|e| panic!("{text}\n{e}"))
}

#[test]
fn leaving_out_hidden_back_faces_changes_no_pixel() {
    let dir = std::env::temp_dir().join(format!("sheen-culling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (cull, every) = (renderer(false), renderer(true));
    let mut culled_cases = 0;
    let mut left_out = 0usize;
    let mut cases = 0;
    for m in meshes(&dir) {
        for v in views() {
            for shading in ["flat", "gouraud", "phong"] {
                for msaa in [1, 4] {
                    let case = format!("{} seen {}, {shading}, msaa {msaa}", m.mesh, v.name);
                    let s = scene(&m, &v, shading, msaa);
                    let a = cull.render(&s, Format::Png).expect("render");
                    let b = every.render(&s, Format::Png).expect("render --no-cull");
                    let c: &ObjectCulling = &a.report.explain.as_ref().expect("GPU").culling[0];
                    let expect = m.closed && v.culls;
                    assert_eq!(
                        c.why_not.is_none(),
                        expect,
                        "{case}: the decision is wrong: {}",
                        c.text()
                    );
                    if expect {
                        culled_cases += 1;
                        left_out += c.left_out;
                    } else {
                        assert_eq!(c.left_out, 0, "{case}");
                    }
                    let unculled = &b.report.explain.as_ref().expect("GPU").culling[0];
                    assert_eq!(unculled.why_not.as_deref(), Some("--no-cull"), "{case}");
                    let (Pixels::Rgba8(x), Pixels::Rgba8(y)) = (&a.image.pixels, &b.image.pixels)
                    else {
                        panic!("{case}: PNG renders are 8-bit");
                    };
                    if let Some(i) = (0..x.len()).find(|&i| x[i] != y[i]) {
                        let px = i / 4;
                        panic!(
                            "{case}: pixel ({}, {}) channel {} is {} culled, {} with every triangle ({} pixels differ)",
                            px % 72,
                            px / 72,
                            i % 4,
                            x[i],
                            y[i],
                            x.chunks(4).zip(y.chunks(4)).filter(|(p, q)| p != q).count()
                        );
                    }
                    let covered = x.chunks(4).filter(|p| p[3] > 0).count();
                    assert!(
                        covered > 20,
                        "{case}: the mesh is out of view ({covered} pixels)"
                    );
                    cases += 1;
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{cases} cases, {culled_cases} culled, {left_out} triangles left out in all");
    assert!(
        culled_cases >= 100 && left_out > 3_000,
        "{culled_cases} cases culled, {left_out} triangles left out"
    );
}

/// Finely tessellated silhouettes at MSAA 4, where the triangles along a silhouette are a
/// fraction of a pixel wide: leaving out every triangle that faces away in f64 (no margin,
/// no band) changes pixels in 17 of 48 such renders; the rule keeps them all identical.
#[test]
fn fine_silhouettes_at_msaa_4_are_unchanged() {
    let (cull, every) = (renderer(false), renderer(true));
    let mut left_out = 0;
    for (mesh, s) in [("torus", 64), ("sphere", 96), ("torus", 128)] {
        for position in [
            [0.7, 1.3, 3.6],
            [0.4, 0.26, 3.5],
            [0.0, 3.0, 0.3],
            [2.0, 0.05, 2.5],
        ] {
            for shading in ["flat", "phong"] {
                let text = format!(
                    "[output]\nwidth = 320\nheight = 240\nmsaa = 4\n\
                     [camera]\nposition = {position:?}\nlook_at = [0.0, 0.0, 0.0]\nfov_y_degrees = 40.0\n\
                     [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
                     [[object]]\nmesh = \"{mesh}\"\nsubdivisions = {s}\nshading = \"{shading}\"\n\
                     [object.material]\nks = [0.5, 0.5, 0.5]\nshininess = 20.0\n"
                );
                let scene = Scene::from_toml(&text, None).expect("a valid scene");
                let a = cull.render(&scene, Format::Png).expect("render");
                let b = every.render(&scene, Format::Png).expect("render --no-cull");
                let c = &a.report.explain.as_ref().expect("GPU").culling[0];
                assert!(c.left_out > 0, "{mesh} {s} from {position:?}: {}", c.text());
                left_out += c.left_out;
                let differ = match (&a.image.pixels, &b.image.pixels) {
                    (Pixels::Rgba8(x), Pixels::Rgba8(y)) => {
                        x.chunks(4).zip(y.chunks(4)).filter(|(p, q)| p != q).count()
                    }
                    _ => panic!("PNG renders are 8-bit"),
                };
                assert_eq!(
                    differ, 0,
                    "{mesh} {s} from {position:?}, {shading}: {differ} pixels differ"
                );
            }
        }
    }
    assert!(left_out > 100_000, "{left_out}");
}
