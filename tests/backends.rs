//! Every backend through every entry point: one render, a sequence of cameras, several
//! scenes, `--frames`, `--compare`, `sheen test` and `sheen study`'s ground truth each run
//! the backend asked for. "Ran the backend" is checked against the backends' own modules
//! called directly (`sheen::cpu::render`, `sheen::analytic::render`), not against the
//! renderer's word for it.

use sheen::gpu::PixelPool;
use sheen::image::{Format, Image, Pixels};
use sheen::shading::Prepared;
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Built-in shapes only (the analytic backend draws nothing else), two lights, a camera
/// path of three frames that moves the eye.
const SCENE: &str = r#"
[output]
width = 48
height = 32
[camera]
position = [0.0, 0.5, 4.0]
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[light]]
type = "directional"
direction = [-1.0, -0.5, -1.0]
intensity = [0.3, 0.3, 0.3]
[[object]]
mesh = "sphere"
subdivisions = 12
shading = "phong"
[animation]
frames = 3
[[animation.key]]
frame = 0
position = [0.0, 0.5, 4.0]
[[animation.key]]
frame = 2
position = [3.0, 1.5, 2.5]
"#;

fn scene() -> Scene {
    Scene::from_toml(SCENE, None).expect("a valid scene")
}

fn renderer(backend: Backend) -> Renderer {
    Renderer::new(&RenderOptions {
        backend,
        validate: true,
        ..RenderOptions::default()
    })
    .expect("a renderer (a Vulkan device for the GPU)")
}

/// The PNG file a renderer's image becomes (the CPU and analytic backends keep float
/// pixels and quantize here, as `sheen render` does when it writes).
fn rgba8(image: &Image) -> Vec<u8> {
    image.encode(Format::Png, Path::new("x.png")).expect("PNG")
}

/// What the backend's own module draws for `scene` (`None` for the GPU, which has no
/// second implementation to ask).
/// Float pixels, bit for bit: the GPU (f32) and the CPU reference (f64) agree to about
/// 1e-6 but not to the bit, so these tell every backend apart where 8 bits may not.
fn bits(image: &Image) -> Vec<u32> {
    match &image.pixels {
        Pixels::Rgba32F(p) => p.iter().map(|v| v.to_bits()).collect(),
        Pixels::Rgba8(_) => panic!("expected a float image"),
    }
}

fn direct_image(backend: Backend, scene: &Scene) -> Option<Image> {
    match backend {
        Backend::Gpu => None,
        Backend::Cpu => Some(sheen::cpu::render(
            &Prepared::new(scene, None).expect("a valid scene"),
        )),
        Backend::Analytic => Some(sheen::analytic::render(scene, 1).expect("representable")),
    }
}

fn direct(backend: Backend, scene: &Scene) -> Option<Vec<u8>> {
    direct_image(backend, scene).map(|i| rgba8(&i))
}

fn at_frame(scene: &Scene, k: u32) -> Scene {
    let mut s = scene.clone();
    let animation = s.animation.clone().expect("an animation");
    s.camera = animation.camera_at(&scene.camera, k);
    s
}

#[test]
fn every_backend_renders_what_its_own_module_draws() {
    let scene = scene();
    let images: Vec<Vec<u32>> = Backend::ALL
        .iter()
        .map(|&b| {
            let r = renderer(b).render(&scene, Format::Exr).expect("render");
            assert_eq!(r.report.backend, b.name());
            assert_eq!(r.report.memory.is_some(), b == Backend::Gpu);
            if let Some(expected) = direct_image(b, &scene) {
                assert!(
                    bits(&r.image) == bits(&expected),
                    "{b:?}: not its module's image"
                );
            } else {
                assert!(!r.report.pipelines.is_empty(), "the GPU builds pipelines");
            }
            bits(&r.image)
        })
        .collect();
    // The three differ (rasterized f32, rasterized f64, exact shapes), so equality above
    // cannot be met by the wrong backend.
    assert!(images[0] != images[1] && images[1] != images[2] && images[0] != images[2]);
}

