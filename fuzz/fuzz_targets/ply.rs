//! The PLY reader on arbitrary bytes: a mesh or an error naming the file, never a panic, and
//! a mesh that loads has finite positions in range, in-range indices, and resolves to unit or
//! zero normals.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sheen::scene::NormalSource;

fuzz_target!(|data: &[u8]| {
    let mut reader = data;
    match sheen::scene::parse_ply(&mut reader, std::path::Path::new("fuzz.ply")) {
        Ok(mesh) => {
            assert!(mesh
                .positions
                .iter()
                .all(|p| p.is_finite() && p.abs().max_element() <= 1e15));
            let np = mesh.positions.len() as u32;
            assert!(mesh.corners.iter().all(|c| c[0] < np));
            assert!(mesh.arities.iter().all(|&n| n >= 3));
            for source in [NormalSource::Average, NormalSource::Source] {
                if source == NormalSource::Source && !mesh.has_normals() {
                    continue;
                }
                let r = mesh.resolve(source);
                for n in &r.normals {
                    let l = n.length();
                    assert!(l == 0.0 || (l - 1.0).abs() < 1e-9, "normal {n:?}");
                }
                let nv = r.positions.len() as u32;
                assert!(r.triangles.iter().flatten().all(|&i| i < nv));
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.ply") && !msg.contains('\n'), "{msg:?}");
        }
    }
});
