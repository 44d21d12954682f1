//! Scene-driven specialization: the specialized pipelines give the same images as the
//! generic ones, only what a scene uses is built, and batches of frames in flight give the
//! same frames as rendering them one by one.

mod common;
use common::*;
use sheen::image::{Format, Image, Pixels};
use sheen::{Backend, RenderOptions, Renderer, Scene};

fn renderer(no_specialize: bool) -> Renderer {
    let options = RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        no_specialize,
        no_cache: true,
        ..RenderOptions::default()
    };
    Renderer::new(&options)
        .expect("a Vulkan device (install mesa-vulkan-drivers and vulkan-validationlayers)")
}

const SCENES: [&str; 6] = [
    // One point light, no specular, no attenuation: most is compiled out.
    r#"
[output]
width = 64
height = 48
[[light]]
type = "point"
position = [1.0, 2.0, 3.0]
[[object]]
mesh = "sphere"
shading = "SHADING"
subdivisions = 10
[object.material]
ks = [0.0, 0.0, 0.0]
"#,
    // Every light kind, attenuation, two materials with mixed specular models in one pipeline.
    r#"
[output]
width = 64
height = 48
[[light]]
type = "tube"
from = [-1.0, 2.0, 1.0]
to = [1.0, 2.0, 1.0]
samples = 5
attenuation = [1.0, 0.2, 0.1]
[[light]]
type = "directional"
direction = [0.3, -1.0, -0.5]
intensity = [0.4, 0.4, 0.4]
[[light]]
type = "rect"
center = [0.0, 3.0, 2.0]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
samples = 4
[[light]]
type = "point"
position = [-2.0, 1.0, 3.0]
attenuation = [0.5, 0.0, 0.05]
[[object]]
mesh = "torus"
shading = "SHADING"
translate = [-0.8, 0.0, 0.0]
[object.material]
specular = "blinn"
[[object]]
mesh = "cube"
shading = "SHADING"
subdivisions = 3
scale = [0.5, 0.5, 0.5]
translate = [0.9, 0.0, 0.0]
[object.material]
kd = [0.3, 0.6, 0.3]
"#,
    // Orthographic, screen interpolation, MSAA.
    r#"
[output]
width = 48
height = 48
msaa = 4
[camera]
projection = "orthographic"
view_height = 3.0
[[light]]
type = "directional"
[[object]]
mesh = "sphere"
shading = "SHADING"
interpolation = "screen"
"#,
    // A single plane: no depth target at all.
    r#"
[output]
width = 48
height = 48
[camera]
position = [0.0, 3.0, 3.0]
[[light]]
type = "point"
position = [0.0, 1.0, 0.0]
[[object]]
mesh = "plane"
shading = "SHADING"
subdivisions = 4
"#,
    // Three point and two directional lights, each with its own values, and one material:
    // all of it baked into the pipeline as constants, each light's from its own slot.
    r#"
[output]
width = 64
height = 48
[[light]]
type = "point"
position = [2.0, 1.0, 3.0]
intensity = [0.9, 0.3, 0.2]
attenuation = [1.0, 0.0, 0.05]
[[light]]
type = "point"
position = [-2.0, 2.0, 2.0]
intensity = [0.1, 0.8, 0.3]
attenuation = [0.5, 0.25, 0.0]
[[light]]
type = "point"
position = [0.0, -2.0, 2.5]
intensity = [0.2, 0.2, 0.9]
[[light]]
type = "directional"
direction = [1.0, -0.5, -1.0]
intensity = [0.3, 0.1, 0.0]
[[light]]
type = "directional"
direction = [-1.0, -0.2, -1.0]
intensity = [0.0, 0.2, 0.4]
[[object]]
mesh = "torus"
shading = "SHADING"
[object.material]
ka = [0.2, 0.3, 0.4]
kd = [0.7, 0.6, 0.5]
ks = [0.4, 0.3, 0.2]
shininess = 12.5
"#,
    // Five point lights (one more than is baked) and 300 rect samples (more than the
    // uniform block holds): values and samples are read from the storage buffer.
    r#"
[output]
width = 64
height = 48
[[light]]
type = "point"
position = [2.0, 1.0, 3.0]
intensity = [0.3, 0.1, 0.1]
[[light]]
type = "point"
position = [-2.0, 1.0, 3.0]
intensity = [0.1, 0.3, 0.1]
attenuation = [1.0, 0.1, 0.0]
[[light]]
type = "point"
position = [0.0, 2.0, 3.0]
intensity = [0.1, 0.1, 0.3]
[[light]]
type = "point"
position = [0.0, -2.0, 3.0]
intensity = [0.2, 0.2, 0.2]
[[light]]
type = "point"
position = [1.0, 1.0, 1.0]
intensity = [0.2, 0.1, 0.2]
[[light]]
type = "rect"
center = [0.0, 3.0, 2.0]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
samples = 300
intensity = [0.5, 0.5, 0.5]
[[object]]
mesh = "sphere"
shading = "SHADING"
subdivisions = 12
"#,
];

