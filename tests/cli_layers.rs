//! Output layers on the command line: the files `render --layers` writes, their names and
//! values, `compare --layer`, and bad input refused before any file is written.
//!
//! Scenes here are one unit sphere at the origin, seen by the default camera at z = 5 over
//! an odd number of pixels, so that the centre pixel looks straight at the sphere's nearest
//! point: depth and distance 4, normal +z, object and material 1. The analytic backend
//! gives those exactly; the CPU reference's 64-segment sphere within 0.002.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const W: u32 = 65;
const H: u32 = 49;
const CX: u32 = W / 2;
const CY: u32 = H / 2;

fn sheen(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .current_dir(dir)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the sheen binary runs")
}

/// A fresh folder holding `sphere.toml` (a unit sphere at `z`).
fn tempdir(name: &str, z: f64) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-cli-layers-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("sphere.toml"),
        format!(
            "[output]\nwidth = {W}\nheight = {H}\n\n[[light]]\ntype = \"point\"\n\
             position = [2.0, 3.0, 4.0]\n\n[[object]]\nmesh = \"sphere\"\nname = \"ball\"\n\
             subdivisions = 64\ntranslate = [0.0, 0.0, {z}]\n"
        ),
    )
    .unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The one line sheen prints for an error, after checking the exit status.
fn fails(o: &Output, status: i32) -> String {
    assert_eq!(o.status.code(), Some(status), "{}", stderr(o));
    let lines: Vec<&str> = std::str::from_utf8(&o.stderr)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .collect();
    assert_eq!(lines.len(), 1, "one error line expected: {}", stderr(o));
    lines[0].to_string()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The files in `d` other than the scene.
fn outputs(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "sphere.toml")
        .collect();
    v.sort();
    v
}

/// Every channel of an EXR by name, as f64 (ids converted exactly), and the channel types.
fn exr_channels(path: &Path) -> Vec<(String, Vec<f64>, bool)> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap();
    assert_eq!(
        (
            image.layer_data.size.width(),
            image.layer_data.size.height()
        ),
        (W as usize, H as usize)
    );
    image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| {
            let is_uint = matches!(c.sample_data, FlatSamples::U32(_));
            let v = match &c.sample_data {
                FlatSamples::U32(v) => v.iter().map(|&x| f64::from(x)).collect(),
                s => s.values_as_f32().map(f64::from).collect(),
            };
            (c.name.to_string(), v, is_uint)
        })
        .collect()
}

fn channel<'a>(chs: &'a [(String, Vec<f64>, bool)], name: &str) -> &'a [f64] {
    &chs.iter()
        .find(|c| c.0 == name)
        .unwrap_or_else(|| panic!("no {name} channel"))
        .1
}

