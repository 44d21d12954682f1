//! Every buffer and image a scene gets is sized to what the scene holds: `resources` in the
//! report adds up, buffer by buffer, to sizes computed by hand from the scene.

use sheen::image::Format;
use sheen::{RenderOptions, Renderer, Scene};

/// The bytes `--explain` lists for the resource named `name`.
fn bytes(resources: &[sheen::gpu::ResourceInfo], name: &str) -> u64 {
    let r = resources
        .iter()
        .find(|r| r.name.starts_with(name))
        .unwrap_or_else(|| panic!("no resource {name:?} in {resources:?}"));
    r.size
        .strip_suffix(" bytes")
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{name}: {:?} is not a byte count", r.size))
}

fn resources(scene: &str) -> Vec<sheen::gpu::ResourceInfo> {
    let r = Renderer::new(&RenderOptions {
        validate: true,
        ..RenderOptions::default()
    })
    .expect("a Vulkan device with validation");
    let scene = Scene::from_toml(scene, None).expect("a valid scene");
    let out = r.render(&scene, Format::Png).expect("render");
    out.report.explain.expect("GPU resources").resources
}

#[test]
fn one_light_and_one_plane_get_buffers_of_their_own_size() {
    // One point light, one Phong plane of s = 3: (s+1)^2 = 16 vertices of 24 bytes (position
    // and normal, f32 each), 2 s^2 = 18 triangles of three u32 indices.
    let res = resources(
        "[output]\nwidth = 64\nheight = 32\n[[light]]\ntype = \"point\"\nposition = [0.0, 2.0, 1.0]\n\
         [[object]]\nmesh = \"plane\"\nsubdivisions = 3\nshading = \"phong\"\n",
    );
    assert_eq!(bytes(&res, "light samples"), 64, "one sample of four vec4s");
    assert_eq!(bytes(&res, "objects"), 128, "one object of two mat4s");
    assert_eq!(bytes(&res, "frame uniforms"), 112, "a mat4 and three vec4s");
    assert_eq!(bytes(&res, "smooth vertices"), 16 * 24);
    assert_eq!(bytes(&res, "smooth indices"), 18 * 3 * 4);
    // PNG 64x32 read back (or read in place: then no readback buffer at all).
    if let Some(r) = res.iter().find(|r| r.name.starts_with("readback")) {
        assert_eq!(r.size, format!("{} bytes", 64 * 32 * 4));
    }
}

#[test]
fn light_samples_and_objects_grow_with_the_scene() {
    // A 16-sample rect and a directional light: 17 samples; three flat cubes of s = 3, each
    // face 3 x 3 quads: 6 * 9 = 54 quads of 4 corners (position, centroid, normal: 36 bytes)
    // and 2 triangles each.
    let res = resources(
        "[output]\nwidth = 32\nheight = 32\n[[light]]\ntype = \"rect\"\ncenter = [0.0, 3.0, 0.0]\n\
         edge_u = [1.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, 1.0]\nsamples = 16\n\
         [[light]]\ntype = \"directional\"\n\
         [[object]]\nmesh = \"cube\"\nsubdivisions = 3\nshading = \"flat\"\n\
         [[object]]\nmesh = \"cube\"\nsubdivisions = 3\nshading = \"flat\"\ntranslate = [2.5, 0.0, 0.0]\n\
         [[object]]\nmesh = \"cube\"\nsubdivisions = 3\nshading = \"flat\"\ntranslate = [-2.5, 0.0, 0.0]\n",
    );
    assert_eq!(bytes(&res, "light samples"), 17 * 64);
    assert_eq!(bytes(&res, "objects"), 3 * 128);
    assert_eq!(bytes(&res, "flat vertices"), 3 * 54 * 4 * 36);
    assert_eq!(bytes(&res, "flat indices"), 3 * 54 * 2 * 3 * 4);
    assert!(
        !res.iter().any(|r| r.name.starts_with("smooth")),
        "no smooth object: {res:?}"
    );
}
