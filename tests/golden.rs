//! Golden-image testing as a CI user meets it: `sheen compare` thresholds and exit codes,
//! `sheen test` on the committed example suite (pass, perturbed, bless), and the Rust helper.

use sheen::image::Image;
use sheen::scene::Encoding;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sheen(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("NODEVICE_SELECT", "1")
        .env("SHEEN_VALIDATE", "1")
        .env_remove("SHEEN_BLESS")
        .output()
        .expect("sheen runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-golden-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A 16x16 grey image, and the same with one channel of one pixel raised by 20 codes.
fn pair(dir: &Path) -> f64 {
    let a = [128u8, 128, 128, 255].repeat(256);
    let mut b = a.clone();
    b[(5 * 16 + 7) * 4] = 148;
    let save = |name: &str, px: Vec<u8>| {
        Image {
            width: 16,
            height: 16,
            pixels: sheen::image::Pixels::Rgba8(px),
            encoding: Encoding::Linear,
        }
        .save(&dir.join(name))
        .unwrap()
    };
    save("a.png", a);
    save("b.png", b);
    20.0 / 255.0
}

#[test]
fn compare_thresholds_just_inside_pass_and_just_outside_fail() {
    let d = tempdir("thresholds");
    let err = pair(&d);
    let mse = err * err / (3.0 * 256.0);
    let (rmse, psnr) = (mse.sqrt(), 10.0 * (1.0 / mse).log10());
    let cases: Vec<(String, String, &str)> = vec![
        ("--max-abs".into(), format!("{}", err + 1e-6), "pass"),
        ("--max-abs".into(), format!("{}", err - 1e-6), "max_abs"),
        ("--max-rmse".into(), format!("{}", rmse * 1.0001), "pass"),
        ("--max-rmse".into(), format!("{}", rmse * 0.9999), "rmse"),
        ("--min-psnr".into(), format!("{}", psnr - 0.001), "pass"),
        ("--min-psnr".into(), format!("{}", psnr + 0.001), "psnr"),
    ];
    for (flag, value, expect) in &cases {
        let o = sheen(
            &d,
            &[
                "compare",
                "a.png",
                "b.png",
                flag,
                value,
                "--artifacts",
                "art",
            ],
        );
        if *expect == "pass" {
            assert_eq!(o.status.code(), Some(0), "{flag} {value}: {}", text(&o));
        } else {
            assert_eq!(o.status.code(), Some(1), "{flag} {value}: {}", text(&o));
            let line = String::from_utf8_lossy(&o.stderr)
                .lines()
                .find(|l| l.starts_with("sheen: "))
                .unwrap_or_default()
                .to_string();
            assert!(
                line.contains(expect) && (line.contains("exceeds") || line.contains("below")),
                "{line}"
            );
        }
    }
    for f in ["a-actual.png", "a-expected.png", "a-diff.png"] {
        assert!(d.join("art").join(f).exists(), "{f} not written on failure");
    }
    // FLIP: identical images have mean 0; these differ in one pixel.
    let o = sheen(
        &d,
        &[
            "compare",
            "a.png",
            "a.png",
            "--flip-mean",
            "0",
            "--artifacts",
            "art2",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = sheen(
        &d,
        &[
            "compare",
            "a.png",
            "b.png",
            "--flip-percentile",
            "100:0.0001",
            "--artifacts",
            "art2",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    // Usage and I/O errors exit 2.
    let o = sheen(&d, &["compare", "a.png", "missing.png", "--max-abs", "0.1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = sheen(&d, &["compare", "a.png", "b.png", "--flip-percentile", "x"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

fn copy_suite(to: &Path) {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    for e in std::fs::read_dir(&src).unwrap().flatten() {
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    // The suite's OBJ path is relative to examples/suite; keep it resolvable.
    let scene = to.join("pyramid_tube.toml");
    let fixed = std::fs::read_to_string(&scene).unwrap().replace(
        "../../assets/",
        &format!("{}/assets/", env!("CARGO_MANIFEST_DIR")),
    );
    std::fs::write(&scene, fixed).unwrap();
}

#[test]
fn the_example_suite_passes_fails_when_perturbed_and_bless_repairs_it() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let o = sheen(
        &root,
        &[
            "test",
            "examples/suite",
            "--artifacts",
            "target/sheen-artifacts",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("4 passed, 0 failed"),
        "{}",
        text(&o)
    );

    let d = tempdir("suite");
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    copy_suite(&suite);
    // Perturb one golden: brighten a block of covered pixels.
    let golden = suite.join("spheres.png");
    let mut img = Image::load(&golden).unwrap();
    if let sheen::image::Pixels::Rgba8(px) = &mut img.pixels {
        for y in 30..40usize {
            for x in 90..100usize {
                let i = (y * 192 + x) * 4;
                px[i] = px[i].saturating_add(60);
            }
        }
    }
    img.save(&golden).unwrap();
    let o = sheen(
        &d,
        &["test", "suite", "--junit", "j.xml", "--artifacts", "art"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    assert!(
        out.contains("spheres") && out.contains("max_abs") && out.contains("exceeds"),
        "{out}"
    );
    assert!(out.contains("3 passed, 1 failed"), "{out}");
    for f in [
        "spheres-actual.png",
        "spheres-expected.png",
        "spheres-diff.png",
    ] {
        assert!(d.join("art").join(f).exists(), "{f} missing");
    }
    let junit = std::fs::read_to_string(d.join("j.xml")).unwrap();
    assert!(
        junit.contains("tests=\"4\" failures=\"1\"") && junit.contains("<failure"),
        "{junit}"
    );
    // Bless rewrites the golden; then the suite passes again.
    let o = sheen(&d, &["test", "suite", "--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("rewrote"), "{}", text(&o));
    let o = sheen(&d, &["test", "suite"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // A missing golden fails without --bless and is written with it.
    std::fs::remove_file(suite.join("torus_rect.png")).unwrap();
    let o = sheen(&d, &["test", "suite"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("missing"), "{}", text(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn assert_matches_passes_on_a_match_and_panics_with_artifacts_on_a_mismatch() {
    let d = tempdir("assert");
    pair(&d);
    let a = Image::load(&d.join("a.png")).unwrap();
    let t = sheen::testing::Thresholds {
        max_abs: Some(0.01),
        ..Default::default()
    };
    sheen::testing::assert_matches(&a, d.join("a.png"), &t);
    std::env::set_var("SHEEN_ARTIFACTS", d.join("art"));
    let r = std::panic::catch_unwind(|| sheen::testing::assert_matches(&a, d.join("b.png"), &t));
    let msg = match r {
        Err(e) => e.downcast_ref::<String>().cloned().unwrap_or_default(),
        Ok(()) => panic!("a 20-code difference passed a 0.01 threshold"),
    };
    assert!(
        msg.contains("max_abs") && msg.contains("b-diff.png"),
        "{msg}"
    );
    assert!(d.join("art/b-diff.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_benchmark_scenes_are_what_the_readme_says() {
    // docs/performance.md names each scene of examples/bench/ by its size and triangle count
    // ("512², 2k triangles", "1920×1080, 500k triangles"). The expected counts come from the
    // spec's tessellation rule, not from the renderer: a UV sphere of s segments around the y
    // axis and r = ceil(s/2) rings has a triangle fan of s triangles at each pole and r - 2
    // bands of s quads (2 triangles each) between them, 2s + 2s(r - 2) = 2s(r - 1) triangles.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let docs_path = ["docs/performance.md", "README.md"]
        .map(|p| root.join(p))
        .into_iter()
        .find(|p| p.exists())
        .unwrap();
    let docs = std::fs::read_to_string(&docs_path).unwrap();
    let sphere_triangles = |s: u32| 2 * s * (s.div_ceil(2) - 1);
    // Pixel size in a label: "512²" (square), "1920×1080", or "1080p" (16:9).
    fn label_size(label: &str) -> (u32, u32) {
        let mut parsed = label.split([',', ' ']).filter_map(|t| {
            if let Some(n) = t.strip_suffix('²') {
                let n = n.parse().ok()?;
                Some((n, n))
            } else if let Some((w, h)) = t.split_once('×') {
                Some((w.parse().ok()?, h.parse().ok()?))
            } else {
                let h: u32 = t.strip_suffix('p')?.parse().ok()?;
                Some((h * 16 / 9, h))
            }
        });
        parsed
            .next()
            .unwrap_or_else(|| panic!("no size in {label:?}"))
    }
    // Triangle count in a label: "2k triangles", "2k-triangle" or "2k tris" is 2,000.
    fn label_triangles(label: &str) -> u64 {
        let tokens: Vec<&str> = label
            .split([',', ' ', '-'])
            .filter(|t| !t.is_empty())
            .collect();
        let count = tokens
            .windows(2)
            .find(|w| w[1].starts_with("tri"))
            .unwrap_or_else(|| panic!("no triangle count in {label:?}"))[0];
        match count.strip_suffix('k') {
            Some(n) => n.parse::<u64>().unwrap() * 1000,
            None => count.parse().unwrap(),
        }
    }
    // The label reader on the forms the docs use (and the short ones they may use).
    assert_eq!(label_size("512², 2k triangles"), (512, 512));
    assert_eq!(label_size("1920×1080, 500k triangles"), (1920, 1080));
    assert_eq!(label_size("500k tris 1080p"), (1920, 1080));
    assert_eq!(label_triangles("512², 2k-triangle Phong sphere"), 2_000);
    assert_eq!(
        label_triangles("512², 100k triangles, same lights"),
        100_000
    );
    assert_eq!(label_triangles("2k tris 512²"), 2_000);
    // The closed form itself, on counts small enough to draw: s = 4 is an octahedron (8),
    // s = 3 two fans of 3 triangles (6), s = 6 fans of 6 and one band of 6 quads (24).
    assert_eq!(
        [3, 4, 6].map(sphere_triangles),
        [6, 8, 24],
        "the closed form 2s(ceil(s/2) - 1) on hand-counted spheres"
    );
    for (name, label, lights) in [
        (
            "sphere_2k_one_light",
            "512², 2k-triangle Phong sphere, one point light, no specular",
            "point",
        ),
        (
            "sphere_2k",
            "512², 2k triangles, point light with attenuation + directional",
            "point+directional",
        ),
        (
            "sphere_100k",
            "512², 100k triangles, same lights",
            "point+directional",
        ),
        (
            "sphere_500k_1080p",
            "1920×1080, 500k triangles, same lights",
            "point+directional",
        ),
    ] {
        assert!(
            docs.contains(label),
            "{}: no longer names {name}.toml as {label:?}; update this test with the docs",
            docs_path.display()
        );
        let (w, h) = label_size(label);
        let labelled = label_triangles(label);
        let path = root.join(format!("examples/bench/{name}.toml"));
        let scene = sheen::Scene::load(&path).unwrap();
        assert_eq!(
            (scene.output.width, scene.output.height),
            (w, h),
            "{name}: the docs' {label:?} says {w}x{h} pixels"
        );
        assert_eq!(scene.objects.len(), 1, "{name}: one object, a sphere");
        let object = &scene.objects[0];
        assert_eq!(object.mesh, "sphere", "{name}: the docs describe a sphere");
        let expected = sphere_triangles(object.subdivisions);
        assert!(
            (f64::from(expected) / labelled as f64 - 1.0).abs() < 0.02,
            "{name}: subdivisions = {} gives 2s(ceil(s/2) - 1) = {expected} triangles, not \
             within 2% of the {labelled} the docs' {label:?} says",
            object.subdivisions
        );
        // What the renderers draw is that closed form exactly.
        let p = sheen::shading::Prepared::new(&scene, None).unwrap();
        assert_eq!(
            p.triangle_count(),
            expected as usize,
            "{name}: a UV sphere of s = {} draws 2s(ceil(s/2) - 1) triangles",
            object.subdivisions
        );
        let kinds: Vec<&str> = scene
            .lights
            .iter()
            .map(|l| match l {
                sheen::scene::Light::Point { .. } => "point",
                sheen::scene::Light::Directional { .. } => "directional",
                sheen::scene::Light::Rect { .. } => "rect",
                sheen::scene::Light::Tube { .. } => "tube",
                sheen::scene::Light::Spot { .. } => "spot",
            })
            .collect();
        assert_eq!(kinds.join("+"), lights, "{name}: the docs' {label:?}");
    }
}
