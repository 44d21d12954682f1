//! The MTL path on arbitrary bytes: the library read through tobj (with sheen's mending of
//! colour lines) gives materials or an error naming the file, never a panic, and every
//! material it gives maps onto the classic model with values in range.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sheen::scene::{Material, SpecularModel};
use sheen::shading::SurfaceMaterial;

fuzz_target!(|data: &[u8]| {
    let mut reader = data;
    match sheen::scene::parse_mtl(&mut reader, std::path::Path::new("fuzz.mtl")) {
        Ok(materials) => {
            for m in &materials {
                for v in [m.ka, m.kd, m.ks].into_iter().flatten() {
                    assert!(v.iter().all(|x| (0.0..=1.0).contains(x)), "{v:?}");
                }
                assert!(m.shininess.is_none_or(|n| n.is_finite() && n >= 0.0));
                let s = SurfaceMaterial::from_file(m, &Material::default());
                assert_eq!(s.specular, SpecularModel::Phong);
                for v in [s.ka, s.kd, s.ks] {
                    assert!(v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0);
                }
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.mtl") && !msg.contains('\n'), "{msg:?}");
        }
    }
});
