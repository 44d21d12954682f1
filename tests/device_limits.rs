//! A scene whose targets cannot fit the device is refused before anything is allocated,
//! with one line saying what it needs and what the device has.

mod common;

use common::{gpu_renderer, scene};
use sheen::image::Format;

const GIB: f64 = (1u64 << 30) as f64;

#[test]
fn a_scene_too_big_for_the_device_is_refused_before_anything_is_allocated() {
    let r = gpu_renderer();
    let g = r.gpu().expect("the GPU backend");
    let heap = g.device_memory_bytes();
    assert!(heap > 0, "the device reports a device-local heap");
    let msaa = *g.supported_msaa().iter().max().unwrap();
    // Every layer at the largest size and sample count a scene may ask for, by hand: per
    // sample RGBA8 colour (4 bytes), 32-bit depth (4) and the layers (depth 4, distance 4,
    // normal 16, position 16, two ids 4 + 4 = 48); once per pixel the resolves and the
    // readback of colour and layers (52 each).
    let pixels = 16384u64 * 16384;
    let needs = pixels * (u64::from(msaa) * (4 + 4 + 48) + if msaa > 1 { 52 } else { 0 } + 52);
    assert!(
        needs > heap,
        "the device's {heap} bytes hold even this scene: the test needs a smaller device"
    );
    let text = format!(
        "[output]\nwidth = 16384\nheight = 16384\nmsaa = {msaa}\n\
         layers = [\"depth\", \"distance\", \"normal\", \"position\", \"object_id\", \"material_id\"]\n\
         [[light]]\ntype = \"point\"\n\
         [[object]]\nmesh = \"sphere\"\n\
         [[object]]\nmesh = \"torus\"\nscale = [2.0, 2.0, 2.0]\n"
    );
    let before = g.live_objects();
    let e = match r.render(&scene(&text), Format::Png) {
        Ok(_) => panic!("a scene bigger than the device rendered"),
        Err(e) => e.to_string(),
    };
    let expected = format!(
        "16384x16384 with msaa {msaa} and 6 layer(s) needs {:.1} GiB of device memory for its targets (1 frame slot(s)); the device has {:.1} GiB",
        needs as f64 / GIB,
        heap as f64 / GIB
    );
    assert!(e.starts_with(&expected), "{e}\nexpected: {expected}");
    assert!(!e.contains('\n'));
    assert_eq!(g.live_objects(), before, "nothing was allocated for it");
    // The renderer is still good for the next scene.
    let small = text.replace("16384", "16");
    assert!(r.render(&scene(&small), Format::Png).is_ok());
}
