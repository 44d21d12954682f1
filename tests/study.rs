//! `sheen study` and the analytic backend through the command line: the files a study
//! writes, and one-line errors that leave nothing behind.

use std::path::PathBuf;
use std::process::Command;

fn sheen() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sheen"));
    c.env("SHEEN_VALIDATE", "1");
    c
}

/// Runs `sheen study SCENE --out OUT`.
fn study(scene: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    sheen()
        .arg("study")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-artifacts")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("target/ is writable");
    d
}

const SCENE: &str = r#"
[output]
width = 48
height = 36
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[light]]
type = "tube"
from = [-1.0, 3.0, 1.0]
to = [1.0, 3.0, 1.0]
samples = 4
[[object]]
mesh = "sphere"
[study]
subdivisions = [8, 16]
samples = [1, 8]
msaa = [1]
frames = 1
warmup = 0
ss = 2
"#;

#[test]
fn study_writes_the_table_the_json_the_diagram_and_every_image() {
    let dir = scratch("study");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.join("out");
    let r = study(&scene, &out);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(stdout.contains("studied 12 points"), "{stdout}");
    // The summary speaks in the study's metric (RMSE by default, its target the RMSE of
    // 40 dB: 10^(-40/20) = 0.01).
    assert!(stdout.contains("cheapest at rmse <= 1.000e-2"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2, "{csv}");
    assert!(
        csv.lines().skip(1).any(|l| l.contains(",true,")),
        "a Pareto point"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 12);
    assert_eq!(json["metric"], "rmse");
    for p in points {
        assert!(p["gpu_ms"].as_f64().is_some_and(|g| g > 0.0), "{p}");
        // One timed frame: the interval is the frame itself, with no coverage to claim.
        let i = &p["gpu_interval"];
        assert_eq!(i["lo"], p["gpu_ms"]);
        assert_eq!(i["hi"], p["gpu_ms"]);
        assert_eq!(i["coverage"], 0.0);
        assert!(p["triangles"].as_u64().unwrap() > 0);
        assert!(out.join(p["image"].as_str().unwrap()).is_file());
    }
    // Finer tessellation is closer to the truth for Phong at equal samples.
    let rmse = |sh: &str, s: u64| {
        points
            .iter()
            .find(|p| p["shading"] == sh && p["subdivisions"] == s && p["samples"] == 8)
            .map(|p| p["error"]["all"]["rmse"].as_f64().unwrap())
            .unwrap()
    };
    assert!(rmse("phong", 16) < rmse("phong", 8));
    let png = image::open(out.join("study.png")).unwrap();
    assert_eq!((png.width(), png.height()), (900, 600));
    let svg = std::fs::read_to_string(out.join("study.svg")).unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("GPU time"),
        "axis label in the SVG"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_study_values_and_obj_scenes_fail_in_one_line_without_output() {
    let dir = scratch("study-bad");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, SCENE.replace("msaa = [1]", "msaa = [3]")).unwrap();
    let out = dir.join("out");
    let r = study(&scene, &out);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1));
    assert!(err.contains("study.msaa: 3 is not 1, 2, 4 or 8"), "{err}");
    assert!(!out.exists());

    let obj = dir.join("o.toml");
    std::fs::write(
        &obj,
        format!(
            "[[object]]\nmesh = {:?}\n",
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("assets/pyramid.obj")
                .display()
                .to_string()
        ),
    )
    .unwrap();
    let png = dir.join("o.png");
    std::fs::write(&png, b"old").unwrap();
    let r = sheen()
        .args([
            "render",
            obj.to_str().unwrap(),
            "--backend",
            "analytic",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1));
    assert_eq!(
        err.trim()
            .lines()
            .filter(|l| !l.contains("conformant"))
            .count(),
        1,
        "{err}"
    );
    assert!(
        err.contains("object[0].mesh:")
            && err.contains("the analytic backend draws only built-in shapes"),
        "{err}"
    );
    assert_eq!(std::fs::read(&png).unwrap(), b"old");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_diff_writes_a_heatmap_with_a_legend_and_reports_flip() {
    use sheen::image::Image;
    use sheen::scene::Encoding;
    let dir = scratch("diff");
    let a = Image::from_f32(
        40,
        20,
        [0.5f32, 0.5, 0.5, 1.0].repeat(800),
        Encoding::Linear,
    );
    let mut px = a.linear();
    px[4 * 45] = 0.9;
    let b = Image::from_f32(40, 20, px, Encoding::Linear);
    let (pa, pb, heat) = (dir.join("a.exr"), dir.join("b.exr"), dir.join("h.png"));
    a.save(&pa).unwrap();
    b.save(&pb).unwrap();
    let r = sheen()
        .arg("compare")
        .args([&pa, &pb])
        .arg("--diff")
        .arg(&heat)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        stdout.contains("mean_abs") && stdout.contains("flip"),
        "{stdout}"
    );
    let h = image::open(&heat).unwrap();
    // The 40 x 20 body, widened for the labels, with the 32-pixel legend strip below.
    assert_eq!(h.height(), 20 + 32);
    assert!(h.width() >= 40);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn intervals_metrics_and_one_diagram_per_metric() {
    let dir = scratch("study-metrics");
    let scene = dir.join("s.toml");
    // 6 timed frames: the smallest count whose whole range is a 95% interval (96.9%).
    std::fs::write(
        &scene,
        SCENE
            .replace("frames = 1", "frames = 6")
            .replace("samples = [1, 8]", "samples = [8]"),
    )
    .unwrap();
    let out = dir.join("out");
    let r = sheen()
        .arg("study")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .args(["--metric", "all", "--shading", "gouraud,phong"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for m in [
        "rmse",
        "interior_rmse",
        "psnr",
        "interior_psnr",
        "max_abs",
        "flip",
        "interior_flip",
    ] {
        let png = image::open(out.join(format!("study-{m}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (900, 600), "{m}");
        let svg = std::fs::read_to_string(out.join(format!("study-{m}.svg"))).unwrap();
        assert!(
            svg.contains("cost interval"),
            "{m}: the legend names the bars"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    for p in json["points"].as_array().unwrap() {
        let i = &p["gpu_interval"];
        let (lo, med, hi) = (
            i["lo"].as_f64().unwrap(),
            i["median"].as_f64().unwrap(),
            i["hi"].as_f64().unwrap(),
        );
        assert!(lo <= med && med <= hi && lo > 0.0, "{p}");
        assert!(
            (i["coverage"].as_f64().unwrap() - (1.0 - 2.0 / 64.0)).abs() < 1e-12,
            "{p}"
        );
    }
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().contains("gpu_ms_lo,gpu_ms_hi"),
        "{csv}"
    );

    // A metric by name changes the summary's words; an unknown one is refused by name.
    let r = sheen()
        .arg("study")
        .arg(&scene)
        .arg("--out")
        .arg(dir.join("psnr"))
        .args(["--metric", "interior_psnr"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success() && stdout.contains("cheapest at interior_psnr >= 40"),
        "{stdout}"
    );
    let r = sheen()
        .arg("study")
        .arg(&scene)
        .arg("--out")
        .arg(dir.join("bad"))
        .args(["--metric", "ssim"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--metric \"ssim\"") && err.contains("interior_flip"),
        "{err}"
    );
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
