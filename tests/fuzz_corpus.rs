//! The fuzzers' corpora (`fuzz/corpus/`, minimised) replayed under plain `cargo test`: every
//! input the fuzzers kept for new coverage parses to a value or an error naming its source,
//! never a panic, with the fuzz targets' own checks. Crashes the fuzzers found are kept in
//! `fuzz/regressions/` and replayed the same way.

use sheen::scene::{parse_obj, NormalSource};
use std::path::{Path, PathBuf};

fn files(sub: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for dir in [
        root.join("corpus").join(sub),
        root.join("regressions").join(sub),
    ] {
        if let Ok(entries) = std::fs::read_dir(&dir) {
            out.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    out.sort();
    out
}

#[test]
fn scene_corpus_parses_or_fails_cleanly() {
    let inputs = files("scene_toml");
    assert!(inputs.len() >= 5, "the scene corpus is missing");
    for path in inputs {
        let bytes = std::fs::read(&path).unwrap();
        let Ok(text) = std::str::from_utf8(&bytes) else {
            continue;
        };
        if let Err(e) = sheen::Scene::from_toml(text, Some(Path::new("fuzz.toml"))) {
            let msg = e.to_string();
            assert!(
                msg.starts_with("fuzz.toml") && !msg.contains('\n'),
                "{}: {msg:?}",
                path.display()
            );
        }
    }
}

#[test]
fn obj_corpus_loads_or_fails_cleanly() {
    let inputs = files("obj");
    assert!(inputs.len() >= 2, "the OBJ corpus is missing");
    for path in inputs {
        let bytes = std::fs::read(&path).unwrap();
        match parse_obj(&mut bytes.as_slice(), Path::new("fuzz.obj")) {
            Ok(mesh) => {
                assert!(mesh.positions.iter().all(|p| p.is_finite()));
                let r = mesh.resolve(NormalSource::Average);
                let n = r.positions.len() as u32;
                assert!(r.triangles.iter().flatten().all(|&i| i < n));
                assert!(r
                    .normals
                    .iter()
                    .all(|v| v.length() == 0.0 || (v.length() - 1.0).abs() < 1e-9));
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.starts_with("fuzz.obj:"), "{}: {msg:?}", path.display());
            }
        }
    }
}

#[test]
fn ply_corpus_loads_or_fails_cleanly() {
    let inputs = files("ply");
    assert!(inputs.len() >= 5, "the PLY corpus is missing");
    for path in inputs {
        let bytes = std::fs::read(&path).unwrap();
        match sheen::scene::parse_ply(&mut bytes.as_slice(), Path::new("fuzz.ply")) {
            Ok(mesh) => {
                assert!(mesh.positions.iter().all(|p| p.is_finite()));
                let np = mesh.positions.len() as u32;
                assert!(mesh.corners.iter().all(|c| c[0] < np));
                let r = mesh.resolve(NormalSource::Average);
                let n = r.positions.len() as u32;
                assert!(r.triangles.iter().flatten().all(|&i| i < n));
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.starts_with("fuzz.ply") && !msg.contains('\n'),
                    "{}: {msg:?}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn mtl_corpus_maps_or_fails_cleanly() {
    let inputs = files("mtl");
    assert!(inputs.len() >= 3, "the MTL corpus is missing");
    for path in inputs {
        let bytes = std::fs::read(&path).unwrap();
        match sheen::scene::parse_mtl(&mut bytes.as_slice(), Path::new("fuzz.mtl")) {
            Ok(materials) => {
                for m in &materials {
                    for v in [m.ka, m.kd, m.ks].into_iter().flatten() {
                        assert!(v.iter().all(|x| (0.0..=1.0).contains(x)), "{v:?}");
                    }
                }
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.starts_with("fuzz.mtl") && !msg.contains('\n'),
                    "{}: {msg:?}",
                    path.display()
                );
            }
        }
    }
}
