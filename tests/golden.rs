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
        String::from_utf8_lossy(&o.stdout).contains("3 passed, 0 failed"),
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
    assert!(out.contains("2 passed, 1 failed"), "{out}");
    for f in [
        "spheres-actual.png",
        "spheres-expected.png",
        "spheres-diff.png",
    ] {
        assert!(d.join("art").join(f).exists(), "{f} missing");
    }
    let junit = std::fs::read_to_string(d.join("j.xml")).unwrap();
    assert!(
        junit.contains("tests=\"3\" failures=\"1\"") && junit.contains("<failure"),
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
    // examples/bench/: the README's Performance figures name these sizes.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/bench");
    for (name, (w, h), triangles) in [
        ("sphere_2k", (512, 512), 2_000),
        ("sphere_2k_one_light", (512, 512), 2_000),
        ("sphere_100k", (512, 512), 100_000),
        ("sphere_500k_1080p", (1920, 1080), 500_000),
    ] {
        let scene = sheen::Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
        let p = sheen::shading::Prepared::new(&scene, None).unwrap();
        assert_eq!((p.width, p.height), (w, h), "{name}");
        let n = p.triangle_count() as f64;
        assert!(
            (n / triangles as f64 - 1.0).abs() < 0.02,
            "{name}: {n} triangles"
        );
        assert_eq!(
            p.lights.len(),
            if name.ends_with("one_light") { 1 } else { 2 }
        );
    }
}