#[test]
fn a_sequence_of_cameras_runs_the_same_backend_as_one_render() {
    let scene = scene();
    for b in Backend::ALL {
        let r = renderer(b);
        let cameras: Vec<_> = (0..3).map(|k| at_frame(&scene, k).camera).collect();
        let mut frames = Vec::new();
        r.render_cameras(
            &scene,
            &cameras,
            Format::Png,
            &PixelPool::default(),
            |i, img| {
                frames.push((i, rgba8(&img)));
                Ok(())
            },
        )
        .expect("a sequence");
        assert_eq!(frames.iter().map(|f| f.0).collect::<Vec<_>>(), [0, 1, 2]);
        for (k, image) in frames {
            let single = at_frame(&scene, k as u32);
            let expected = rgba8(&r.render(&single, Format::Png).expect("render").image);
            assert!(
                image == expected,
                "{b:?}: frame {k} differs from a single render"
            );
            if let Some(d) = direct(b, &single) {
                assert!(image == d, "{b:?}: frame {k} is not its module's image");
            }
        }
    }
}

fn sheen(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("NODEVICE_SELECT", "1")
        .env("SHEEN_VALIDATE", "1")
        .output()
        .expect("the sheen binary runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-backends-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

fn png(path: &Path) -> Vec<u8> {
    std::fs::read(path).expect("a PNG file")
}

#[test]
fn the_command_line_runs_the_backend_asked_for_at_every_entry_point() {
    let d = tempdir("cli");
    std::fs::write(d.join("a.toml"), SCENE).expect("write");
    std::fs::write(
        d.join("b.toml"),
        SCENE.replace("shading = \"phong\"", "shading = \"flat\""),
    )
    .expect("write");
    let scene_a = scene();
    let scene_b = Scene::load(&d.join("b.toml")).expect("b");
    for b in Backend::ALL {
        let name = b.name();
        let ok = |o: &std::process::Output| {
            assert!(
                o.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&o.stderr)
            )
        };
        let lib = renderer(b);
        let expect = |s: &Scene| rgba8(&lib.render(s, Format::Png).expect("render").image);
        // One render, with its report.
        let o = sheen(
            &d,
            &[
                "render",
                "a.toml",
                "--backend",
                name,
                "-o",
                "one.png",
                "--report",
                "r.json",
            ],
        );
        ok(&o);
        assert!(
            png(&d.join("one.png")) == expect(&scene_a),
            "{name}: render"
        );
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("r.json")).expect("report"))
                .expect("JSON");
        assert_eq!(report["backend"], name);
        // --frames.
        let o = sheen(
            &d,
            &[
                "render",
                "a.toml",
                "--backend",
                name,
                "--frames",
                "0..3",
                "-o",
                "f-#.png",
            ],
        );
        ok(&o);
        for k in 0..3 {
            let file = d.join(format!("f-{k}.png"));
            assert!(
                png(&file) == expect(&at_frame(&scene_a, k)),
                "{name}: --frames, frame {k}"
            );
        }
        // Several scenes.
        let out = d.join(format!("many-{name}"));
        std::fs::create_dir_all(&out).expect("dir");
        let o = sheen(
            &d,
            &[
                "render",
                "a.toml",
                "b.toml",
                "--backend",
                name,
                "-o",
                out.to_str().expect("utf-8"),
            ],
        );
        ok(&o);
        assert!(
            png(&out.join("a.png")) == expect(&scene_a),
            "{name}: several scenes, a"
        );
        assert!(
            png(&out.join("b.png")) == expect(&scene_b),
            "{name}: several scenes, b"
        );
        // --compare with a backend: against the same backend the error is exactly 0, and the
        // reference really is that backend's image (nonzero against the others).
        for reference in ["cpu", "analytic"] {
            let o = sheen(
                &d,
                &[
                    "render",
                    "a.toml",
                    "--backend",
                    name,
                    "-o",
                    "c.png",
                    "--compare",
                    reference,
                    "--report",
                    "c.json",
                ],
            );
            ok(&o);
            let c: serde_json::Value =
                serde_json::from_slice(&std::fs::read(d.join("c.json")).expect("report"))
                    .expect("JSON");
            assert_eq!(c["error"]["reference"], reference);
            let rmse = c["error"]["rmse"].as_f64().expect("rmse");
            if reference == name {
                assert_eq!(rmse, 0.0, "{name} against itself");
            } else {
                assert!(rmse > 0.0, "{name} against {reference}");
            }
        }
    }
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn sheen_test_renders_its_suite_with_the_backend_asked_for() {
    let d = tempdir("suite");
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).expect("dir");
    // A float golden from the CPU module itself: `sheen test --cpu` matches it exactly.
    sheen::cpu::render(&Prepared::new(&scene(), None).expect("a valid scene"))
        .save(&suite.join("a.exr"))
        .expect("golden");
    std::fs::write(
        suite.join("a.toml"),
        format!("{SCENE}\n[test]\nmax_abs = 0.0\n"),
    )
    .expect("write");
    let o = sheen(&d, &["test", "suite", "--cpu", "--artifacts", "art"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The GPU's image is not bit-identical to the f64 reference: with max_abs = 0 it must
    // fail, which shows it was the GPU that rendered.
    let o = sheen(&d, &["test", "suite", "--artifacts", "art"]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&d).expect("clean up");
}

#[test]
fn the_cpu_memory_guard_holds_for_sequences_too() {
    // 16384 x 16384 with msaa 4 needs about 44 GiB of f64 samples: refused by one line before
    // any allocation, for a single render and for --frames alike.
    let d = tempdir("guard");
    let big = SCENE
        .replace("width = 48", "width = 16384")
        .replace("height = 32", "height = 16384\nmsaa = 4");
    std::fs::write(d.join("big.toml"), big).expect("write");
    for args in [
        vec!["render", "big.toml", "--backend", "cpu", "-o", "big.png"],
        vec![
            "render",
            "big.toml",
            "--backend",
            "cpu",
            "--frames",
            "0..2",
            "-o",
            "f-#.png",
        ],
    ] {
        let o = sheen(&d, &args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        let line = err
            .lines()
            .find(|l| l.starts_with("sheen: "))
            .expect("an error line");
        assert!(
            line.contains("CPU reference") && line.contains("GiB"),
            "{args:?}: {line}"
        );
        assert!(
            !d.join("big.png").exists() && !d.join("f-0.png").exists(),
            "{args:?}: wrote output"
        );
    }
    std::fs::remove_dir_all(&d).expect("clean up");
}

/// `Renderer::with_scene` loads the scene while the backend opens: its first render (which
/// takes what was loaded) and later ones are `Renderer::new`'s, for every backend and with a
/// size override, and another scene rendered first does not get what was loaded.
#[test]
fn a_renderer_opened_with_its_scene_renders_as_one_opened_alone() {
    let scene = scene();
    let other = at_frame(&scene, 2);
    for b in Backend::ALL {
        let options = RenderOptions {
            backend: b,
            validate: true,
            width: Some(40),
            ..RenderOptions::default()
        };
        let alone = Renderer::new(&options).expect("a renderer");
        let image =
            |r: &Renderer, s: &Scene| bits(&r.render(s, Format::Exr).expect("render").image);
        let (expected, expected_other) = (image(&alone, &scene), image(&alone, &other));
        assert!(expected != expected_other, "the camera moved");
        let r = Renderer::with_scene(&options, &scene).expect("a renderer");
        assert!(image(&r, &scene) == expected, "{b:?}: the first render");
        assert!(image(&r, &scene) == expected, "{b:?}: a second render");
        let r = Renderer::with_scene(&options, &scene).expect("a renderer");
        assert!(
            image(&r, &other) == expected_other,
            "{b:?}: another scene first"
        );
        assert!(image(&r, &scene) == expected, "{b:?}: then its own");
    }
}

/// Loading and opening the device run side by side, and each fails as it does alone; where
/// both fail, the scene's error is reported.
#[test]
fn where_the_scene_and_the_device_both_fail_the_scene_s_error_is_reported() {
    let d = tempdir("both-fail");
    std::fs::write(d.join("bad.toml"), "[[object]]\nmesh = \"missing.obj\"\n").expect("write");
    let bad = Scene::load(&d.join("bad.toml")).expect("the scene file itself is valid");
    let no_device = RenderOptions {
        device: Some("no device has this name".into()),
        ..RenderOptions::default()
    };
    let error = |o: &RenderOptions, s: &Scene| {
        Renderer::with_scene(o, s)
            .err()
            .expect("an error")
            .to_string()
    };
    let e = error(&no_device, &bad);
    assert!(e.contains("missing.obj"), "{e}");
    let e = error(&RenderOptions::default(), &bad);
    assert!(e.contains("missing.obj"), "{e}");
    let e = error(&no_device, &scene());
    assert!(e.contains("no device has this name"), "{e}");
}
