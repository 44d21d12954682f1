//! `sheen render --target METRIC=VALUE`: targets across two decades are met on scenes with
//! known convergence (a sphere's tessellation, a rect light's samples), the choice is not
//! beaten by any measured point, the calibration is cached, and targets that cannot be met
//! or cannot be read fail in one line with nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sheen(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("NODEVICE_SELECT", "1")
        .env("SHEEN_VALIDATE", "1")
        // Each test's calibrations in its own folder, so "cached" means cached by this test.
        .env("SHEEN_CACHE_DIR", dir.join("cache"))
        .output()
        .expect("the sheen binary runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-artifacts")
        .join(format!("target-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("target/ is writable");
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A Phong-lit sphere: the tessellation axis (interior error falls with subdivisions).
const SPHERE: &str = r#"
[output]
width = 96
height = 72
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[object]]
mesh = "sphere"
shading = "phong"
"#;

/// A plane under a rect panel close above it: the samples axis (and tessellation too).
const PANEL: &str = r#"
[output]
width = 96
height = 72
[camera]
position = [0.0, 3.0, 3.0]
[[light]]
type = "rect"
center = [0.0, 0.6, 0.0]
edge_u = [1.2, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.2]
attenuation = [0.0, 0.0, 1.0]
intensity = [0.6, 0.6, 0.6]
[[object]]
mesh = "plane"
scale = [1.5, 1.0, 1.5]
[object.material]
ks = [0.0, 0.0, 0.0]
"#;

/// Renders `scene` with `--target`, returning the report's `target` block.
fn target(dir: &Path, scene: &str, t: &str) -> serde_json::Value {
    let o = sheen(
        dir,
        &[
            "render", scene, "-o", "out.png", "--target", t, "--report", "r.json",
        ],
    );
    assert!(o.status.success(), "--target {t}: {}", stderr(&o));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("r.json")).expect("report")).expect("JSON");
    r["target"].clone()
}

