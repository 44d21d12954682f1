//! Real files no one here wrote (tests/data/, see its README): an OBJ with its MTL rendered
//! material by material against values computed by hand, and the same scanned mesh as OBJ,
//! ASCII PLY and binary PLY rendered to identical images. Every GPU render runs with the
//! validation layer on.

mod common;

use glam::DVec3;
use sheen::image::{Format, Image};
use sheen::Scene;
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-assets-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Parses scene text as if it lived in `dir`.
fn scene_in(dir: &Path, text: &str) -> Scene {
    Scene::from_toml(text, Some(&dir.join("test.toml")))
        .unwrap_or_else(|e| panic!("test scene does not parse: {e}"))
}

fn centre(img: &Image) -> DVec3 {
    let [r, g, b, _] = img.pixel(img.width / 2, img.height / 2);
    DVec3::new(r.into(), g.into(), b.into())
}

/// Newell's normal of a polygon, computed here from the file's own vertices.
fn newell(points: &[[f64; 3]]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for i in 0..points.len() {
        let (a, b) = (
            DVec3::from(points[i]),
            DVec3::from(points[(i + 1) % points.len()]),
        );
        n += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    n.normalize()
}

const AMBIENT: [f64; 3] = [0.1, 0.2, 0.3];
const LIGHT: [f64; 3] = [0.9, 0.6, 0.5];
/// The angle between each wall's normal and the light.
const ANGLE_DEGREES: f64 = 40.0;

/// The unit vector towards the light used for a wall of normal `n`: 40 degrees from it.
fn towards_light(n: DVec3) -> DVec3 {
    let a = ANGLE_DEGREES.to_radians();
    n * a.cos() + n.any_orthonormal_vector() * a.sin()
}

/// A flat-shaded, orthographic view of `target` on a wall of normal `n` from `eye_side`
/// (a unit vector from the wall into the box), lit by one directional light at 40 degrees
/// to `n`.
fn wall_view(mesh: &str, target: [f64; 3], n: DVec3, eye_side: DVec3, extra: &str) -> String {
    let d = -towards_light(n);
    let eye = DVec3::from(target) + eye_side * 200.0;
    let up = if eye_side.y.abs() > 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    format!(
        "[output]\nwidth = 8\nheight = 8\n\
         [camera]\nprojection = \"orthographic\"\nview_height = 20.0\nposition = {:?}\n\
         look_at = {target:?}\nup = {up:?}\nnear = 1.0\nfar = 1000.0\n\
         [ambient]\nintensity = {AMBIENT:?}\n\
         [[light]]\ntype = \"directional\"\ndirection = {:?}\nintensity = {LIGHT:?}\n\
         [[object]]\nmesh = {mesh:?}\nshading = \"flat\"\n{extra}",
        eye.to_array(),
        d.to_array()
    )
}

#[test]
fn cornell_box_renders_each_material_with_its_own_values() {
    // (name, a point on it, its polygon's vertices as the file lists them, from the wall
    // into the box, the MTL's Ka and Kd). The light's Ka of 20 is clamped to 1.
    type Wall = (
        &'static str,
        [f64; 3],
        [[f64; 3]; 4],
        [f64; 3],
        [f64; 3],
        [f64; 3],
    );
    // (The file's front wall, blue, has its face commented out: it has no polygon.)
    let walls: [Wall; 5] = [
        (
            "floor (white)",
            [100.0, 0.0, 450.0],
            [
                [552.8, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 559.2],
                [549.6, 0.0, 559.2],
            ],
            [0.0, 1.0, 0.0],
            [0.0; 3],
            [1.0; 3],
        ),
        (
            "light",
            [278.0, 548.0, 280.0],
            [
                [343.0, 548.0, 227.0],
                [343.0, 548.0, 332.0],
                [213.0, 548.0, 332.0],
                [213.0, 548.0, 227.0],
            ],
            [0.0, -1.0, 0.0],
            [1.0; 3],
            [1.0; 3],
        ),
        (
            "back wall (white)",
            [100.0, 400.0, 559.2],
            [
                [549.6, 0.0, 559.2],
                [0.0, 0.0, 559.2],
                [0.0, 548.8, 559.2],
                [556.0, 548.8, 559.2],
            ],
            [0.0, 0.0, -1.0],
            [0.0; 3],
            [1.0; 3],
        ),
        (
            "green wall",
            [0.0, 450.0, 300.0],
            [
                [0.0, 0.0, 559.2],
                [0.0, 0.0, 0.0],
                [0.0, 548.8, 0.0],
                [0.0, 548.8, 559.2],
            ],
            [1.0, 0.0, 0.0],
            [0.0; 3],
            [0.0, 1.0, 0.0],
        ),
        (
            "red wall",
            [554.0, 450.0, 300.0],
            [
                [552.8, 0.0, 0.0],
                [549.6, 0.0, 559.2],
                [556.0, 548.8, 559.2],
                [556.0, 548.8, 0.0],
            ],
            [-1.0, 0.0, 0.0],
            [0.0; 3],
            [1.0, 0.0, 0.0],
        ),
    ];
    let dir = data();
    for (name, target, polygon, inward, ka, kd) in walls {
        let n = newell(&polygon);
        let text = wall_view("cornell_box.obj", target, n, DVec3::from(inward), "");
        let scene = scene_in(&dir, &text);
        // I = Ka Ia + Kd Ip (N.L), with N.L = cos 40 degrees; Ks = 0 in the file.
        let cos = ANGLE_DEGREES.to_radians().cos();
        let expect =
            DVec3::from(ka) * DVec3::from(AMBIENT) + DVec3::from(kd) * DVec3::from(LIGHT) * cos;
        for (backend, img, tolerance) in [
            ("gpu", common::gpu(&scene, Format::Exr), 2e-6),
            ("cpu", common::cpu(&scene, Format::Exr), 1e-6),
        ] {
            let got = centre(&img);
            assert!(
                (got - expect).abs().max_element() < tolerance,
                "{name} on {backend}: {got:?}, by hand {expect:?}"
            );
        }
        // With materials = "scene" the object's own material (the default: Ka 1, Kd
        // [0.8, 0.2, 0.2], Ks 0.5, n 32) covers every face: R = 2 (N.L) N - L, and V is the
        // wall's inward side (orthographic), so only walls whose file normal faces into
        // the box have a highlight.
        let scene = scene_in(
            &dir,
            &wall_view(
                "cornell_box.obj",
                target,
                n,
                DVec3::from(inward),
                "materials = \"scene\"\n",
            ),
        );
        let l = towards_light(n);
        let rv = (2.0 * cos * n - l).dot(DVec3::from(inward));
        let s = if rv > 0.0 { rv.powi(32) } else { 0.0 };
        let expect = (DVec3::from(AMBIENT)
            + DVec3::from(LIGHT) * (DVec3::new(0.8, 0.2, 0.2) * cos + DVec3::splat(0.5 * s)))
        .min(DVec3::ONE);
        let got = centre(&common::cpu(&scene, Format::Exr));
        assert!(
            (got - expect).abs().max_element() < 1e-6,
            "{name}, scene material: {got:?} vs {expect:?}"
        );
    }
}

#[test]
fn illum_modes_render_as_the_classic_model_reads_them() {
    let dir = tempdir("illum");
    // Three unit quads facing +z side by side, one material each; the MTL sets every key.
    std::fs::write(
        dir.join("three.mtl"),
        "newmtl constant\nKa 0.5 0.5 0.5\nKd 0.25 0.5 0.75\nKs 1 1 1\nNs 4\nillum 0\n\
         newmtl diffuse\nKa 0.5 0.5 0.5\nKd 0.25 0.5 0.75\nKs 1 1 1\nNs 4\nillum 1\n\
         newmtl specular\nKa 0.5 0.5 0.5\nKd 0.25 0.5 0.75\nKs 0.5 0.25 0.125\nNs 4\nillum 2\n",
    )
    .unwrap();
    let mut obj = String::from("mtllib three.mtl\n");
    for (k, m) in ["constant", "diffuse", "specular"].iter().enumerate() {
        let x = 3.0 * k as f64;
        obj += &format!(
            "v {} 0 0\nv {} 0 0\nv {} 1 0\nv {} 1 0\nusemtl {m}\nf -4 -3 -2 -1\n",
            x,
            x + 1.0,
            x + 1.0,
            x
        );
    }
    std::fs::write(dir.join("three.obj"), obj).unwrap();
    // Light from the direction (0, 3, 4) / 5: N.L = 0.8. V = +z (orthographic), R = 2 (N.L) N - L
    // = (0, -0.6, 0.8), R.V = 0.8, S = 0.8^4 = 0.4096.
    let scene = |x: f64, shading: &str| {
        scene_in(
            &dir,
            &format!(
                "[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = \"orthographic\"\n\
                 view_height = 0.5\nposition = [{x}, 0.5, 5.0]\nlook_at = [{x}, 0.5, 0.0]\n\
                 [ambient]\nintensity = [0.2, 0.2, 0.2]\n\
                 [[light]]\ntype = \"directional\"\ndirection = [0.0, -0.6, -0.8]\nintensity = [1.0, 1.0, 1.0]\n\
                 [[object]]\nmesh = \"three.obj\"\nshading = \"{shading}\"\nnormals = \"average\"\n"
            ),
        )
    };
    let kd = DVec3::new(0.25, 0.5, 0.75);
    let diffuse = DVec3::splat(0.5 * 0.2) + kd * 0.8;
    let s = 0.8f64.powi(4);
    let expect = [
        ("illum 0", 0.5, kd),
        ("illum 1", 3.5, diffuse),
        ("illum 2", 6.5, diffuse + DVec3::new(0.5, 0.25, 0.125) * s),
    ];
    for shading in ["flat", "gouraud", "phong"] {
        for (what, x, e) in expect {
            let s = scene(x, shading);
            for (backend, img) in [
                ("gpu", common::gpu(&s, Format::Exr)),
                ("cpu", common::cpu(&s, Format::Exr)),
            ] {
                let got = centre(&img);
                assert!(
                    (got - e).abs().max_element() < 2e-6,
                    "{what}, {shading} on {backend}: {got:?}, by hand {e:?}"
                );
            }
        }
    }
    // One pipeline for the three materials, and none of them baked in.
    let r = sheen::Renderer::new(&sheen::RenderOptions {
        validate: true,
        ..Default::default()
    })
    .unwrap()
    .render(&scene(0.5, "phong"), Format::Exr)
    .unwrap();
    assert_eq!(r.report.pipelines.len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The vertices and faces of an ASCII PLY with `float x y z` first and a face list,
/// read here with nothing of sheen's.
fn read_ascii_ply(text: &str) -> (Vec<[f32; 3]>, Vec<Vec<u32>>) {
    let (head, body) = text.split_once("end_header\n").unwrap();
    let count = |what: &str| -> usize {
        head.lines()
            .find_map(|l| l.strip_prefix(&format!("element {what} ")))
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    let mut lines = body.lines();
    let vertices = (0..nv)
        .map(|_| {
            let v: Vec<f32> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .take(3)
                .map(|t| t.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let faces = (0..nf)
        .map(|_| {
            let f: Vec<u32> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            f[1..].to_vec()
        })
        .collect();
    (vertices, faces)
}

/// The same mesh as OBJ text: each f32 written as its exact decimal value.
fn write_obj(v: &[[f32; 3]], f: &[Vec<u32>]) -> String {
    let mut out = String::new();
    for p in v {
        out += &format!(
            "v {} {} {}\n",
            f64::from(p[0]),
            f64::from(p[1]),
            f64::from(p[2])
        );
    }
    for face in f {
        out += "f";
        for i in face {
            out += &format!(" {}", i + 1);
        }
        out += "\n";
    }
    out
}

/// The same mesh as binary PLY.
fn write_binary_ply(v: &[[f32; 3]], f: &[Vec<u32>], big: bool) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_{}_endian 1.0\ncomment written by tests/assets.rs\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        if big { "big" } else { "little" },
        v.len(),
        f.len()
    )
    .into_bytes();
    for p in v {
        for c in p {
            out.extend(if big {
                c.to_be_bytes()
            } else {
                c.to_le_bytes()
            });
        }
    }
    for face in f {
        out.push(face.len() as u8);
        for &i in face {
            let i = i as i32;
            out.extend(if big {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
    }
    out
}

#[test]
fn the_stanford_bunny_as_obj_ascii_ply_and_binary_ply_renders_identically() {
    let dir = tempdir("bunny");
    let original = std::fs::read_to_string(data().join("bun_zipper_res4.ply")).unwrap();
    let (v, f) = read_ascii_ply(&original);
    assert_eq!((v.len(), f.len()), (453, 948));
    std::fs::write(dir.join("bunny.ply"), &original).unwrap();
    std::fs::write(dir.join("bunny.obj"), write_obj(&v, &f)).unwrap();
    std::fs::write(dir.join("bunny_le.ply"), write_binary_ply(&v, &f, false)).unwrap();
    std::fs::write(dir.join("bunny_be.ply"), write_binary_ply(&v, &f, true)).unwrap();
    let render = |mesh: &str, shading: &str| {
        let s = scene_in(
            &dir,
            &format!(
                "[output]\nwidth = 96\nheight = 96\n[camera]\nposition = [-0.02, 0.11, 0.25]\n\
                 look_at = [-0.02, 0.11, 0.0]\n[[light]]\ntype = \"point\"\nposition = [0.3, 0.4, 0.5]\n\
                 [[object]]\nmesh = \"{mesh}\"\nshading = \"{shading}\"\n"
            ),
        );
        (common::gpu(&s, Format::Exr), common::cpu(&s, Format::Exr))
    };
    for shading in ["flat", "gouraud", "phong"] {
        let (gpu, cpu) = render("bunny.ply", shading);
        let covered = gpu.linear().chunks(4).filter(|p| p[3] > 0.0).count();
        assert!(covered > 96 * 96 / 10, "the bunny covers {covered} pixels");
        for other in ["bunny.obj", "bunny_le.ply", "bunny_be.ply"] {
            let (g, c) = render(other, shading);
            assert!(
                g.linear() == gpu.linear(),
                "{other} ({shading}, gpu) differs from the ASCII PLY"
            );
            assert!(
                c.linear() == cpu.linear(),
                "{other} ({shading}, cpu) differs from the ASCII PLY"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_binary_scan_loads_as_its_ascii_form() {
    // ant.ply is binary little endian as shipped; its ASCII form is written here.
    let bytes = std::fs::read(data().join("ant.ply")).unwrap();
    let path = Path::new("ant.ply");
    let binary = sheen::scene::parse_ply(&mut bytes.as_slice(), path).unwrap();
    assert_eq!((binary.positions.len(), binary.arities.len()), (486, 912));
    let at = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let body = &bytes[at..];
    let mut ascii = String::from_utf8(bytes[..at].to_vec())
        .unwrap()
        .replace("binary_little_endian", "ascii");
    for k in 0..486 {
        let r = &body[12 * k..12 * k + 12];
        let c = |i: usize| f32::from_le_bytes(r[4 * i..4 * i + 4].try_into().unwrap());
        ascii += &format!("{:e} {:e} {:e}\n", c(0), c(1), c(2));
    }
    let mut at = 12 * 486;
    for _ in 0..912 {
        let n = body[at] as usize;
        ascii += &n.to_string();
        for i in 0..n {
            let o = at + 1 + 4 * i;
            ascii += &format!(
                " {}",
                i32::from_le_bytes(body[o..o + 4].try_into().unwrap())
            );
        }
        ascii += "\n";
        at += 1 + 4 * n;
    }
    assert_eq!(at, body.len());
    let text = sheen::scene::parse_ply(&mut ascii.as_bytes(), path).unwrap();
    assert_eq!(text.positions, binary.positions);
    assert_eq!(text.corners, binary.corners);
    assert_eq!(text.arities, binary.arities);
}

fn sheen(dir: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("SHEEN_VALIDATE", "1")
        .env("SHEEN_CACHE_DIR", dir)
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the sheen binary runs")
}

#[test]
fn a_missing_library_is_one_warning_in_auto_and_an_error_in_file_mode() {
    let dir = tempdir("warn");
    std::fs::copy(data().join("cornell_box.obj"), dir.join("box.obj")).unwrap();
    let scene = |mode: &str| {
        format!(
            "[output]\nwidth = 16\nheight = 16\n[camera]\nposition = [278.0, 273.0, -800.0]\n\
             look_at = [278.0, 273.0, 0.0]\nfar = 3000.0\n[[object]]\nmesh = \"box.obj\"\nmaterials = \"{mode}\"\n"
        )
    };
    std::fs::write(dir.join("auto.toml"), scene("auto")).unwrap();
    let o = sheen(
        &dir,
        &[
            "render",
            "auto.toml",
            "-o",
            "auto.png",
            "--report",
            "r.json",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(
        warnings[0].starts_with("sheen: warning: object[0] (box.obj): ")
            && warnings[0].contains("box.obj:8: mtllib \"cornell_box.mtl\""),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("r.json")).unwrap()).unwrap();
    assert_eq!(report["warnings"].as_array().unwrap().len(), 1);
    assert!(report["timings_ms"]["load"].as_f64().unwrap() > 0.0);
    std::fs::write(dir.join("file.toml"), scene("file")).unwrap();
    let o = sheen(&dir, &["render", "file.toml", "-o", "file.png"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("box.obj:8: mtllib \"cornell_box.mtl\""),
        "{stderr}"
    );
    assert!(!dir.join("file.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn explain_lists_the_mtl_keys_it_ignores() {
    let dir = tempdir("explain");
    for f in ["box.obj", "box.mtl"] {
        std::fs::copy(data().join(f), dir.join(f)).unwrap();
    }
    std::fs::write(
        dir.join("s.toml"),
        "[output]\nwidth = 16\nheight = 16\n[[object]]\nmesh = \"box.obj\"\n",
    )
    .unwrap();
    let o = sheen(
        &dir,
        &[
            "render",
            "s.toml",
            "-o",
            "s.png",
            "--explain",
            "--backend",
            "cpu",
        ],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("material \"Material\": ignored (outside the classic model): Ke, Ni, d\n"),
        "{stdout}"
    );
    // map_Kd is read now; its image was not copied, so the faces are drawn without it, and
    // the user hears so (materials = "auto").
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("material \"Material\": map_Kd") && stderr.contains("drawn without it"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