fn at(v: &[f64], x: u32, y: u32) -> f64 {
    v[(y * W + x) as usize]
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn an_exr_holds_colour_and_every_layer_with_standard_channels() {
    for (backend, tol) in [("analytic", 1e-4), ("cpu", 2e-3)] {
        let d = tempdir(&format!("exr-{backend}"), 0.0);
        ok(&sheen(
            &d,
            &[
                "render",
                "sphere.toml",
                "--backend",
                backend,
                "--layers",
                "depth,distance,normal,position,object_id,material_id",
                "-o",
                "out.exr",
            ],
        ));
        assert_eq!(outputs(&d), ["out.exr"], "{backend}: one file");
        let chs = exr_channels(&d.join("out.exr"));
        let mut names: Vec<&str> = chs.iter().map(|c| c.0.as_str()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "A",
                "B",
                "G",
                "N.X",
                "N.Y",
                "N.Z",
                "P.X",
                "P.Y",
                "P.Z",
                "R",
                "Z",
                "distance",
                "material_id",
                "object_id"
            ]
        );
        for (name, _, uint) in &chs {
            assert_eq!(
                *uint,
                name.ends_with("_id"),
                "{name}: ids are UINT, values float"
            );
        }
        let c = |name: &str| at(channel(&chs, name), CX, CY);
        assert!(near(c("Z"), 4.0, tol), "{backend}: depth {}", c("Z"));
        assert!(
            near(c("distance"), 4.0, tol),
            "{backend}: distance {}",
            c("distance")
        );
        assert!(
            near(c("N.Z"), 1.0, tol) && near(c("N.X"), 0.0, 0.05),
            "{backend}: normal"
        );
        assert!(
            near(c("P.Z"), 1.0, tol),
            "{backend}: position z {}",
            c("P.Z")
        );
        assert_eq!((c("object_id"), c("material_id")), (1.0, 1.0), "{backend}");
        assert_eq!(c("A"), 1.0);
        // Row 0 is the top: the sphere's top edge is nearer the eye's axis than its
        // silhouette, so depth above the centre grows towards the top; the corner is
        // background.
        let z = channel(&chs, "Z");
        assert!(
            at(z, CX, CY - 5) > at(z, CX, CY),
            "{backend}: depth grows off-centre"
        );
        assert_eq!(at(z, 0, 0), f64::INFINITY, "{backend}: background depth");
        assert_eq!(at(channel(&chs, "object_id"), 0, 0), 0.0);
        assert_eq!(at(channel(&chs, "N.Z"), 0, 0), 0.0);
        // Layers lie on colour's pixels: an id exactly where colour has coverage.
        let (alpha, ids) = (channel(&chs, "A"), channel(&chs, "object_id"));
        for (i, (a, id)) in alpha.iter().zip(ids).enumerate() {
            assert_eq!(
                *a > 0.0,
                *id == 1.0,
                "{backend}: pixel {i}: alpha {a}, id {id}"
            );
        }
        // Colour compare still reads a layered EXR.
        ok(&sheen(
            &d,
            &["compare", "out.exr", "out.exr", "--max-abs", "0"],
        ));
        std::fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn a_png_render_writes_each_layer_beside_it() {
    let d = tempdir("png", 0.0);
    ok(&sheen(
        &d,
        &[
            "render",
            "sphere.toml",
            "--backend",
            "analytic",
            "--layers",
            "depth,normal,object_id",
            "-o",
            "out.png",
            "--report",
            "r.json",
        ],
    ));
    assert_eq!(
        outputs(&d),
        [
            "out.depth.png",
            "out.normal.png",
            "out.object_id.png",
            "out.png",
            "r.json"
        ]
    );
    let depth = image::open(d.join("out.depth.png")).unwrap();
    let image::DynamicImage::ImageLuma16(depth) = depth else {
        panic!("depth is 16-bit grey");
    };
    // Millimetres by default: the sphere's nearest point is 4 units (4000 counts) away.
    assert_eq!(depth.get_pixel(CX, CY).0, [4000]);
    assert_eq!(depth.get_pixel(0, 0).0, [0], "background is 0");
    let normal = image::open(d.join("out.normal.png")).unwrap();
    let image::DynamicImage::ImageRgb8(normal) = normal else {
        panic!("normals are 8-bit RGB");
    };
    assert_eq!(normal.get_pixel(CX, CY).0, [128, 128, 255]);
    assert_eq!(normal.get_pixel(0, 0).0, [0, 0, 0]);
    let ids = image::open(d.join("out.object_id.png"))
        .unwrap()
        .into_luma16();
    assert_eq!((ids.get_pixel(CX, CY).0, ids.get_pixel(0, 0).0), ([1], [0]));

    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("r.json")).unwrap()).unwrap();
    assert_eq!(
        report["layers"],
        serde_json::json!(["depth", "normal", "object_id"])
    );
    assert_eq!(report["ids"]["objects"][0]["id"], 1);
    assert_eq!(report["ids"]["objects"][0]["name"], "ball");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn layer_out_names_a_file_adds_its_layer_and_depth_scale_sets_the_counts() {
    let d = tempdir("layer-out", 0.0);
    ok(&sheen(
        &d,
        &[
            "render",
            "sphere.toml",
            "--backend",
            "analytic",
            "--layers",
            "depth",
            "--layer-out",
            "distance=dist.exr",
            "--layer-out",
            "material_id=mat.png",
            "--depth-scale",
            "100",
            "-o",
            "out.png",
        ],
    ));
    assert_eq!(
        outputs(&d),
        ["dist.exr", "mat.png", "out.depth.png", "out.png"]
    );
    let depth = image::open(d.join("out.depth.png")).unwrap().into_luma16();
    assert_eq!(depth.get_pixel(CX, CY).0, [400], "100 counts per unit");
    // A per-layer EXR holds that layer's channels only.
    let chs = exr_channels(&d.join("dist.exr"));
    assert_eq!(chs.len(), 1);
    assert!(near(at(channel(&chs, "distance"), CX, CY), 4.0, 1e-4));
    let mat = image::open(d.join("mat.png")).unwrap().into_luma16();
    assert_eq!(mat.get_pixel(CX, CY).0, [1]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn compare_layer_measures_depth_and_ids_and_fails_on_a_threshold() {
    let d = tempdir("compare", 0.0);
    let far = tempdir("compare-far", -0.5);
    for (dir, out) in [(&d, "a.exr"), (&far, "b.exr")] {
        ok(&sheen(
            dir,
            &[
                "render",
                "sphere.toml",
                "--backend",
                "analytic",
                "--layers",
                "depth,object_id",
                "-o",
                out,
            ],
        ));
    }
    std::fs::copy(far.join("b.exr"), d.join("b.exr")).unwrap();
    // Against itself: exact.
    let o = sheen(
        &d,
        &[
            "compare",
            "a.exr",
            "a.exr",
            "--layer",
            "depth",
            "--max-abs",
            "0",
        ],
    );
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("depth vs a.exr: max_abs 0.000000"), "{out}");
    // The sphere moved 0.5 away: depth differs by 0.5 at the centre, and its smaller
    // silhouette leaves pixels background in one only.
    let o = sheen(
        &d,
        &[
            "compare",
            "a.exr",
            "b.exr",
            "--layer",
            "depth",
            "--max-abs",
            "0.1",
            "--max-mismatch",
            "100000",
            "--report",
            "c.json",
        ],
    );
    let line = fails(&o, 1);
    assert!(line.contains("depth") && line.contains("max_abs"), "{line}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("c.json")).unwrap()).unwrap();
    let max_abs = report["layer"]["values"]["max_abs"].as_f64().unwrap();
    assert!(max_abs >= 0.5 - 1e-4, "{report}");
    assert!(
        report["layer"]["mismatch"].as_u64().unwrap() > 0,
        "{report}"
    );
    assert_eq!(report["verdict"]["pass"], false);
    // Ids: the pixels the smaller sphere leaves are counted.
    let o = sheen(&d, &["compare", "a.exr", "b.exr", "--layer", "object_id"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("ids differ at"));
    let line = fails(
        &sheen(
            &d,
            &[
                "compare",
                "a.exr",
                "b.exr",
                "--layer",
                "object_id",
                "--max-mismatch",
                "0",
            ],
        ),
        1,
    );
    assert!(line.contains("ids differ at"), "{line}");
    ok(&sheen(
        &d,
        &[
            "compare",
            "a.exr",
            "b.exr",
            "--layer",
            "object_id",
            "--max-mismatch",
            "100000",
        ],
    ));
    // A value limit on ids is a usage error (compare's exit status 2).
    let line = fails(
        &sheen(
            &d,
            &[
                "compare",
                "a.exr",
                "b.exr",
                "--layer",
                "object_id",
                "--max-abs",
                "0",
            ],
        ),
        2,
    );
    assert!(line.contains("--max-mismatch"), "{line}");
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::remove_dir_all(&far).unwrap();
}

#[test]
fn compare_layer_reads_layer_pngs() {
    let d = tempdir("compare-png", 0.0);
    for backend in ["analytic", "cpu"] {
        ok(&sheen(
            &d,
            &[
                "render",
                "sphere.toml",
                "--backend",
                backend,
                "--layers",
                "depth",
                "-o",
                &format!("{backend}.png"),
            ],
        ));
    }
    // Millimetre counts: the tessellated sphere is within a few millimetres of the true one.
    let o = sheen(
        &d,
        &[
            "compare",
            "cpu.depth.png",
            "analytic.depth.png",
            "--layer",
            "depth",
            "--max-rmse",
            "0.01",
            "--max-mismatch",
            "200",
        ],
    );
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("pass"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_layer_input_is_one_line_and_writes_nothing() {
    let d = tempdir("bad", 0.0);
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "sphere.toml", "--backend", "analytic"];
        args.extend_from_slice(extra);
        sheen(&d, &args)
    };
    for (args, needle) in [
        (
            vec!["--layers", "depth,nromal", "-o", "o.png"],
            "\"nromal\"",
        ),
        (vec!["--layer-out", "depth", "-o", "o.png"], "LAYER=PATH"),
        (
            vec!["--layer-out", "dpeth=d.png", "-o", "o.png"],
            "\"dpeth\"",
        ),
        (
            vec!["--layers", "depth,position", "-o", "o.png"],
            "o.position.png",
        ),
        (
            vec!["--layer-out", "position=p.png", "-o", "o.exr"],
            "p.png",
        ),
        (vec!["--layer-out", "depth=d.tiff", "-o", "o.png"], "d.tiff"),
        (
            vec!["--layer-out", "depth=nowhere/d.png", "-o", "o.png"],
            "nowhere/d.png",
        ),
        (vec!["--layer-out", "depth=o.png", "-o", "o.png"], "o.png"),
        (
            vec!["--layers", "depth", "--depth-scale", "0", "-o", "o.png"],
            "--depth-scale",
        ),
        (
            vec!["--layers", "depth", "--shard", "1/2", "-o", "o.png"],
            "--shard",
        ),
        (
            vec!["--layers", "position", "--frames", "0..2", "-o", "o-#.png"],
            "no [animation]",
        ),
    ] {
        let line = fails(&render(&args), 1);
        assert!(line.contains(needle), "{args:?}: {line}");
        assert!(outputs(&d).is_empty(), "{args:?} wrote {:?}", outputs(&d));
    }
    // A compared layer the file does not hold names the file and the channel.
    ok(&render(&["--layers", "depth", "-o", "z.exr"]));
    let line = fails(
        &sheen(&d, &["compare", "z.exr", "z.exr", "--layer", "normal"]),
        2,
    );
    assert!(line.contains("z.exr") && line.contains("N.X"), "{line}");
    let line = fails(
        &sheen(&d, &["compare", "z.exr", "z.exr", "--layer", "depht"]),
        2,
    );
    assert!(line.contains("\"depht\""), "{line}");
    let line = fails(
        &sheen(
            &d,
            &[
                "compare", "z.exr", "z.exr", "--layer", "depth", "--diff", "h.png",
            ],
        ),
        2,
    );
    assert!(line.contains("--diff"), "{line}");
    assert_eq!(outputs(&d), ["z.exr"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn frames_write_every_layer_of_every_frame_beside_it() {
    let d = tempdir("frames", 0.0);
    let mut text = std::fs::read_to_string(d.join("sphere.toml")).unwrap();
    text += "\n[animation]\nframes = 3\n[[animation.key]]\nframe = 0\nposition = [0.0, 0.0, 5.0]\n\
             [[animation.key]]\nframe = 2\nposition = [0.0, 0.0, 3.0]\n";
    std::fs::write(d.join("sphere.toml"), text).unwrap();
    // On the GPU, through the frames-in-flight path; --layer-out is a pattern too.
    ok(&sheen(
        &d,
        &[
            "render",
            "sphere.toml",
            "--frames",
            "0..3",
            "--layers",
            "depth",
            "--layer-out",
            "object_id=ids-#.png",
            "-o",
            "f-#.png",
        ],
    ));
    let mut expected: Vec<String> = (0..3)
        .flat_map(|k| {
            [
                format!("f-{k}.png"),
                format!("f-{k}.depth.png"),
                format!("ids-{k}.png"),
            ]
        })
        .collect();
    expected.sort();
    assert_eq!(outputs(&d), expected);
    // The camera moves from z = 5 to z = 3: the sphere's nearest point from 4 to 2 units.
    for (k, want) in [(0, 4000.0), (2, 2000.0)] {
        let depth = image::open(d.join(format!("f-{k}.depth.png")))
            .unwrap()
            .into_luma16();
        let got = f64::from(depth.get_pixel(CX, CY).0[0]);
        assert!(
            near(got, want, 3.0),
            "frame {k}: {got} counts, expected {want}"
        );
        let ids = image::open(d.join(format!("ids-{k}.png")))
            .unwrap()
            .into_luma16();
        assert_eq!((ids.get_pixel(CX, CY).0, ids.get_pixel(0, 0).0), ([1], [0]));
    }
    std::fs::remove_dir_all(&d).unwrap();
}
