//! tobj's reading of an OBJ file, converted as sheen converted it before it had a reader of
//! its own, and the comparison of the two readings: shared by `tests/obj_reader.rs` and the
//! `obj` fuzz target (`fuzz/fuzz_targets/obj.rs`), which panics where they part.
//!
//! The two differ by design in four ways (docs/robustness.md), which [`agree`] allows or
//! [`reference`] undoes: sheen skips a byte-order mark at the start of the file (tobj lost
//! the first line to it); it refuses a non-finite or out-of-range vertex or normal even
//! where no face uses it (naming its line), and a `usemtl` without a name however its line
//! begins (tobj took ` usemtl` as the name "usemtl"); and it does not refuse a face whose
//! vertices have no colour while others do (sheen never reads colours).

use glam::DVec3;
use sheen::scene::{parse_obj, Mesh};
use std::path::Path;

/// A corner without a normal, as `Mesh` marks it.
const NO_NORMAL: u32 = u32::MAX;

/// tobj's reading, converted as sheen converted it, `mtllib` and `usemtl` lines taken out.
pub fn reference(text: &[u8]) -> Result<Mesh, String> {
    // sheen skips a leading byte-order mark; tobj read it into the first line's keyword.
    let text = text.strip_prefix(b"\xef\xbb\xbf").unwrap_or(text);
    let text = std::str::from_utf8(text).map_err(|e| e.to_string())?;
    let kept: String = text
        .split_inclusive('\n')
        .map(|line| {
            let mut words = line.split_whitespace();
            match words.next() {
                Some("mtllib") => "\n",
                Some("usemtl") if words.next().is_some() => "\n",
                _ => line,
            }
        })
        .collect();
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut kept.as_bytes(), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("tobj: {e}"))?;
    let mut mesh = Mesh::default();
    let mut any_without_normals = false;
    // tobj ends a model at the end of the file even when it has no faces; sheen's
    // conversion counted such a model as one without normals and dropped every normal of
    // the file (a trailing `g` line did it). The reader fixed that, so here it is skipped.
    let has_faces =
        |m: &&tobj::Model| !m.mesh.indices.is_empty() || !m.mesh.face_arities.is_empty();
    for model in models.iter().filter(has_faces) {
        let m = &model.mesh;
        let base_p = mesh.positions.len() as u32;
        let base_n = mesh.normals.len() as u32;
        for p in m.positions.chunks_exact(3) {
            let v = DVec3::new(p[0], p[1], p[2]);
            if !v.is_finite() || v.abs().max_element() > 1e15 {
                return Err("position".into());
            }
            mesh.positions.push(v);
        }
        for n in m.normals.chunks_exact(3) {
            let v = DVec3::new(n[0], n[1], n[2]);
            if !v.is_finite() {
                return Err("normal".into());
            }
            mesh.normals.push(v);
        }
        let has_normals = m.normal_indices.len() == m.indices.len();
        any_without_normals |= !has_normals;
        let arities = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.clone()
        };
        let mut at = 0usize;
        for &n in &arities {
            if n < 3 {
                return Err("short face".into());
            }
            for k in at..at + n as usize {
                let nrm = if has_normals {
                    base_n + m.normal_indices[k]
                } else {
                    NO_NORMAL
                };
                mesh.corners.push([base_p + m.indices[k], nrm]);
            }
            mesh.arities.push(n);
            at += n as usize;
        }
    }
    if mesh.arities.is_empty() {
        return Err("no faces".into());
    }
    if any_without_normals {
        for c in &mut mesh.corners {
            c[1] = NO_NORMAL;
        }
    }
    Ok(mesh)
}

/// Compares the two readings of `text`, panicking where they part; returns whether sheen
/// read it.
pub fn agree(name: &str, text: &[u8]) -> bool {
    let ours = parse_obj(&mut &text[..], Path::new("t.obj"));
    let theirs = reference(text);
    match (&ours, &theirs) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a.positions, b.positions, "{name}: positions");
            assert_eq!(a.normals, b.normals, "{name}: normals");
            assert_eq!(a.corners, b.corners, "{name}: corners");
            assert_eq!(a.arities, b.arities, "{name}: arities");
        }
        (Err(e), Err(_)) => {
            let e = e.to_string();
            assert!(e.starts_with("t.obj") && !e.contains('\n'), "{name}: {e}");
        }
        (Err(e), Ok(_)) => {
            let e = e.to_string();
            assert!(
                e.contains("non-finite")
                    || e.contains("beyond ±")
                    || e.contains("names no material"),
                "{name}: sheen refuses what tobj reads: {e}"
            );
        }
        (Ok(_), Err(e)) => assert!(
            e.contains("color"),
            "{name}: sheen reads what tobj refuses: {e}"
        ),
    }
    ours.is_ok()
}