#[test]
fn targets_across_two_decades_are_met_on_the_sphere_and_the_panel() {
    let d = tempdir("decades");
    std::fs::write(d.join("sphere.toml"), SPHERE).expect("write");
    std::fs::write(d.join("panel.toml"), PANEL).expect("write");
    // The sphere's tightest target is 2e-3: one shading sample per pixel against the 4x4
    // ground truth floors its Phong interior RMSE at 1.4e-3 (the highlight, whatever the
    // tessellation); below that only flat shading at a thousand subdivisions and MSAA 4
    // gets, its resolve averaging sub-pixel facets, which the power-law models do not
    // predict (docs/ground-truth.md).
    for (scene, targets) in [
        ("sphere.toml", [1e-1, 3e-2, 1e-2, 3e-3, 2e-3]),
        ("panel.toml", [1e-1, 3e-2, 1e-2, 3e-3, 1e-3]),
    ] {
        for t in targets {
            let c = target(&d, scene, &format!("interior_rmse={t}"));
            let achieved = c["achieved"].as_f64().expect("an achieved error");
            assert!(
                achieved <= t,
                "{scene}: interior_rmse={t}: achieved {achieved}"
            );
            assert_eq!(c["exact_reference"], true, "{scene}");
        }
        // The same through PSNR (higher is better): 30 and 50 dB.
        for db in [30.0, 50.0] {
            let c = target(&d, scene, &format!("interior_psnr={db}"));
            let achieved = c["achieved"].as_f64().expect("an achieved PSNR");
            assert!(
                achieved >= db,
                "{scene}: interior_psnr={db}: achieved {achieved}"
            );
        }
    }
    // The panel's choice uses the samples axis: a tight target needs more than the 16
    // samples its scene file asks for.
    let c = target(&d, "panel.toml", "interior_rmse=0.001");
    assert!(c["samples"].as_u64().expect("samples") > 16, "{c}");
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn the_choice_is_not_beaten_by_a_measured_point_and_the_calibration_is_cached() {
    let d = tempdir("front");
    std::fs::write(d.join("sphere.toml"), SPHERE).expect("write");
    let c = target(&d, "sphere.toml", "interior_rmse=0.005");
    assert_eq!(c["calibration_cached"], false);
    let label =
        |c: &serde_json::Value| format!("{} {} {}", c["shading"], c["subdivisions"], c["msaa"]);
    // A study over the grid around the choice measures it and its neighbours the same way
    // (15 frames each, intervals of the medians).
    let s = c["subdivisions"].as_u64().expect("subdivisions");
    let subs = format!("{},{},{}", (s / 2).max(3), s, s * 2);
    let o = sheen(
        &d,
        &[
            "study",
            "sphere.toml",
            "--out",
            "study",
            "--metric",
            "interior_rmse",
            "--subdivisions",
            &subs,
            "--msaa",
            &c["msaa"].to_string(),
            "--frames",
            "15",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let study: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("study/study.json")).expect("study"))
            .expect("JSON");
    let points = study["points"].as_array().expect("points");
    let cost = |p: &serde_json::Value| {
        let i = &p["gpu_interval"];
        (i["lo"].as_f64().expect("lo"), i["hi"].as_f64().expect("hi"))
    };
    let chosen = points
        .iter()
        .find(|p| {
            p["shading"] == c["shading"]
                && p["subdivisions"] == c["subdivisions"]
                && p["msaa"] == c["msaa"]
        })
        .expect("the chosen setting among the study's points");
    assert!(chosen["error"]["interior"]["rmse"].as_f64().expect("rmse") <= 0.005);
    // No point that also meets the target is cheaper beyond both intervals.
    for p in points {
        if p["error"]["interior"]["rmse"].as_f64().expect("rmse") <= 0.005 {
            assert!(
                cost(p).1 >= cost(chosen).0,
                "{} is clearly cheaper than the choice {} and meets the target too",
                p["image"],
                label(&c)
            );
        }
    }
    // Again: the calibration is read from the cache and the choice is the same.
    let again = target(&d, "sphere.toml", "interior_rmse=0.005");
    assert_eq!(again["calibration_cached"], true);
    assert_eq!(label(&again), label(&c));
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn meshes_from_files_are_measured_against_a_converged_render() {
    let d = tempdir("mesh");
    let obj = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/pyramid.obj");
    std::fs::write(
        d.join("m.toml"),
        // A panel well above the mesh: the samples error converges within the calibration.
        format!(
            "[output]\nwidth = 96\nheight = 72\n[camera]\nposition = [0.0, 3.0, 3.0]\n\
             [[light]]\ntype = \"rect\"\ncenter = [0.0, 2.5, 0.0]\nedge_u = [1.0, 0.0, 0.0]\n\
             edge_v = [0.0, 0.0, 1.0]\nattenuation = [1.0, 0.0, 0.2]\n\
             [[object]]\nmesh = {:?}\n",
            obj.display().to_string()
        ),
    )
    .expect("write");
    let c = target(&d, "m.toml", "interior_rmse=0.01");
    assert_eq!(c["exact_reference"], false);
    assert!(
        c["achieved"].is_null(),
        "no ground truth, so no achieved error: {c}"
    );
    assert!(c["reference"]
        .as_str()
        .expect("reference")
        .contains("converged render"));
    assert!(
        c["subdivisions"].is_null(),
        "a mesh from a file has no tessellation axis"
    );
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn unreachable_and_unreadable_targets_fail_in_one_line_and_write_nothing() {
    let d = tempdir("bad");
    std::fs::write(d.join("sphere.toml"), SPHERE).expect("write");
    for (t, says) in [
        ("rmse=1e-9", "not reachable"),
        ("interior_psnr=abc", "is not a number"),
        ("ssim=0.9", "unknown metric"),
        ("rmse", "expected METRIC=VALUE"),
        ("rmse=2", "out of range"),
    ] {
        let o = sheen(&d, &["render", "sphere.toml", "-o", "x.png", "--target", t]);
        assert_eq!(o.status.code(), Some(1), "{t}");
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("sheen: ")).collect();
        assert_eq!(lines.len(), 1, "{t}: {err}");
        assert!(lines[0].contains(says), "{t}: {}", lines[0]);
        assert!(!d.join("x.png").exists(), "{t}: wrote the image");
    }
    // The unreachable one names the best value it could reach.
    let o = sheen(
        &d,
        &[
            "render",
            "sphere.toml",
            "-o",
            "x.png",
            "--target",
            "rmse=1e-9",
        ],
    );
    assert!(
        stderr(&o).contains("the best predicted rmse is"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).expect("clean up");
}

/// The one-sphere scene users meet `--target` with: 256², a Phong sphere with analytic
/// normals under a point and a directional light. `{s}` is the tessellation.
const LIT_SPHERE: &str = r#"
[output]
width = 256
height = 256
[camera]
position = [0.3, 0.4, 4.0]
fov_y_degrees = 40.0
[ambient]
intensity = [0.05, 0.05, 0.05]
[[light]]
type = "point"
position = [2.0, 2.5, 3.0]
intensity = [1.0, 0.9, 0.8]
attenuation = [1.0, 0.05, 0.02]
[[light]]
type = "directional"
direction = [1.0, -0.5, -1.0]
intensity = [0.15, 0.15, 0.2]
[[object]]
mesh = "sphere"
subdivisions = {s}
shading = "phong"
normals = "analytic"
[object.material]
kd = [0.3, 0.5, 0.7]
ks = [0.5, 0.5, 0.5]
shininess = 40.0
"#;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn unit(a: V3) -> V3 {
    scale(a, 1.0 / dot(a, a).sqrt())
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// [`LIT_SPHERE`] computed here, independently of the renderer: a pinhole ray through window
/// position `(sx, sy)` of the 256² image (row 0 at the top), the unit sphere hit in closed
/// form, and the scene format's lighting equation written out for its two lights. `None`
/// where the ray misses.
fn exact_sphere(sx: f64, sy: f64) -> Option<V3> {
    let eye = [0.3, 0.4, 4.0];
    let forward = unit(scale(eye, -1.0));
    let right = unit(cross(forward, [0.0, 1.0, 0.0]));
    let up = cross(right, forward);
    let half = (20.0f64).to_radians().tan();
    let (nx, ny) = (2.0 * sx / 256.0 - 1.0, 1.0 - 2.0 * sy / 256.0);
    let d = unit([0, 1, 2].map(|k| forward[k] + nx * half * right[k] + ny * half * up[k]));
    // |eye + t d|² = 1: t² + 2 (eye.d) t + |eye|² - 1 = 0, the nearer root.
    let b = dot(eye, d);
    let disc = b * b - (dot(eye, eye) - 1.0);
    if disc < 0.0 {
        return None;
    }
    let p = [0, 1, 2].map(|k| eye[k] + (-b - disc.sqrt()) * d[k]);
    let n = p;
    let v = unit(sub(eye, p));
    let (kd, ks) = ([0.3, 0.5, 0.7], [0.5, 0.5, 0.5]);
    let mut i = [0.05; 3];
    let to_point = sub([2.0, 2.5, 3.0], p);
    let dist = dot(to_point, to_point).sqrt();
    let f_att = 1.0 / (1.0 + 0.05 * dist + 0.02 * dist * dist);
    for (l, ip, att) in [
        (unit(to_point), [1.0, 0.9, 0.8], f_att),
        (unit([-1.0, 0.5, 1.0]), [0.15, 0.15, 0.2], 1.0),
    ] {
        let ndotl = dot(n, l);
        if ndotl <= 0.0 {
            continue;
        }
        let r = sub(scale(n, 2.0 * ndotl), l);
        let s = dot(r, v).max(0.0).powf(40.0);
        for c in 0..3 {
            i[c] += att * ip[c] * (kd[c] * ndotl + ks[c] * s);
        }
    }
    Some(i.map(|x| x.clamp(0.0, 1.0)))
}

/// The pixels away from the exact silhouette: those whose 3 x 3 neighbourhood (the square
/// 1.5 pixels either side of the centre) lies wholly on the exact disc. The disc is convex,
/// so its four corners on it suffice.
fn deep_interior(x: u32, y: u32) -> bool {
    let (cx, cy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    [(-1.5, -1.5), (1.5, -1.5), (-1.5, 1.5), (1.5, 1.5)]
        .iter()
        .all(|(dx, dy)| exact_sphere(cx + dx, cy + dy).is_some())
}

/// PSNR (dB) of a 256² EXR against [`exact_sphere`] at the pixel centres, over the pixels
/// [`deep_interior`] keeps, and how many those are.
fn psnr_against_exact(path: &Path) -> (f64, usize) {
    let image = sheen::image::Image::load(path).expect("an EXR");
    assert_eq!((image.width, image.height), (256, 256));
    let px = image.linear();
    let (mut sq, mut n) = (0.0, 0);
    for y in 0..256u32 {
        for x in 0..256u32 {
            if !deep_interior(x, y) {
                continue;
            }
            let want = exact_sphere(f64::from(x) + 0.5, f64::from(y) + 0.5).expect("a hit");
            let i = (y as usize * 256 + x as usize) * 4;
            for c in 0..3 {
                let d = f64::from(px[i + c]) - want[c];
                sq += d * d;
            }
            n += 1;
        }
    }
    (10.0 * (3.0 * n as f64 / sq).log10(), n)
}

#[test]
fn a_psnr_target_holds_against_an_exact_sphere_computed_here() {
    let d = tempdir("exact");
    std::fs::write(d.join("sphere.toml"), LIT_SPHERE.replace("{s}", "32")).expect("write");
    std::fs::write(d.join("octagon.toml"), LIT_SPHERE.replace("{s}", "8")).expect("write");
    // This test's exact image is the analytic backend's at the pixel centres: coverage
    // alike and colour within f32 storage (what makes it the same scene, read the same way).
    let o = sheen(
        &d,
        &[
            "render",
            "sphere.toml",
            "--backend",
            "analytic",
            "-o",
            "centres.exr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let analytic = sheen::image::Image::load(&d.join("centres.exr")).expect("EXR");
    let a = analytic.linear();
    let mut worst = 0.0f64;
    for y in 0..256u32 {
        for x in 0..256u32 {
            let i = (y as usize * 256 + x as usize) * 4;
            match exact_sphere(f64::from(x) + 0.5, f64::from(y) + 0.5) {
                Some(c) => {
                    assert_eq!(a[i + 3], 1.0, "({x}, {y}): the analytic backend misses");
                    for k in 0..3 {
                        worst = worst.max((f64::from(a[i + k]) - c[k]).abs());
                    }
                }
                None => assert_eq!(a[i + 3], 0.0, "({x}, {y}): the analytic backend hits"),
            }
        }
    }
    assert!(worst < 1e-6, "analytic vs this test's sphere: {worst:.3e}");
    // The octagon (8 subdivisions, 48 triangles) misses a band of the disc several pixels
    // deep: against the exact sphere it is far from 30 dB, and so is its interior PSNR as
    // sheen measures it, which no longer leaves out the pixels it misses. (Interior to both
    // images, sheen measured 30.4 dB here and chose this octagon for a 30 dB target.)
    let o = sheen(
        &d,
        &[
            "render",
            "octagon.toml",
            "-o",
            "octagon.exr",
            "--compare",
            "analytic",
            "--report",
            "octagon.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (octagon, n) = psnr_against_exact(&d.join("octagon.exr"));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("octagon.json")).expect("report"))
            .expect("JSON");
    let measured = r["error"]["interior"]["psnr_db"].as_f64().expect("a PSNR");
    eprintln!(
        "octagon: {octagon:.2} dB against the exact sphere over {n} px; interior PSNR {measured:.2} dB, {} px left empty there",
        r["error"]["coverage_mismatch_interior"]
    );
    assert!(octagon < 30.0 && measured < 30.0, "{octagon} {measured}");
    assert!(
        r["error"]["coverage_mismatch_interior"]
            .as_u64()
            .expect("count")
            > 100
    );
    for db in [30.0, 38.0] {
        let o = sheen(
            &d,
            &[
                "render",
                "sphere.toml",
                "-o",
                "out.exr",
                "--target",
                &format!("interior_psnr={db}"),
                "--report",
                "r.json",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("r.json")).expect("report"))
                .expect("JSON");
        let c = &r["target"];
        let (exact, n) = psnr_against_exact(&d.join("out.exr"));
        eprintln!(
            "interior_psnr={db}: {} s {} msaa {}, achieved {:.2} dB; {exact:.2} dB against the exact sphere over {n} px",
            c["shading"], c["subdivisions"], c["msaa"], c["achieved"].as_f64().unwrap_or(f64::NAN)
        );
        assert!(
            exact >= db,
            "interior_psnr={db}: {exact:.2} dB against the exact sphere ({c})"
        );
    }
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn a_calibration_under_another_interior_is_measured_again() {
    let d = tempdir("definition");
    std::fs::write(d.join("sphere.toml"), SPHERE).expect("write");
    let c = target(&d, "sphere.toml", "interior_rmse=0.01");
    assert_eq!(c["calibration_cached"], false);
    assert_eq!(
        target(&d, "sphere.toml", "interior_rmse=0.01")["calibration_cached"],
        true
    );
    // The cached file says which interior its errors were measured over; one that does not
    // (as written before the interior became the reference's) is measured again.
    let files: Vec<PathBuf> = std::fs::read_dir(d.join("cache"))
        .expect("the cache folder")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.to_string_lossy().contains("calibration-"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let mut cal: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&files[0]).expect("read")).expect("JSON");
    assert_eq!(
        cal["interior"],
        "interior: 3x3 neighbourhood covered in the reference"
    );
    cal.as_object_mut().expect("an object").remove("interior");
    std::fs::write(&files[0], serde_json::to_vec(&cal).expect("JSON")).expect("write");
    assert_eq!(
        target(&d, "sphere.toml", "interior_rmse=0.01")["calibration_cached"],
        false
    );
    std::fs::remove_dir_all(&d).expect("clean up");
}
