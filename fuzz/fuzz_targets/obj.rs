//! The OBJ loader on arbitrary bytes: a mesh or an error, never a panic, and a mesh that
//! loads has finite positions, in-range indices and resolves to unit or zero normals. It
//! also reads what tobj read, value for value, or refuses what tobj refused, the documented
//! differences aside (`tests/common/obj_reference.rs`, shared with `tests/obj_reader.rs`).
#![no_main]

#[path = "../../tests/common/obj_reference.rs"]
mod obj_reference;

use libfuzzer_sys::fuzz_target;
use sheen::scene::NormalSource;

fuzz_target!(|data: &[u8]| {
    obj_reference::agree("fuzz input", data);
    let mut reader = data;
    if let Ok(mesh) = sheen::scene::parse_obj(&mut reader, std::path::Path::new("fuzz.obj")) {
        assert!(mesh.positions.iter().all(|p| p.is_finite()));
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
});