#[test]
fn specialized_and_generic_pipelines_give_identical_images() {
    let (spec, generic) = (renderer(false), renderer(true));
    for (i, text) in SCENES.iter().enumerate() {
        for shading in ["flat", "gouraud", "phong"] {
            let s = scene(&text.replace("SHADING", shading));
            for format in [Format::Png, Format::Exr] {
                let a = spec
                    .render(&s, format)
                    .unwrap_or_else(|e| panic!("scene {i} {shading}: {e}"));
                let b = generic
                    .render(&s, format)
                    .unwrap_or_else(|e| panic!("scene {i} {shading}: {e}"));
                if a.image != b.image {
                    let dir =
                        save_artifacts(&format!("specialize-{i}-{shading}"), &a.image, &b.image);
                    panic!("scene {i} {shading} {format:?}: specialized and generic images differ; see {}", dir.display());
                }
            }
        }
    }
}

/// Whether a render's report lists a depth target.
fn has_depth(r: &sheen::Rendered) -> bool {
    serde_json::to_value(&r.report).unwrap()["resources"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["name"] == "depth")
}

/// Renders `text` specialized and generic and fails unless the images are the same bit for
/// bit; whether each had a depth target, and whether the image shows more than one colour.
fn both_paths(spec: &Renderer, generic: &Renderer, text: &str, case: &str) -> (bool, bool, bool) {
    let s = scene(text);
    let a = spec
        .render(&s, Format::Png)
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    let b = generic
        .render(&s, Format::Png)
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    if a.image != b.image {
        let name: String = case.chars().filter(char::is_ascii_alphanumeric).collect();
        let dir = save_artifacts(&format!("depth-{name}"), &a.image, &b.image);
        panic!("{case}: the images differ; see {}", dir.display());
    }
    let Pixels::Rgba8(px) = &a.image.pixels else {
        panic!("{case}: PNG pixels are 8-bit")
    };
    let shown = px.chunks(4).any(|p| p != &px[..4]);
    (has_depth(&a), has_depth(&b), shown)
}

