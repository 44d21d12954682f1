//! The command line as a user meets it: files written, errors printed, exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sheen(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the sheen binary runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The one line sheen prints for an error (other lines on stderr come from the driver).
fn error_line(o: &Output) -> String {
    let lines: Vec<String> = stderr(o)
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .map(String::from)
        .collect();
    assert_eq!(
        lines.len(),
        1,
        "exactly one error line expected, got: {}",
        stderr(o)
    );
    lines[0].clone()
}

#[test]
fn render_without_a_scene_writes_the_default_image() {
    let d = tempdir("default");
    let o = sheen(&d, &["render", "--report", "r.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(d.join("sheen.png")).unwrap().into_rgba8();
    assert_eq!((img.width(), img.height()), (960, 360));
    // Three spheres side by side: the centre of each third is covered and lit.
    for x in [160, 480, 800] {
        let p = img.get_pixel(x, 180);
        assert_eq!(p[3], 255, "sphere at x = {x} not covered");
        assert!(p[0] > 40, "sphere at x = {x} is dark: {p:?}");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("r.json")).unwrap()).unwrap();
    for key in [
        "device",
        "backend",
        "width",
        "height",
        "triangles",
        "timings_ms",
        "pipelines",
    ] {
        assert!(report.get(key).is_some(), "report lacks {key}");
    }
    for key in [
        "setup",
        "pipelines",
        "upload",
        "gpu",
        "readback",
        "write",
        "total",
    ] {
        assert!(
            report["timings_ms"].get(key).is_some(),
            "timings_ms lacks {key}"
        );
    }
    let shadings: Vec<&str> = report["pipelines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["shading"].as_str().unwrap())
        .collect();
    assert_eq!(shadings, ["flat", "gouraud", "phong"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn compare_cpu_reports_the_error() {
    let d = tempdir("compare");
    let o = sheen(
        &d,
        &[
            "render",
            "-o",
            "out.exr",
            "--compare",
            "cpu",
            "--report",
            "r.json",
            "--width",
            "240",
            "--height",
            "90",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("r.json")).unwrap()).unwrap();
    let err = &report["error"];
    assert_eq!(err["reference"], "cpu");
    assert!(
        err["interior"]["max_abs"].as_f64().unwrap() <= 1e-4,
        "{err}"
    );
    assert!(err["psnr_db"].as_f64().unwrap() > 60.0, "{err}");
    // The same numbers from `sheen compare` on two files.
    let o = sheen(
        &d,
        &[
            "render",
            "--backend",
            "cpu",
            "-o",
            "ref.exr",
            "--width",
            "240",
            "--height",
            "90",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sheen(
        &d,
        &[
            "compare", "out.exr", "ref.exr", "--diff", "heat.png", "--report", "c.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("c.json")).unwrap()).unwrap();
    assert_eq!(c["interior"]["max_abs"], err["interior"]["max_abs"]);
    assert!(d.join("heat.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_scenes_give_one_line_exit_1_and_leave_output_alone() {
    let d = tempdir("bad");
    std::fs::write(d.join("out.png"), b"precious").unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "unknown.toml",
            "[output]\nwidth = 10\ncolour = 3\n",
            &["unknown.toml:3:", "colour"],
        ),
        ("syntax.toml", "[camera]\nnear = = 1\n", &["syntax.toml:2:"]),
        (
            "range.toml",
            "[[object]]\nmesh = \"sphere\"\n[object.material]\nkd = [1.5, 0.0, 0.0]\n",
            &["range.toml", "object[0].material.kd", "1.5"],
        ),
        (
            "type.toml",
            "[output]\nwidth = \"wide\"\n",
            &["type.toml:2:", "wide"],
        ),
        (
            "light.toml",
            "[[light]]\ntype = \"laser\"\n",
            &["light.toml", "laser"],
        ),
        (
            "shape.toml",
            "[[object]]\nmesh = \"sphear\"\n",
            &["shape.toml", "object[0].mesh", "sphear"],
        ),
        (
            "noobj.toml",
            "[[object]]\nmesh = \"missing.obj\"\n",
            &["missing.obj"],
        ),
        (
            "badobj.toml",
            "[[object]]\nmesh = \"bad.obj\"\n",
            &["bad.obj", "vertex"],
        ),
        (
            "camera.toml",
            "[camera]\nup = [0.0, 0.0, 1.0]\nposition = [0.0, 0.0, 5.0]\n",
            &["camera.up", "parallel"],
        ),
    ];
    std::fs::write(d.join("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    for (name, text, needles) in cases {
        std::fs::write(d.join(name), text).unwrap();
        let o = sheen(&d, &["render", name, "-o", "out.png"]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        let line = error_line(&o);
        for n in *needles {
            assert!(line.contains(n), "{name}: {line:?} lacks {n:?}");
        }
        assert_eq!(
            std::fs::read(d.join("out.png")).unwrap(),
            b"precious",
            "{name} touched the output"
        );
    }
    // A missing scene file and an unwritable output are one-line errors too.
    let o = sheen(&d, &["render", "nope.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(error_line(&o).contains("nope.toml"));
    let o = sheen(
        &d,
        &[
            "render",
            "-o",
            "no/such/dir/x.png",
            "--width",
            "8",
            "--height",
            "8",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(error_line(&o).contains("no/such/dir/x.png"));
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn devices_lists_lavapipe() {
    /// Whether `line` is lavapipe's `sheen devices` line: four tab-separated fields, a name
    /// with "llvmpipe", kind "cpu", "Vulkan X.Y.Z" with X.Y >= 1.3, and exactly "usable".
    fn usable_lavapipe(line: &str) -> bool {
        let fields: Vec<&str> = line.split('\t').collect();
        let [name, kind, version, usable] = fields[..] else {
            return false;
        };
        let Some(numbers) = version.strip_prefix("Vulkan ") else {
            return false;
        };
        let Ok(parts) = numbers
            .split('.')
            .map(str::parse)
            .collect::<Result<Vec<u32>, _>>()
        else {
            return false;
        };
        let [major, minor, _patch] = parts[..] else {
            return false;
        };
        name.contains("llvmpipe") && kind == "cpu" && (major, minor) >= (1, 3) && usable == "usable"
    }

    // The checker must tell the documented line from near misses (the old check, "contains
    // `usable`", also matched "unusable"), or this test could pass on any output.
    for good in [
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.3.255\tusable",
        "llvmpipe (LLVM 19.1.7, 256 bits)\tcpu\tVulkan 1.4.305\tusable",
        "llvmpipe (LLVM 19.1.7, 256 bits)\tcpu\tVulkan 2.0.0\tusable",
    ] {
        assert!(
            usable_lavapipe(good),
            "rejected the documented form: {good:?}"
        );
    }
    for bad in [
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.2.255\tunusable: needs Vulkan 1.3",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.3.255\tunusable: needs Vulkan 1.3",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.2.255\tusable",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 0.9.0\tusable",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tdiscrete\tVulkan 1.3.255\tusable",
        "SwiftShader Device\tcpu\tVulkan 1.3.0\tusable",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.3.255\tusable\textra",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\tVulkan 1.3\tusable",
        "llvmpipe (LLVM 15.0.6, 256 bits) cpu Vulkan 1.3.255 usable",
        "llvmpipe (LLVM 15.0.6, 256 bits)\tcpu\t1.3.255\tusable",
    ] {
        assert!(!usable_lavapipe(bad), "accepted a near miss: {bad:?}");
    }

    let d = tempdir("devices");
    let o = sheen(&d, &["devices"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    // Each line is `NAME\tKIND\tVulkan X.Y.Z\tusable` (or `unusable: needs Vulkan 1.3`).
    // lavapipe is a CPU device named "llvmpipe (LLVM ...)" with Vulkan 1.3, so sheen must
    // list it as usable; the version is parsed, not matched, so a later one passes as well.
    assert!(
        out.lines().any(usable_lavapipe),
        "expected a line `llvmpipe...\tcpu\tVulkan X.Y.Z\tusable` with X.Y >= 1.3, got:\n{out}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn device_filter_that_matches_nothing_names_what_exists() {
    let d = tempdir("nodev");
    let o = sheen(&d, &["render", "--device", "no-such-gpu", "-o", "x.png"]);
    assert_eq!(o.status.code(), Some(1));
    let line = error_line(&o);
    assert!(
        line.contains("no-such-gpu") && line.contains("sees"),
        "{line}"
    );
    assert!(!d.join("x.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bench_reports_the_documented_keys() {
    let d = tempdir("bench");
    let o = Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(["bench", "--frames", "2", "--report", "b.json"])
        .current_dir(&d)
        .env("NODEVICE_SELECT", "1")
        .env("SHEEN_VALIDATE", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("specialized") && table.contains("generic"),
        "{table}"
    );
    let b: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("b.json")).unwrap()).unwrap();
    for key in [
        "frame_ms_median",
        "gpu_ms_median",
        "first_image_ms",
        "pipelines_ms_cold",
        "pipelines_ms_cached",
        "frames",
    ] {
        assert!(b[key].is_number(), "bench report lacks {key}: {b}");
        assert!(
            b["unspecialized"][key].is_number() || key == "first_image_ms",
            "unspecialized lacks {key}"
        );
    }
    assert_eq!(b["frames"], 2);
    // The first image's steps add up to its total, and the floor (a process that only
    // opens the device) lies under it.
    let f = &b["first_image"];
    let num = |k: &str| {
        f[k].as_f64()
            .unwrap_or_else(|| panic!("first_image.{k}: {f}"))
    };
    let parts: f64 = [
        "setup_ms",
        "pipelines_ms",
        "upload_ms",
        "first_draw_ms",
        "write_ms",
        "rest_ms",
    ]
    .iter()
    .map(|k| num(k))
    .sum();
    assert!(
        (parts - num("total_ms")).abs() < 1e-6 * num("total_ms").max(1.0),
        "{f}"
    );
    assert!(
        num("floor_ms") > 0.0 && num("floor_ms") < num("total_ms"),
        "{f}"
    );
    assert!(
        (num("above_floor_ms") - (num("total_ms") - num("floor_ms"))).abs() < 1e-9,
        "{f}"
    );
    // The floor with a first draw lies between the floor and the first image, which draws
    // more than it does.
    assert!(
        num("least_draw_ms") > num("floor_ms") && num("least_draw_ms") < num("total_ms"),
        "{f}"
    );
    assert!(
        (num("above_least_draw_ms") - (num("total_ms") - num("least_draw_ms"))).abs() < 1e-9,
        "{f}"
    );
    assert!(table.contains("floor (instance + device alone)"), "{table}");
    assert!(table.contains("with the least first draw"), "{table}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn explain_lists_pipelines_resources_and_what_was_left_out() {
    let d = tempdir("explain");
    let o = sheen(
        &d,
        &[
            "render",
            "--explain",
            "--no-cache",
            "--width",
            "64",
            "--height",
            "24",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "pipelines:",
        "flat (perspective)",
        "resources:",
        "image depth",
        "left out:",
        "msaa = 1",
    ] {
        assert!(
            out.contains(needle),
            "--explain output lacks {needle:?}:\n{out}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn frames_of_an_animation_are_written_and_bad_ranges_refused() {
    let d = tempdir("frames");
    std::fs::write(
        d.join("a.toml"),
        "[output]\nwidth = 32\nheight = 24\n[[object]]\nmesh = \"cube\"\n[animation]\nframes = 4\n[[animation.key]]\nframe = 0\nposition = [0.0, 1.0, 5.0]\n[[animation.key]]\nframe = 3\nposition = [4.0, 1.0, 3.0]\n",
    )
    .unwrap();
    let o = sheen(
        &d,
        &["render", "a.toml", "--frames", "0..4", "-o", "f-###.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 0..4 {
        assert!(
            d.join(format!("f-{k:03}.png")).exists(),
            "frame {k} missing"
        );
    }
    let o = sheen(&d, &["render", "a.toml", "--frames", "2..9", "-o", "g.png"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(error_line(&o).contains("outside"), "{}", stderr(&o));
    assert!(!d.join("g-0002.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn several_scenes_each_give_the_image_of_a_single_render() {
    let d = tempdir("several");
    let scene =
        |mesh: &str| format!("[output]\nwidth = 40\nheight = 30\n[[object]]\nmesh = \"{mesh}\"\n");
    for (name, mesh) in [("a", "cube"), ("b", "sphere"), ("c", "torus")] {
        std::fs::write(d.join(format!("{name}.toml")), scene(mesh)).unwrap();
    }
    std::fs::create_dir_all(d.join("out")).unwrap();
    let o = sheen(&d, &["render", "a.toml", "b.toml", "c.toml", "-o", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for name in ["a", "b", "c"] {
        let single = format!("{name}-single.png");
        let one = sheen(&d, &["render", &format!("{name}.toml"), "-o", &single]);
        assert!(one.status.success(), "{}", stderr(&one));
        let batch = std::fs::read(d.join("out").join(format!("{name}.png"))).unwrap();
        assert_eq!(batch, std::fs::read(d.join(&single)).unwrap(), "{name}");
        assert!(stdout.contains(&format!("out/{name}.png")), "{stdout}");
    }
    // One bad scene among them: one line naming it, and no image written at all.
    std::fs::write(d.join("bad.toml"), "[output]\nwidth = -3\n").unwrap();
    std::fs::create_dir_all(d.join("out2")).unwrap();
    let o = sheen(&d, &["render", "a.toml", "bad.toml", "-o", "out2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(error_line(&o).contains("bad.toml"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(d.join("out2")).unwrap().count(), 0);
    std::fs::remove_dir_all(&d).unwrap();
}
