//! The scene parser and validator on arbitrary bytes: any input gives a scene or an error,
//! never a panic, and a scene that parses resolves (camera, lights) to finite numbers.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = sheen::Scene::from_toml(text, None) {
        // Built-in meshes only: an OBJ path would read the file system.
        if scene.objects.iter().all(|o| !o.mesh.ends_with(".obj")) {
            let mut small = scene.clone();
            small.output.width = small.output.width.min(16);
            small.output.height = small.output.height.min(16);
            for o in &mut small.objects {
                o.subdivisions = o.subdivisions.min(8);
            }
            for l in &mut small.lights {
                if let sheen::scene::Light::Rect { samples, .. }
                | sheen::scene::Light::Tube { samples, .. } = l
                {
                    *samples = (*samples).min(16);
                }
            }
            if let Ok(p) = sheen::shading::Prepared::new(&small, None) {
                let img = sheen::cpu::render(&p);
                assert!(img.linear().iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
            }
        }
    }
});
