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
    for (scene, targets) in [
        ("sphere.toml", [1e-1, 3e-2, 1e-2, 3e-3, 1e-3]),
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