/// A lone plane draws without a depth target; the generic pipeline keeps one, so the two
/// images must agree wherever the plane's quads could meet: grazing views (down to half a
/// degree above the plane, where its far quads are slivers whose corners the rasterizer
/// snaps), fine and coarse tessellations, flat and Phong, MSAA 1 and 4.
#[test]
fn a_lone_plane_without_depth_draws_what_it_draws_with_depth() {
    let (spec, generic) = (renderer(false), renderer(true));
    let mut drawn = 0;
    for subdivisions in [8, 512] {
        for elevation in [0.5f64, 1.0, 3.0, 30.0] {
            for azimuth in [0.0f64, 17.0] {
                for shading in ["flat", "phong"] {
                    for msaa in [1, 4] {
                        let (e, a) = (elevation.to_radians(), azimuth.to_radians());
                        let eye = [
                            2.5 * e.cos() * a.sin(),
                            2.5 * e.sin(),
                            2.5 * e.cos() * a.cos(),
                        ];
                        let text = format!(
                            "[output]\nwidth = 160\nheight = 120\nmsaa = {msaa}\n\
                             [camera]\nposition = [{:.9}, {:.9}, {:.9}]\nlook_at = [0.0, 0.0, 0.0]\n\
                             [[light]]\ntype = \"point\"\nposition = [0.3, 1.0, 0.2]\n\
                             [[object]]\nmesh = \"plane\"\nsubdivisions = {subdivisions}\nshading = \"{shading}\"\n",
                            eye[0], eye[1], eye[2]
                        );
                        let case = format!("plane {subdivisions}, {elevation} deg, {azimuth} deg, {shading}, msaa {msaa}");
                        let (without, with, shown) = both_paths(&spec, &generic, &text, &case);
                        assert!(
                            !without && with,
                            "{case}: the depth target is left out only when specialized"
                        );
                        drawn += usize::from(shown);
                    }
                }
            }
        }
    }
    assert_eq!(drawn, 64, "every view shows the plane");
}

