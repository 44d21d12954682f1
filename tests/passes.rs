//! A frame's draws split over several render passes (as on a CPU device, where lavapipe
//! rasterizes one pass while it bins the next) must draw the image one pass draws, bit for
//! bit: the same triangles in the same order, depth and the multisampled image stored by
//! each pass and loaded by the next, and resolved once at the end.

mod common;
use common::*;
use sheen::image::Format;
use sheen::shading::Prepared;
use std::path::PathBuf;

/// Two objects (a sphere of `subdivisions` and the Cornell box's materials), so that
/// pieces cross draws and objects, seen from `eye`.
fn text(shading: &str, msaa: u32, eye: [f64; 3]) -> String {
    let cornell = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cornell_box.obj");
    format!(
        "[output]\nwidth = 96\nheight = 72\nmsaa = {msaa}\n\
         [camera]\nposition = {eye:?}\nlook_at = [0.0, 0.0, 0.0]\n\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\nattenuation = [1.0, 0.0, 0.02]\n\
         [[light]]\ntype = \"directional\"\ndirection = [-1.0, -1.0, -1.0]\n\
         [[object]]\nmesh = \"sphere\"\nsubdivisions = 24\nshading = \"{shading}\"\n\
         [[object]]\nmesh = \"{}\"\nshading = \"{shading}\"\n\
         scale = [0.004, 0.004, 0.004]\ntranslate = [-1.0, -1.0, -1.5]\n",
        cornell.display()
    )
}

#[test]
fn frames_split_over_render_passes_draw_the_image_of_one() {
    let r = gpu_renderer();
    let g = r.gpu().unwrap();
    let mut compared = 0;
    for shading in ["flat", "gouraud", "phong"] {
        for msaa in [1, 4] {
            for eye in [[1.5, 2.0, 3.5], [0.2, 0.3, 0.4]] {
                let scene = scene(&text(shading, msaa, eye));
                let p = Prepared::drawn(&scene, None).expect("a valid scene");
                let mut one = g.prepare(&p, Format::Png, true, 1).unwrap();
                one.set_passes(1);
                let image = one.render(&p).unwrap().image;
                let sheen::image::Pixels::Rgba8(px) = &image.pixels else {
                    unreachable!("a PNG target")
                };
                let covered = px.chunks_exact(4).filter(|p| p[3] > 0).count();
                assert!(covered > px.len() / 4 / 20, "in view ({covered} pixels)");
                for passes in [2, 3, 7, 1000] {
                    let mut split = g.prepare(&p, Format::Png, true, 1).unwrap();
                    split.set_passes(passes);
                    let case = format!("{shading}, msaa {msaa}, eye {eye:?}, {passes} passes");
                    assert!(split.render(&p).unwrap().image == image, "{case}");
                    // Again, as the next frame of the same scene.
                    assert!(split.render(&p).unwrap().image == image, "{case}, again");
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 3 * 2 * 2 * 4);
    g.check_validation().unwrap();
}
