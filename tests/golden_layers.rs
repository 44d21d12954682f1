//! Layer goldens in `sheen test`: a case whose scene asks for depth and object ids is
//! blessed, passes, fails naming `depth` with its artifacts when the depth golden is
//! perturbed, fails when a layer golden is missing, and reads a layer PNG golden. The CPU
//! reference renders: what is checked here is the suite, not a backend.

use sheen::layers::files::{encode_layer_exr, encode_png, load_layer, DEFAULT_DEPTH_SCALE};
use sheen::layers::{Layer, LayerData};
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
    let d = std::env::temp_dir().join(format!("sheen-golden-layers-{name}-{}", std::process::id()));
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

/// The table line of case `name` in `sheen test`'s standard output.
fn table_line(o: &Output, name: &str) -> String {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .find(|l| l.starts_with(name))
        .unwrap_or_default()
        .to_string()
}

const SCENE: &str = r#"
[output]
width = 48
height = 36
layers = ["depth", "object_id"]

[camera]
position = [0.0, 1.2, 4.5]
look_at = [0.0, 0.2, 0.0]
fov_y_degrees = 40.0

[[light]]
type = "point"
position = [2.0, 4.0, 3.0]

[[object]]
mesh = "plane"
rotate_degrees = [20.0, 0.0, 0.0]
scale = [3.0, 1.0, 3.0]

[[object]]
mesh = "sphere"
subdivisions = 16
translate = [0.0, 0.6, 0.8]
scale = [0.6, 0.6, 0.6]

[test.layers.depth]
max_rel = 1e-4
"#;

#[test]
fn layer_goldens_are_blessed_pass_fail_when_perturbed_and_fail_when_missing() {
    let d = tempdir("suite");
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(suite.join("case.toml"), SCENE).unwrap();
    let depth = suite.join("case.depth.exr");
    let ids = suite.join("case.object_id.exr");

    // No goldens: every one is missing, each named.
    let o = sheen(&d, &["test", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let line = table_line(&o, "case");
    assert!(
        line.contains("depth FAIL: golden suite/case.depth.exr is missing")
            && line.contains("object_id FAIL: golden suite/case.object_id.exr is missing"),
        "{line}"
    );

    // Bless writes colour and both layers, the layers as EXR; then the case passes.
    let o = sheen(&d, &["test", "suite", "--cpu", "--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        table_line(&o, "case").contains("depth blessed: wrote new golden"),
        "{}",
        text(&o)
    );
    assert!(suite.join("case.png").exists() && depth.exists() && ids.exists());
    let o = sheen(&d, &["test", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let line = table_line(&o, "case");
    assert!(
        line.contains("color pass:")
            && line.contains("depth pass: max_abs 0.000e0")
            && line.contains("object_id pass: ids differ at 0 of 1728 px"),
        "{line}"
    );

    // Depth 0.1% further everywhere: max_rel 1e-3 against the table's 1e-4.
    let mut golden = load_layer(&depth, Layer::Depth, DEFAULT_DEPTH_SCALE).unwrap();
    let LayerData::F32(v) = &mut golden.data else {
        panic!("depth holds floats")
    };
    let covered = v.iter().filter(|d| d.is_finite()).count();
    assert!(covered > 500, "{covered} covered pixels");
    for d in v.iter_mut().filter(|d| d.is_finite()) {
        *d *= 1.001;
    }
    std::fs::write(&depth, encode_layer_exr(&golden).unwrap()).unwrap();
    let o = sheen(
        &d,
        &[
            "test",
            "suite",
            "--cpu",
            "--junit",
            "j.xml",
            "--artifacts",
            "art",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let line = table_line(&o, "case");
    assert!(line.contains(" FAIL "), "{line}");
    assert!(
        line.contains("color pass:")
            && line.contains("depth FAIL: max_rel 9.99")
            && line.contains("exceeds 0.0001 by")
            && line.contains("object_id pass"),
        "{line}"
    );
    assert!(!line.contains("max_mismatch"), "{line}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 passed, 1 failed"));
    let art = d.join("art");
    for f in [
        "case.depth-actual.exr",
        "case.depth-expected.exr",
        "case.depth-diff.png",
    ] {
        assert!(art.join(f).exists(), "{f} not written: {line}");
        assert!(line.contains(f), "{line} does not name {f}");
    }
    for f in ["case-actual.png", "case.object_id-actual.exr"] {
        assert!(!art.join(f).exists(), "{f} written for a layer that passed");
    }
    let expected = load_layer(
        &art.join("case.depth-expected.exr"),
        Layer::Depth,
        DEFAULT_DEPTH_SCALE,
    )
    .unwrap();
    assert_eq!(expected, golden);
    let diff = sheen::image::Image::load(&art.join("case.depth-diff.png")).unwrap();
    assert!(
        diff.width >= 48 && diff.height > 36,
        "the heatmap and its legend strip below: {}x{}",
        diff.width,
        diff.height
    );
    let junit = std::fs::read_to_string(d.join("j.xml")).unwrap();
    assert!(
        junit.contains("<failure message=\"color pass:") && junit.contains("depth FAIL: max_rel"),
        "{junit}"
    );

    // Bless rewrites the failing layer only.
    let before = std::fs::read(&ids).unwrap();
    let o = sheen(&d, &["test", "suite", "--cpu", "--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        table_line(&o, "case")
            .contains("depth blessed: rewrote suite/case.depth.exr (FAIL: max_rel"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(&ids).unwrap(), before);
    assert_eq!(
        sheen(&d, &["test", "suite", "--cpu"]).status.code(),
        Some(0)
    );

    // A missing layer golden fails the case alone, colour passing.
    let id_golden = load_layer(&ids, Layer::ObjectId, DEFAULT_DEPTH_SCALE).unwrap();
    std::fs::remove_file(&ids).unwrap();
    let o = sheen(&d, &["test", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let line = table_line(&o, "case");
    assert!(
        line.contains("color pass:")
            && line.contains("depth pass")
            && line.contains(
                "object_id FAIL: golden suite/case.object_id.exr is missing (run with --bless to write it)"
            ),
        "{line}"
    );

    // A layer PNG golden is read where no EXR is there.
    std::fs::write(
        suite.join("case.object_id.png"),
        encode_png(&id_golden, DEFAULT_DEPTH_SCALE).unwrap(),
    )
    .unwrap();
    let o = sheen(&d, &["test", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        table_line(&o, "case").contains("object_id pass: ids differ at 0 of 1728 px"),
        "{}",
        text(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_layer_table_for_a_layer_not_asked_for_is_an_error_naming_it() {
    let d = tempdir("unasked");
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    let scene = SCENE.replace("[test.layers.depth]", "[test.layers.normal]");
    std::fs::write(suite.join("case.toml"), scene).unwrap();
    let o = sheen(&d, &["test", "suite", "--cpu", "--bless"]);
    assert_ne!(o.status.code(), Some(0), "{}", text(&o));
    let line = table_line(&o, "case");
    assert!(
        line.contains("ERROR")
            && line.contains("test.layers.normal: output.layers does not ask for normal"),
        "{line}"
    );
    assert!(
        !suite.join("case.png").exists(),
        "an invalid case wrote a golden"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
