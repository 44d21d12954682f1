//! A scene resolved for the GPU alone keeps its meshes in f32 (`Prepared::drawn`), as the
//! GPU reads them, instead of f64 rounded at upload. The images must be the ones the f64
//! meshes give, bit for bit: every value is computed in f64 either way and rounded once.

mod common;
use common::*;
use sheen::image::Format;
use sheen::scene::Camera;
use sheen::shading::Prepared;
use std::path::PathBuf;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// One object, `mesh`, under a point and a directional light, seen from `eye`.
fn text(mesh: &str, extra: &str, shading: &str, msaa: u32, eye: [f64; 3]) -> String {
    format!(
        "[output]\nwidth = 96\nheight = 72\nmsaa = {msaa}\n\
         [camera]\nposition = {eye:?}\nlook_at = [0.0, 0.0, 0.0]\n\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\nattenuation = [1.0, 0.0, 0.02]\n\
         [[light]]\ntype = \"directional\"\ndirection = [-1.0, -1.0, -1.0]\n\
         [[object]]\nmesh = \"{mesh}\"\nshading = \"{shading}\"\n{extra}"
    )
}

/// The scale and translation that put the mesh file `path` in a box of side 2 about the
/// origin.
fn fit(path: &str) -> String {
    let scene = sheen::Scene {
        objects: vec![sheen::scene::Object::new(path)],
        ..sheen::Scene::default()
    };
    let loaded = scene.load_meshes().expect("the test mesh loads");
    let p = &loaded[0].mesh.positions;
    let lo = p.iter().fold(glam::DVec3::INFINITY, |a, &b| a.min(b));
    let hi = p.iter().fold(glam::DVec3::NEG_INFINITY, |a, &b| a.max(b));
    let s = 2.0 / (hi - lo).max_element();
    let t = -(lo + hi) * 0.5 * s;
    format!(
        "scale = [{s}, {s}, {s}]\ntranslate = [{}, {}, {}]\n",
        t.x, t.y, t.z
    )
}

#[test]
fn f32_meshes_draw_the_images_of_f64_ones() {
    let r = gpu_renderer();
    let g = r.gpu().unwrap();
    let d = data();
    let file = |name: &str| {
        let path = d.join(name).display().to_string();
        let fit = fit(&path);
        (path, fit)
    };
    let meshes = [
        ("sphere".to_string(), "subdivisions = 9\n".to_string()),
        ("cube".to_string(), String::new()),
        ("torus".to_string(), "subdivisions = 12\n".to_string()),
        (
            "plane".to_string(),
            "rotate_degrees = [60.0, 0.0, 0.0]\n".to_string(),
        ),
        // Several MTL materials in one object.
        file("cornell_box.obj"),
        file("box.obj"),
        // Real scans without normals in the file: averaged ones.
        file("bun_zipper_res4.ply"),
        file("ant.ply"),
    ];
    let mut compared = 0;
    for (mesh, extra) in &meshes {
        for shading in ["flat", "gouraud", "phong"] {
            for msaa in [1, 4] {
                let scene = scene(&text(mesh, extra, shading, msaa, [1.5, 2.0, 3.5]));
                let exact = Prepared::new(&scene, None).expect("a valid scene");
                let drawn = Prepared::drawn(&scene, None).expect("a valid scene");
                let (e, f) = (&exact.objects[0], &drawn.objects[0]);
                assert!(f.mesh.triangles.is_empty(), "{mesh}: no f64 mesh is made");
                assert_eq!(f.drawn.triangles, e.mesh.triangles, "{mesh}");
                assert_eq!(f.triangles, e.triangles, "{mesh}");
                assert_eq!(f.parts, e.parts, "{mesh}: the same draws and materials");
                let case = format!("{mesh}, {shading}, msaa {msaa}");
                let mut a = g.prepare(&exact, Format::Png, true, 1).unwrap();
                let mut b = g.prepare(&drawn, Format::Png, true, 1).unwrap();
                let (ia, ib) = (
                    a.render(&exact).unwrap().image,
                    b.render(&drawn).unwrap().image,
                );
                assert!(ia == ib, "{case}: the f32 meshes drew another image");
                let sheen::image::Pixels::Rgba8(px) = &ia.pixels else {
                    unreachable!("a PNG target")
                };
                let covered = px.chunks_exact(4).filter(|p| p[3] > 0).count();
                assert!(
                    covered > px.len() / 4 / 50,
                    "{case}: the object is in view ({covered} pixels)"
                );
                // The same culling, chosen from either.
                let (ca, cb) = (&a.plan.culling, &b.plan.culling);
                assert_eq!(
                    ca.iter()
                        .map(|c| (c.left_out, c.why_not.clone()))
                        .collect::<Vec<_>>(),
                    cb.iter()
                        .map(|c| (c.left_out, c.why_not.clone()))
                        .collect::<Vec<_>>(),
                    "{case}"
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, meshes.len() * 6);
    // A moved camera chooses its triangles again from what culling kept of each.
    let scene = scene(&text(
        "sphere",
        "subdivisions = 20\n",
        "phong",
        1,
        [1.5, 2.0, 3.5],
    ));
    let (mut exact, mut drawn) = (
        Prepared::new(&scene, None).unwrap(),
        Prepared::drawn(&scene, None).unwrap(),
    );
    let mut a = g.prepare(&exact, Format::Png, true, 1).unwrap();
    let mut b = g.prepare(&drawn, Format::Png, true, 1).unwrap();
    exact.release_meshes();
    drawn.release_meshes();
    assert!(drawn.objects[0].drawn.triangles.is_empty(), "released too");
    let camera = Camera {
        position: [-3.0, 1.0, 2.0],
        ..scene.camera.clone()
    };
    exact.set_camera(&camera);
    drawn.set_camera(&camera);
    assert!(a.render(&exact).unwrap().image == b.render(&drawn).unwrap().image);
    g.check_validation().unwrap();
}
