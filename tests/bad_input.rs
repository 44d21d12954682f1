//! Every kind of bad input through the real binary: one `sheen: ` line naming
//! what is at fault, exit status 1, no panic, and an existing output file left byte-identical.
//! (tests/cli.rs has the first cases; these are the rest. Its helpers are repeated here, small,
//! so the two files can change independently.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PRECIOUS: &[u8] = b"precious bytes, not an image";

fn run(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sheen"));
    // The pipeline cache goes to the test's folder, so a warning about the user's cache
    // cannot add a line. An empty value removes the variable.
    c.args(args)
        .current_dir(dir)
        .env("SHEEN_VALIDATE", "1")
        .env("SHEEN_CACHE_DIR", dir)
        .env("NODEVICE_SELECT", "1");
    for (k, v) in env {
        if v.is_empty() {
            c.env_remove(k);
        } else {
            c.env(k, v);
        }
    }
    c.output().expect("the sheen binary runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts the failure contract and returns the error line.
fn fails(o: &Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{what}: {stderr}");
    assert!(
        !stderr.contains("panicked"),
        "{what} panicked instead of failing: {stderr}"
    );
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .collect();
    assert_eq!(lines.len(), 1, "{what}: one error line expected: {stderr}");
    lines[0].to_string()
}

/// Renders `scene` (a file in `dir`) over an existing `out.png` and checks it failed cleanly
/// with every needle in its message and the output untouched.
fn check_scene(dir: &Path, scene: &str, needles: &[&str]) {
    std::fs::write(dir.join("out.png"), PRECIOUS).unwrap();
    let o = run(dir, &["render", scene, "-o", "out.png"], &[]);
    let line = fails(&o, scene);
    for n in needles {
        assert!(line.contains(n), "{scene}: {line:?} lacks {n:?}");
    }
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        PRECIOUS,
        "{scene} touched the output"
    );
}

fn no_temporary_files(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn bad_scene_values_name_key_and_value() {
    let d = tempdir("scene");
    let obj = "[[object]]\nmesh = \"sphere\"\n";
    let cases: &[(&str, String, &[&str])] = &[
        ("nomesh.toml", "[[object]]\nshading = \"flat\"\n".into(), &["nomesh.toml", "mesh"]),
        ("nan.toml", "[ambient]\nintensity = [nan, 0.0, 0.0]\n".into(), &["ambient.intensity", "NaN"]),
        ("inf.toml", "[camera]\nposition = [inf, 0.0, 5.0]\n".into(), &["camera.position", "inf"]),
        ("near0.toml", "[camera]\nnear = 0.0\n".into(), &["camera.near", "0"]),
        ("nearneg.toml", "[camera]\nnear = -1.0\n".into(), &["camera.near", "-1"]),
        ("nearfar.toml", "[camera]\nnear = 10.0\nfar = 10.0\n".into(), &["camera.far", "10"]),
        ("tinynear.toml", "[camera]\nnear = 1e-40\n".into(), &["camera.near", "underflows"]),
        ("msaa.toml", "[output]\nmsaa = 3\n".into(), &["output.msaa", "3"]),
        ("width0.toml", "[output]\nwidth = 0\n".into(), &["output.width", "0"]),
        ("width.toml", "[output]\nwidth = 16385\n".into(), &["output.width", "16385", "16384"]),
        ("negwidth.toml", "[output]\nwidth = -4\n".into(), &["negwidth.toml:2:", "-4"]),
        ("shiny.toml", format!("{obj}[object.material]\nshininess = -2.0\n"), &["object[0].material.shininess", "-2"]),
        ("ks.toml", format!("{obj}[object.material]\nks = [0.5, -0.1, 0.5]\n"), &["object[0].material.ks"]),
        ("ka.toml", format!("{obj}[object.material]\nka = [0.5, 0.1, 1.01]\n"), &["object[0].material.ka", "1.01"]),
        ("att.toml", "[[light]]\ntype = \"point\"\nattenuation = [0.0, 0.0, 0.0]\n".into(), &["light[0].attenuation"]),
        ("negatt.toml", "[[light]]\ntype = \"point\"\nattenuation = [1.0, -1.0, 0.0]\n".into(), &["light[0].attenuation", "negative"]),
        ("bigint.toml", "[[light]]\ntype = \"point\"\nintensity = [1e39, 1.0, 1.0]\n".into(), &["light[0].intensity", "f32"]),
        ("far.toml", format!("{obj}translate = [1e16, 0.0, 0.0]\n"), &["object[0].translate", "1e15"]),
        ("shading.toml", format!("{obj}shading = \"toon\"\n"), &["shading.toml:3:", "toon"]),
        ("normals.toml", format!("{obj}normals = \"smooth\"\n"), &["normals.toml:3:", "smooth"]),
        ("spec.toml", format!("{obj}[object.material]\nspecular = \"cook\"\n"), &["spec.toml:4:", "cook"]),
        ("proj.toml", "[camera]\nprojection = \"fisheye\"\n".into(), &["proj.toml:2:", "fisheye"]),
        ("upzero.toml", "[camera]\nup = [0.0, 0.0, 0.0]\n".into(), &["camera.up"]),
        ("upview.toml", "[camera]\nposition = [1.0, 2.0, 3.0]\nlook_at = [2.0, 4.0, 6.0]\nup = [-1.0, -2.0, -3.0]\n".into(), &["camera.up", "parallel"]),
        ("fov.toml", "[camera]\nfov_y_degrees = 180.0\n".into(), &["camera.fov_y_degrees", "180"]),
        ("type.toml", "[camera]\nnear = \"close\"\n".into(), &["type.toml:2:", "close"]),
        ("vec.toml", "[camera]\nposition = [1.0, 2.0]\n".into(), &["vec.toml:2:"]),
        ("table.toml", "[[output]]\nwidth = 3\n".into(), &["table.toml:1:"]),
        ("unterminated.toml", "[output\nwidth = 3\n".into(), &["unterminated.toml:1:"]),
        ("string.toml", "[[object]]\nmesh = \"sphere\n".into(), &["string.toml:2:"]),
        ("samples.toml", "[[light]]\ntype = \"tube\"\nsamples = 0\n".into(), &["light[0].samples", "0"]),
    ];
    for (name, text, needles) in cases {
        std::fs::write(d.join(name), text).unwrap();
        check_scene(&d, name, needles);
    }
    // Not text at all.
    std::fs::write(
        d.join("binary.toml"),
        [0x00u8, 0xff, 0xfe, 0x80, 0x0a, 0x7b],
    )
    .unwrap();
    check_scene(&d, "binary.toml", &["binary.toml", "UTF-8"]);
    // A folder where the scene should be.
    std::fs::create_dir_all(d.join("folder.toml")).unwrap();
    check_scene(&d, "folder.toml", &["folder.toml"]);
    no_temporary_files(&d);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_obj_files_name_the_file_and_the_fault() {
    let d = tempdir("obj");
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases: &[(&str, Vec<u8>, &[&str])] = &[
        (
            "garbage.obj",
            (0..4096u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect(),
            &["garbage.obj"],
        ),
        (
            "nan.obj",
            b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
            &["nan.obj:1:", "vertex 1 "],
        ),
        (
            "inf.obj",
            b"v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
            &["inf.obj:2:", "vertex 2 "],
        ),
        (
            "huge.obj",
            b"v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
            &["huge.obj:2:", "vertex 2 "],
        ),
        (
            "index.obj",
            format!("{tri}f 1 2 4\n").into_bytes(),
            &["index.obj", "vertex 4 beyond the 3"],
        ),
        (
            "zero.obj",
            format!("{tri}f 0 1 2\n").into_bytes(),
            &["zero.obj:4:", "\"0\""],
        ),
        (
            "negative.obj",
            format!("{tri}f -1 -2 -9\n").into_bytes(),
            &["negative.obj:4:", "-9"],
        ),
        (
            "normal.obj",
            format!("{tri}vn 0 0 1\nf 1//1 2//1 3//7\n").into_bytes(),
            &["normal.obj", "normal 7 beyond the 1"],
        ),
        (
            "uv.obj",
            format!("{tri}vt 0 0\nf 1/1 2/5 3/1\n").into_bytes(),
            &["uv.obj:5:", "texture index 5"],
        ),
        (
            "two.obj",
            format!("{tri}f 1 2\n").into_bytes(),
            &["two.obj:4:", "3 corners"],
        ),
        (
            "faceless.obj",
            tri.as_bytes().to_vec(),
            &["faceless.obj", "no faces"],
        ),
        ("empty.obj", Vec::new(), &["empty.obj", "no faces"]),
    ];
    for (name, bytes, needles) in cases {
        std::fs::write(d.join(name), bytes).unwrap();
        let scene = format!("{name}.toml");
        std::fs::write(d.join(&scene), format!("[[object]]\nmesh = \"{name}\"\n")).unwrap();
        check_scene(&d, &scene, needles);
    }
    // Missing, and a folder named like an OBJ file.
    std::fs::write(d.join("missing.toml"), "[[object]]\nmesh = \"gone.obj\"\n").unwrap();
    check_scene(&d, "missing.toml", &["gone.obj"]);
    std::fs::create_dir_all(d.join("dir.obj")).unwrap();
    std::fs::write(d.join("dir.toml"), "[[object]]\nmesh = \"dir.obj\"\n").unwrap();
    check_scene(&d, "dir.toml", &["dir.obj"]);
    // An enormous file (sparse: no disk used) is refused by size before anything is read.
    let f = std::fs::File::create(d.join("enormous.obj")).unwrap();
    f.set_len(600 << 20).unwrap();
    std::fs::write(
        d.join("enormous.toml"),
        "[[object]]\nmesh = \"enormous.obj\"\n",
    )
    .unwrap();
    check_scene(&d, "enormous.toml", &["enormous.obj", "512 MiB"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn unwritable_outputs_fail_cleanly_and_leave_files_alone() {
    let d = tempdir("out");
    std::fs::write(d.join("out.png"), PRECIOUS).unwrap();
    std::fs::write(d.join("plain.txt"), b"a regular file").unwrap();
    let small = ["--width", "64", "--height", "64"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["render"];
        v.extend_from_slice(extra);
        v.extend_from_slice(&small);
        v
    };
    // A folder that does not exist, and a path through a regular file ("not a directory").
    for (args, needle) in [
        (with(&["-o", "nowhere/x.png"]), "nowhere/x.png"),
        (with(&["-o", "plain.txt/x.png"]), "plain.txt/x.png"),
        (
            with(&["-o", "out.png", "--report", "plain.txt/r.json"]),
            "plain.txt/r.json",
        ),
        (
            with(&["-o", "out.png", "--report", "nowhere/r.json"]),
            "nowhere/r.json",
        ),
        (with(&["-o", "out.tiff"]), "out.tiff"),
    ] {
        let line = fails(&run(&d, &args, &[]), needle);
        assert!(line.contains(needle), "{line}");
    }
    // The output is a folder: the rename fails, the folder is untouched.
    std::fs::create_dir_all(d.join("taken.png")).unwrap();
    let line = fails(&run(&d, &with(&["-o", "taken.png"]), &[]), "folder");
    assert!(line.contains("taken.png"), "{line}");
    assert!(d.join("taken.png").is_dir());
    // A full disk, simulated by a 4 KiB file-size limit (SIGXFSZ ignored, so write() fails
    // with EFBIG as it would with ENOSPC): the PNG is larger than that.
    let o = Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 8; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_sheen"))
        .args([
            "render",
            "-o",
            "out.png",
            "--width",
            "320",
            "--height",
            "240",
            "--no-cache",
        ])
        .current_dir(&d)
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("sh runs");
    let line = fails(&o, "full disk");
    assert!(
        line.contains("out.png") && line.contains("too large"),
        "{line}"
    );
    assert_eq!(std::fs::read(d.join("out.png")).unwrap(), PRECIOUS);
    no_temporary_files(&d);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn no_vulkan_driver_says_what_to_install() {
    let d = tempdir("novk");
    std::fs::write(d.join("out.png"), PRECIOUS).unwrap();
    // With and without validation: the messenger takes validation messages only, so the
    // loader's own complaint about the missing driver adds no line before the error.
    for env in [
        [
            ("VK_ICD_FILENAMES", "/nonexistent.json"),
            ("VK_DRIVER_FILES", "/nonexistent.json"),
            ("SHEEN_VALIDATE", "1"),
        ],
        [
            ("VK_ICD_FILENAMES", "/nonexistent.json"),
            ("VK_DRIVER_FILES", "/nonexistent.json"),
            ("SHEEN_VALIDATE", ""),
        ],
        [
            ("VK_ICD_FILENAMES", ""),
            ("VK_DRIVER_FILES", "/dev/null"),
            ("SHEEN_VALIDATE", ""),
        ],
    ] {
        let o = run(&d, &["render", "-o", "out.png"], &env);
        let line = fails(&o, "no driver");
        assert!(line.contains("mesa-vulkan-drivers"), "{line}");
        assert_eq!(std::fs::read(d.join("out.png")).unwrap(), PRECIOUS);
        // `devices` says the same.
        let line = fails(&run(&d, &["devices"], &env), "devices without a driver");
        assert!(line.contains("mesa-vulkan-drivers"), "{line}");
    }
    // The CPU reference needs no driver at all.
    let o = run(
        &d,
        &[
            "render",
            "--backend",
            "cpu",
            "-o",
            "cpu.png",
            "--width",
            "32",
            "--height",
            "32",
        ],
        &[
            ("VK_ICD_FILENAMES", "/nonexistent.json"),
            ("VK_DRIVER_FILES", "/nonexistent.json"),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_mtl_and_ply_files_name_the_file_and_the_fault() {
    let d = tempdir("assets");
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
    let ply_head = |format: &str, vertices: &str, faces: &str| {
        format!(
            "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n\
             property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
        )
    };
    let ascii = |vertices: &str, faces: &str, body: &str| {
        format!("{}{body}", ply_head("ascii", vertices, faces)).into_bytes()
    };
    let good_body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let mut binary = ply_head("binary_little_endian", "3", "1").into_bytes();
    for v in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            binary.extend(c.to_le_bytes());
        }
    }
    binary.push(3);
    for i in [0i32, 1, 2] {
        binary.extend(i.to_le_bytes());
    }
    let files: &[(&str, Vec<u8>)] = &[
        (
            "m.obj",
            format!("mtllib m.mtl\n{quad}usemtl red\nf 1 2 3 4\n").into_bytes(),
        ),
        (
            "gone.obj",
            format!("mtllib gone.mtl\n{quad}usemtl red\nf 1 2 3 4\n").into_bytes(),
        ),
        (
            "other.obj",
            format!("mtllib m.mtl\n{quad}usemtl blue\nf 1 2 3 4\n").into_bytes(),
        ),
        ("m.mtl", b"newmtl red\nKd 1 0 0\n".to_vec()),
        (
            "nan.obj",
            format!("mtllib nan.mtl\n{quad}usemtl red\nf 1 2 3 4\n").into_bytes(),
        ),
        ("nan.mtl", b"newmtl red\nKd nan 0 0\n".to_vec()),
        (
            "two.obj",
            format!("mtllib two.mtl\n{quad}usemtl red\nf 1 2 3 4\n").into_bytes(),
        ),
        ("two.mtl", b"newmtl red\nKa 0 0 0\nKd 0.5 0.5\n".to_vec()),
        ("ok.ply", ascii("3", "1", good_body)),
        ("truncated.ply", binary[..binary.len() - 3].to_vec()),
        ("more.ply", ascii("3", "2", good_body)),
        (
            "fewer.ply",
            ascii("3", "1", &format!("{good_body}3 0 1 2\n")),
        ),
        (
            "nan.ply",
            ascii("3", "1", "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
        ),
        (
            "range.ply",
            ascii("3", "1", "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
        ),
        ("short.ply", ascii("3", "1", "0 0 0\n1 0\n0 1 0\n3 0 1 2\n")),
        ("lies.ply", ascii("3000000", "1", good_body)),
        ("notply.ply", b"PLY\nformat ascii 1.0\n".to_vec()),
    ];
    for (name, bytes) in files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    let object = |mesh: &str, extra: &str| format!("[[object]]\nmesh = \"{mesh}\"\n{extra}");
    let cases: &[(&str, String, &[&str])] = &[
        (
            "nomtl.toml",
            object("gone.obj", "materials = \"file\"\n"),
            &["gone.obj:1:", "mtllib \"gone.mtl\""],
        ),
        (
            "unknown.toml",
            object("other.obj", "materials = \"file\"\n"),
            &["other.obj:6:", "usemtl \"blue\""],
        ),
        (
            "mtlnan.toml",
            object("nan.obj", ""),
            &["nan.mtl:1:", "material \"red\"", "Kd", "NaN"],
        ),
        (
            "mtltwo.toml",
            object("two.obj", ""),
            &["two.mtl:3:", "Kd has two values"],
        ),
        (
            "plyfile.toml",
            object("ok.ply", "materials = \"file\"\n"),
            &["object[0].materials", "ok.ply"],
        ),
        ("missing.toml", object("missing.ply", ""), &["missing.ply"]),
        (
            "truncated.toml",
            object("truncated.ply", ""),
            &["truncated.ply:", "the file ends"],
        ),
        (
            "more.toml",
            object("more.ply", ""),
            &["more.ply:", "the file ends after 1 of the 2 face"],
        ),
        (
            "fewer.toml",
            object("fewer.ply", ""),
            &["fewer.ply:14:", "more data"],
        ),
        (
            "nanply.toml",
            object("nan.ply", ""),
            &["nan.ply:11:", "vertex 2", "non-finite"],
        ),
        (
            "range.toml",
            object("range.ply", ""),
            &["range.ply:13:", "vertex 3", "beyond the 3 vertices"],
        ),
        (
            "short.toml",
            object("short.ply", ""),
            &["short.ply:11:", "fewer values"],
        ),
        (
            "lies.toml",
            object("lies.ply", ""),
            &["lies.ply:3:", "3000000", "only"],
        ),
        (
            "notply.toml",
            object("notply.ply", ""),
            &["notply.ply:1:", "not a PLY file"],
        ),
    ];
    for (name, text, needles) in cases {
        std::fs::write(d.join(name), text).unwrap();
        check_scene(&d, name, needles);
    }
    no_temporary_files(&d);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A PNG's bytes with an IHDR of `w` x `h` (8-bit RGB) and no pixel data: its header is all a
/// reader sees before it must refuse the size.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc(&body).to_be_bytes());
        out
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    // zlib's stream of no bytes: the decoder reads the size before it runs dry.
    png.extend(chunk(
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    png.extend(chunk(b"IEND", &[]));
    png
}

#[test]
fn bad_textures_name_the_material_and_the_file() {
    let d = tempdir("texture");
    // A real PNG cut in half, an empty one, one too large to decode, and no file at all.
    let whole = {
        let img =
            image::RgbImage::from_fn(64, 64, |x, y| image::Rgb([x as u8 * 4, y as u8 * 4, 99]));
        let mut bytes = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
        bytes
    };
    std::fs::write(d.join("truncated.png"), &whole[..whole.len() / 2]).unwrap();
    std::fs::write(d.join("empty.png"), png_header(0, 0)).unwrap();
    std::fs::write(d.join("huge.png"), png_header(65536, 65536)).unwrap();
    std::fs::write(d.join("garbage.jpg"), PRECIOUS).unwrap();
    for (file, says) in [
        ("truncated.png", "truncated.png"),
        ("empty.png", "empty.png"),
        ("huge.png", "65536"),
        ("garbage.jpg", "garbage.jpg"),
        ("gone.png", "gone.png"),
    ] {
        let scene = format!("{file}.toml");
        std::fs::write(
            d.join(&scene),
            format!("[[object]]\nmesh = \"sphere\"\n[object.material]\nkd_texture = \"{file}\"\n"),
        )
        .unwrap();
        check_scene(&d, &scene, &["object[0].material.kd_texture", says]);
    }
    // A scene's map on a mesh without texture coordinates.
    std::fs::write(d.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        d.join("nouv.toml"),
        "[[object]]\nmesh = \"flat.obj\"\n[object.material]\nkd_texture = \"truncated.png\"\n",
    )
    .unwrap();
    check_scene(
        &d,
        "nouv.toml",
        &["kd_texture", "flat.obj has no texture coordinates"],
    );
    // An MTL map that cannot be read: a warning under "auto" (drawn without it), the error
    // under "file".
    std::fs::write(
        d.join("mapped.obj"),
        "mtllib mapped.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    std::fs::write(
        d.join("mapped.mtl"),
        "newmtl m\nKd 1 1 1\nmap_Kd truncated.png\n",
    )
    .unwrap();
    std::fs::write(
        d.join("strict.toml"),
        "[[object]]\nmesh = \"mapped.obj\"\nmaterials = \"file\"\n",
    )
    .unwrap();
    check_scene(
        &d,
        "strict.toml",
        &["material \"m\": map_Kd", "truncated.png"],
    );
    std::fs::write(d.join("auto.toml"), "[[object]]\nmesh = \"mapped.obj\"\n").unwrap();
    let o = run(&d, &["render", "auto.toml", "-o", "auto.png"], &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning")
            && stderr.contains("map_Kd")
            && stderr.contains("drawn without it"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