/// A ring of irregular quads around a hole, in a plane tilted out of every axis plane, as
/// an OBJ file; with `twice`, its first quad is listed twice, so two faces overlap.
fn ring_obj(dir: &std::path::Path, twice: bool) -> String {
    let n = glam::DVec3::new(0.2, 1.0, 0.35).normalize();
    let u = glam::DVec3::new(1.0, 0.3, 0.2).reject_from(n).normalize();
    let v = n.cross(u);
    let (rings, segments) = ([0.4, 0.55, 0.8, 1.0], 40u32);
    let mut text = String::new();
    for r in rings {
        for j in 0..segments {
            // Irregular, but every ring's j-th vertex at the same angle, so quads stay convex.
            let t = (f64::from(j) + 0.3 * (f64::from(j) * 2.7).sin()) / f64::from(segments);
            let (x, y) = (
                r * (t * std::f64::consts::TAU).cos(),
                r * (t * std::f64::consts::TAU).sin(),
            );
            let p = x * u + y * v;
            text += &format!("v {:.9} {:.9} {:.9}\n", p.x, p.y, p.z);
        }
    }
    let at = |ring: u32, j: u32| ring * segments + j % segments + 1;
    let mut faces = Vec::new();
    for ring in 0..rings.len() as u32 - 1 {
        for j in 0..segments {
            faces.push([
                at(ring, j),
                at(ring, j + 1),
                at(ring + 1, j + 1),
                at(ring + 1, j),
            ]);
        }
    }
    if twice {
        faces.push(faces[0]);
    }
    for f in faces {
        text += &format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
    let path = dir.join(if twice { "ring-twice.obj" } else { "ring.obj" });
    std::fs::write(&path, text).expect("write the OBJ");
    path.display().to_string()
}

/// A planar mesh from a file draws without a depth target where its triangles tile the
/// plane, and the image is the generic pipeline's, which keeps depth: a tilted ring with a
/// hole, mirrored or not, seen from 1 to 40 degrees above its plane and from below. The ring
/// with one face twice keeps the depth target.
#[test]
fn a_planar_mesh_from_a_file_draws_without_depth_only_where_it_tiles() {
    let dir = std::env::temp_dir().join(format!("sheen-tiling-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (spec, generic) = (renderer(false), renderer(true));
    let n = glam::DVec3::new(0.2, 1.0, 0.35).normalize();
    let along = glam::DVec3::new(1.0, 0.3, 0.2).reject_from(n).normalize();
    let mut cases = 0;
    for twice in [false, true] {
        let mesh = ring_obj(&dir, twice);
        for scale in ["[1.0, 1.0, 1.0]", "[-1.0, 1.0, 1.0]"] {
            for elevation in [1.0f64, 5.0, 40.0, -20.0] {
                for (shading, msaa) in [("flat", 4), ("phong", 1), ("phong", 4)] {
                    let e = elevation.to_radians();
                    let eye = 2.5 * (e.cos() * along.rotate_axis(n, 0.4) + e.sin() * n);
                    let text = format!(
                        "[output]\nwidth = 320\nheight = 240\nmsaa = {msaa}\n\
                         [camera]\nposition = [{:.9}, {:.9}, {:.9}]\nlook_at = [0.0, 0.0, 0.0]\n\
                         [[light]]\ntype = \"point\"\nposition = [0.3, 1.5, 0.2]\n\
                         [[object]]\nmesh = \"{mesh}\"\nscale = {scale}\nshading = \"{shading}\"\n",
                        eye.x, eye.y, eye.z
                    );
                    let case = format!("ring (twice: {twice}), scale {scale}, {elevation} deg, {shading}, msaa {msaa}");
                    let (without, with, shown) = both_paths(&spec, &generic, &text, &case);
                    assert_eq!(
                        without, twice,
                        "{case}: depth only for the ring that overlaps itself"
                    );
                    assert!(with, "{case}: the generic path keeps depth");
                    assert!(shown, "{case}: the ring is in view");
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, 48);
    // At 64x48 a depth target is 12 KiB, and checking the ring's 240 triangles would cost
    // more than it: the check is not run and the depth target stays.
    let small = scene(&format!(
        "[output]\nwidth = 64\nheight = 48\n[[light]]\ntype = \"point\"\nposition = [0.3, 1.5, 0.2]\n\
         [[object]]\nmesh = \"{}\"\n",
        ring_obj(&dir, false)
    ));
    assert!(has_depth(&spec.render(&small, Format::Png).unwrap()));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn specialization_follows_the_scene_and_is_reported() {
    let r = renderer(false);
    let out = r
        .render(
            &scene(&SCENES[0].replace("SHADING", "gouraud")),
            Format::Png,
        )
        .unwrap();
    let json = serde_json::to_value(&out.report).unwrap();
    let pipelines = json["pipelines"].as_array().unwrap();
    assert_eq!(
        pipelines.len(),
        1,
        "only the gouraud pipeline is built: {json}"
    );
    let spec = &pipelines[0]["specialization"];
    assert_eq!(spec["point_lights"], 1);
    assert_eq!(spec["directional_lights"], 0);
    assert_eq!(spec["specular"], false);
    assert_eq!(spec["attenuation"], false);
    assert_eq!(spec["baked_lights"], true);
    assert_eq!(spec["baked_material"], true);
    assert_eq!(spec["lights"], "uniform");
    assert_eq!(spec["objects"], "uniform");
    let left_out: Vec<&str> = json["left_out"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    for needle in [
        "flat pipeline",
        "phong pipeline",
        "specular term",
        "attenuation",
        "multisampled",
        "float colour target",
        "material loads",
        "intensity and attenuation loads",
    ] {
        assert!(
            left_out.iter().any(|l| l.contains(needle)),
            "left_out lacks {needle:?}: {left_out:?}"
        );
    }
    let resources = json["resources"].as_array().unwrap();
    assert!(
        resources.iter().any(|r| r["name"] == "depth"),
        "a sphere needs depth"
    );
    // Either the target is read in place (CPU devices) and no readback buffer exists, or the
    // copy path is used and reported as a buffer; lavapipe must take the first.
    let names: Vec<&str> = resources
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    let in_place = left_out
        .iter()
        .any(|l| l.contains("readback buffer and copy"));
    assert_eq!(
        in_place,
        names.iter().any(|n| n.contains("read in place")),
        "{names:?} / {left_out:?}"
    );
    assert_eq!(
        in_place,
        !names.iter().any(|n| n.starts_with("readback")),
        "{names:?}"
    );
    if json["device"].as_str().unwrap().contains("llvmpipe") {
        assert!(in_place, "lavapipe renders into host memory: {names:?}");
        assert!(
            left_out.iter().any(|l| l.contains("staging buffer")),
            "lavapipe's vertices are written in place: {left_out:?}"
        );
    }
    assert!(!resources
        .iter()
        .any(|r| r["name"].as_str().unwrap().contains("multisampled")));

    // Second scene: everything on, and blinn + phong in one pipeline.
    let out = r
        .render(&scene(&SCENES[1].replace("SHADING", "phong")), Format::Exr)
        .unwrap();
    let json = serde_json::to_value(&out.report).unwrap();
    let spec = &json["pipelines"][0]["specialization"];
    assert_eq!(
        (
            spec["point_lights"].as_u64(),
            spec["directional_lights"].as_u64(),
            spec["rect_samples"].as_u64(),
            spec["tube_samples"].as_u64()
        ),
        (Some(1), Some(1), Some(4), Some(5))
    );
    assert_eq!(spec["specular_model"], "per-object");
    assert_eq!(spec["attenuation"], true);
    assert_eq!(
        spec["baked_material"], false,
        "two materials (kd, specular model) share the pipeline"
    );
    assert_eq!(spec["baked_lights"], true);
    assert_eq!(spec["lights"], "uniform");

    // Many lights: nothing baked, the samples in the storage buffer.
    let out = r
        .render(&scene(&SCENES[5].replace("SHADING", "phong")), Format::Png)
        .unwrap();
    let json = serde_json::to_value(&out.report).unwrap();
    let spec = &json["pipelines"][0]["specialization"];
    assert_eq!(spec["point_lights"], 5);
    assert_eq!(spec["rect_samples"], 300);
    assert_eq!(
        spec["baked_lights"], false,
        "five point lights are one too many"
    );
    assert_eq!(spec["baked_material"], true);
    assert_eq!(
        spec["lights"], "storage",
        "305 samples exceed the uniform block"
    );

    // The lone plane draws without a depth target.
    let out = r
        .render(&scene(&SCENES[3].replace("SHADING", "flat")), Format::Png)
        .unwrap();
    let json = serde_json::to_value(&out.report).unwrap();
    assert!(
        !json["resources"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["name"] == "depth"),
        "{json}"
    );
}

#[test]
fn frames_in_flight_match_frames_rendered_one_by_one() {
    let text = r#"
[output]
width = 64
height = 48
[[light]]
type = "point"
position = [2.0, 2.0, 3.0]
[[object]]
mesh = "torus"
shading = "phong"
rotate_degrees = [40.0, 0.0, 0.0]
[animation]
frames = 5
[[animation.key]]
frame = 0
position = [0.0, 1.0, 4.0]
[[animation.key]]
frame = 4
position = [3.0, 2.0, 2.0]
"#;
    let s = scene(text);
    let r = renderer(false);
    let dir = std::env::temp_dir().join(format!("sheen-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let stats = sheen::batch::render_animation(
        &r,
        &s,
        0..5,
        &dir.join("f-##.png"),
        &Default::default(),
        |_| (),
    )
    .unwrap();
    assert_eq!(stats.frames, 5);
    let anim = s.animation.clone().unwrap();
    let mut previous: Option<Image> = None;
    for k in 0..5u32 {
        let mut one = s.clone();
        one.camera = anim.camera_at(&s.camera, k);
        one.animation = None;
        let expect = r.render(&one, Format::Png).unwrap().image;
        let got = Image::load(&dir.join(format!("f-{k:02}.png"))).unwrap();
        assert_eq!(
            got.rgba8(),
            expect.rgba8(),
            "frame {k} differs from a single render of its camera"
        );
        if let Some(p) = &previous {
            assert_ne!(p.rgba8(), got.rgba8(), "the camera moves, so frames differ");
        }
        previous = Some(got);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn pipeline_cache_persists_between_renderers() {
    let dir = std::env::temp_dir().join(format!("sheen-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // No other test of this binary reads SHEEN_CACHE_DIR (they all use no_cache), so
    // setting it here races with nothing.
    std::env::set_var("SHEEN_CACHE_DIR", &dir);
    let options = RenderOptions {
        validate: true,
        ..RenderOptions::default()
    };
    let s: Scene = scene(&SCENES[0].replace("SHADING", "phong"));
    let first = Renderer::new(&options)
        .unwrap()
        .render(&s, Format::Png)
        .unwrap();
    let file = || {
        let f = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .next()
            .unwrap()
            .path();
        let ino = std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(&f).unwrap());
        (std::fs::read(&f).unwrap(), ino)
    };
    let before = file();
    let second = Renderer::new(&options)
        .unwrap()
        .render(&s, Format::Png)
        .unwrap();
    let after = file();
    if after.0 == before.0 {
        // Every save is a new file renamed into place, so the same inode means no write.
        assert_eq!(
            after.1, before.1,
            "unchanged cache data is not written again"
        );
    }
    let cache =
        |r: &sheen::Rendered| serde_json::to_value(&r.report).unwrap()["pipeline_cache"].clone();
    assert_eq!(
        cache(&first)["loaded_bytes"],
        0,
        "a fresh cache folder starts cold"
    );
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
    assert_eq!(files.len(), 1, "one cache file per device and driver");
    let written = files[0].metadata().unwrap().len();
    assert!(written >= 32, "the cache file holds at least its header");
    assert_eq!(
        cache(&second)["loaded_bytes"].as_u64(),
        Some(written),
        "the second renderer loads what the first saved"
    );
    assert_eq!(first.image, second.image);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn more_objects_than_the_uniform_block_holds_are_read_from_storage() {
    // 130 small cubes (the block holds 128), each with its own diffuse colour.
    let mut text = String::from(
        "[output]\nwidth = 64\nheight = 64\n[[light]]\ntype = \"point\"\nposition = [1.0, 2.0, 4.0]\n",
    );
    for i in 0..130 {
        let (x, y) = ((i % 13) as f64 * 0.3 - 1.8, (i / 13) as f64 * 0.3 - 1.35);
        text += &format!(
            "[[object]]\nmesh = \"cube\"\nshading = \"phong\"\nscale = [0.1, 0.1, 0.1]\n\
             translate = [{x}, {y}, 0.0]\n[object.material]\nkd = [{:.3}, 0.5, 0.5]\n",
            i as f64 / 130.0
        );
    }
    let s = scene(&text);
    let a = renderer(false).render(&s, Format::Png).unwrap();
    let b = renderer(true).render(&s, Format::Png).unwrap();
    let json = serde_json::to_value(&a.report).unwrap();
    let spec = &json["pipelines"][0]["specialization"];
    assert_eq!(spec["objects"], "storage", "{spec}");
    assert_eq!(spec["baked_material"], false, "130 materials");
    let covered = match &a.image.pixels {
        Pixels::Rgba8(v) => v.chunks(4).filter(|p| p[3] > 0).count(),
        Pixels::Rgba32F(_) => 0,
    };
    assert!(covered > 300, "only {covered} pixels covered");
    assert!(
        a.image == b.image,
        "specialized and generic images differ with 130 objects"
    );
}

#[test]
fn frames_without_timestamps_report_no_gpu_time_and_draw_the_same_pixels() {
    let r = renderer(false);
    let g = r.gpu().expect("the GPU backend");
    let p = r
        .prepare_scene(&scene(&SCENES[1].replace("SHADING", "phong")))
        .unwrap();
    let mut s = g.prepare(&p, Format::Png, true, 1).unwrap();
    let timed = s.render(&p).unwrap();
    s.set_timing(false);
    let untimed = s.render(&p).unwrap();
    s.set_timing(true);
    let again = s.render(&p).unwrap();
    assert_eq!(untimed.timings.gpu, None, "no queries, no GPU time");
    // lavapipe and every GPU sheen targets have timestamps on the graphics queue.
    for f in [&timed, &again] {
        let gpu = f.timings.gpu.expect("a timed frame's GPU time");
        assert!(
            gpu > 0.0 && gpu <= f.timings.frame,
            "{gpu} ms of a {} ms frame",
            f.timings.frame
        );
    }
    assert_eq!(timed.image, untimed.image);
    assert_eq!(timed.image, again.image);
}
