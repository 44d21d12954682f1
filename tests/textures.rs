//! Textured materials on the GPU against the f64 reference, which samples as the Vulkan
//! specification says a sampler does (`shading::sampler`): the two agree within the bound
//! that the device's subtexel and mipmap precision give. Every render runs with validation
//! on.

mod common;

use common::{cpu, gpu, gpu_renderer, save_artifacts};
use sheen::compare::compare;
use sheen::image::{Format, Image};
use sheen::shading::sampler::subtexel_bound;
use sheen::Scene;
use std::path::{Path, PathBuf};

/// The device's `(subTexelPrecisionBits, mipmapPrecisionBits)`.
fn precision() -> (u32, u32) {
    gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision()
}

/// A folder of its own under target/ for the images a test writes.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-artifacts/textures")
        .join(name);
    std::fs::create_dir_all(&dir).expect("target/ is writable");
    dir
}

/// An 8-bit sRGB PNG of `w` x `h` whose texel (x, y) is `f(x, y)`.
fn write_png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) {
    let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y)));
    img.save(path).expect("the test PNG is written");
}

/// A checkerboard of `cell`-texel squares in two colours, with a gradient across it so
/// that no two cells are alike.
fn checker(x: u32, y: u32, cell: u32) -> [u8; 3] {
    let on = (x / cell + y / cell) % 2 == 0;
    let g = (x * 255 / 200).min(255) as u8;
    if on {
        [230, g, 40]
    } else {
        [20, 255 - g, 200]
    }
}

/// A plane facing an orthographic camera that frames it exactly, its map `texture`
/// sampled with `filter`, drawn with `shading` at `n` x `n` pixels: the texture
/// coordinates are affine in window space, so their derivatives are the same for every
/// pixel and every rule for the level of detail gives the same one.
fn facing_plane(texture: &Path, filter: &str, shading: &str, n: u32) -> Scene {
    let text = format!(
        r#"
[output]
width = {n}
height = {n}

[camera]
projection = "orthographic"
view_height = 2.0

[ambient]
intensity = [0.2, 0.2, 0.2]

[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
intensity = [0.75, 0.75, 0.75]

[[object]]
mesh = "plane"
subdivisions = 3
rotate_degrees = [90.0, 0.0, 0.0]
shading = "{shading}"

[object.material]
ka = [1.0, 1.0, 1.0]
kd = [1.0, 1.0, 1.0]
ks = [0.0, 0.0, 0.0]
kd_texture = "{}"
texture_filter = "{filter}"
"#,
        texture.display()
    );
    Scene::from_toml(&text, None).expect("the test scene parses")
}

/// The largest difference, per channel, between neighbouring texels of `path` on any
/// level (decoded as sheen decodes it): the scale of what a weight's quantization moves.
fn neighbour_range(path: &Path) -> f64 {
    let t = sheen::scene::Texture::load(path, sheen::scene::TextureKind::Color)
        .expect("the test texture loads")
        .with_mips();
    let mut most: f64 = 0.0;
    for (k, l) in t.levels.iter().enumerate() {
        for y in 0..l.height {
            for x in 0..l.width {
                let a = t.texel(k, x, y);
                for (nx, ny) in [((x + 1) % l.width, y), (x, (y + 1) % l.height)] {
                    let b = t.texel(k, nx, ny);
                    for c in 0..3 {
                        most = most.max((a[c] - b[c]).abs());
                    }
                }
            }
            // Across levels too: trilinear blends a texel with the next level's.
            if k + 1 < t.levels.len() {
                let next = &t.levels[k + 1];
                for x in 0..l.width {
                    let a = t.texel(k, x, y);
                    let b = t.texel(
                        k + 1,
                        (x / 2).min(next.width - 1),
                        (y / 2).min(next.height - 1),
                    );
                    for c in 0..3 {
                        most = most.max((a[c] - b[c]).abs());
                    }
                }
            }
        }
    }
    most
}

/// GPU against reference in float: the largest difference anywhere, and how many pixels
/// both cover.
fn float_difference(name: &str, scene: &Scene) -> (f64, usize, Image, Image) {
    let g = gpu(scene, Format::Exr);
    let c = cpu(scene, Format::Exr);
    let cmp = compare(&g, &c).expect("same size");
    let _ = name;
    (
        cmp.interior.max_abs.max(cmp.all.max_abs),
        cmp.all.pixels,
        g,
        c,
    )
}

#[test]
fn a_facing_plane_samples_as_the_reference_within_the_devices_precision() {
    let (subtexel, mipmap) = precision();
    let dir = scratch("facing");
    // 200 texels over 64 pixels: rho = 3.125 and lambda = 1.644, between levels 1 and 2
    // of a chain whose odd sizes (25, 12, ...) the box filter leaves a row short.
    let path = dir.join("checker.png");
    write_png(&path, 200, 200, |x, y| checker(x, y, 8));
    let range = neighbour_range(&path);
    for (filter, mip_bits) in [("bilinear", u32::MAX), ("trilinear", mipmap)] {
        // What the device's quantized weights may move the texel by, times the most light
        // that multiplies it (0.2 + 0.75), and f32 arithmetic on top.
        let bound = subtexel_bound(subtexel, mip_bits) * range * 0.95 + 1e-5;
        for shading in ["flat", "gouraud", "phong"] {
            let scene = facing_plane(&path, filter, shading, 64);
            let name = format!("facing-{filter}-{shading}");
            let (err, pixels, g, c) = float_difference(&name, &scene);
            eprintln!("{name}: max abs {err:.2e} (bound {bound:.2e}) over {pixels} px");
            if !(err <= bound && pixels == 64 * 64) {
                let dir = save_artifacts(&name, &g, &c);
                panic!(
                    "{name}: {err:.3e} > {bound:.3e} or {pixels} px; images in {}",
                    dir.display()
                );
            }
        }
    }
}

#[test]
fn a_textured_scene_renders_its_untextured_parts_as_an_untextured_one() {
    // The same two objects, one of them textured: the other's pixels are the same bits.
    let dir = scratch("mixed");
    let path = dir.join("checker.png");
    write_png(&path, 64, 64, |x, y| checker(x, y, 4));
    let text = |texture: bool| {
        format!(
            r#"
[output]
width = 96
height = 48

[[light]]
type = "point"
position = [2.0, 3.0, 4.0]

[[object]]
mesh = "sphere"
translate = [-1.2, 0.0, 0.0]

[[object]]
mesh = "sphere"
translate = [1.2, 0.0, 0.0]
{}
"#,
            if texture {
                format!("[object.material]\nkd_texture = \"{}\"\n", path.display())
            } else {
                String::new()
            }
        )
    };
    let plain = gpu(&Scene::from_toml(&text(false), None).unwrap(), Format::Png);
    let mixed = gpu(&Scene::from_toml(&text(true), None).unwrap(), Format::Png);
    let (a, b) = (plain.rgba8(), mixed.rgba8());
    let mut same_left = true;
    let mut differs_right = false;
    for y in 0..48usize {
        for x in 0..96usize {
            let i = 4 * (y * 96 + x);
            if x < 48 {
                same_left &= a[i..i + 4] == b[i..i + 4];
            } else {
                differs_right |= a[i..i + 4] != b[i..i + 4];
            }
        }
    }
    assert!(same_left, "the untextured sphere changed");
    assert!(differs_right, "the textured sphere looks untextured");
}

/// A sphere and a torus in perspective, turned so that their texture coordinates run
/// obliquely across the screen, at `msaa`.
fn perspective_scene(texture: &Path, filter: &str, shading: &str, msaa: u32) -> Scene {
    let text = format!(
        r#"
[output]
width = 96
height = 64
msaa = {msaa}

[ambient]
intensity = [0.15, 0.15, 0.15]

[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
attenuation = [1.0, 0.05, 0.0]

[[object]]
mesh = "sphere"
subdivisions = 24
translate = [-1.1, 0.0, 0.0]
rotate_degrees = [20.0, 35.0, 0.0]
shading = "{shading}"
[object.material]
kd = [1.0, 1.0, 1.0]
kd_texture = "{t}"
texture_filter = "{filter}"

[[object]]
mesh = "torus"
subdivisions = 24
translate = [1.2, 0.0, 0.0]
rotate_degrees = [60.0, 0.0, 20.0]
shading = "{shading}"
[object.material]
kd = [0.9, 0.9, 0.9]
ks = [0.3, 0.3, 0.3]
kd_texture = "{t}"
texture_filter = "{filter}"
texture_wrap = "clamp"
"#,
        t = texture.display()
    );
    Scene::from_toml(&text, None).expect("the test scene parses")
}

#[test]
fn curved_surfaces_in_perspective_match_the_reference() {
    let (subtexel, mipmap) = precision();
    let dir = scratch("perspective");
    let path = dir.join("checker.png");
    write_png(&path, 128, 64, |x, y| checker(x, y, 8));
    let range = neighbour_range(&path);
    for (filter, mip_bits) in [("bilinear", u32::MAX), ("trilinear", mipmap)] {
        for shading in ["flat", "gouraud", "phong"] {
            let scene = perspective_scene(&path, filter, shading, 1);
            let name = format!("perspective-{filter}-{shading}");
            let g = gpu(&scene, Format::Exr);
            let c = cpu(&scene, Format::Exr);
            let cmp = compare(&g, &c).expect("same size");
            let bound = subtexel_bound(subtexel, mip_bits) * range + 1e-4;
            eprintln!(
                "{name}: interior max abs {:.2e} mean {:.2e} (bound {bound:.2e}) over {} px",
                cmp.interior.max_abs, cmp.interior.mean_abs, cmp.interior.pixels
            );
            if cmp.interior.max_abs > bound {
                let dir = save_artifacts(&name, &g, &c);
                panic!(
                    "{name}: {:.3e} > {bound:.3e}; images in {}",
                    cmp.interior.max_abs,
                    dir.display()
                );
            }
        }
    }
}

#[test]
fn layers_of_a_textured_scene_match_the_reference_and_leave_its_colour_alone() {
    use sheen::layers::Layer;
    use sheen::{Backend, RenderOptions, Renderer};
    let (subtexel, mipmap) = precision();
    let dir = scratch("layers");
    let path = dir.join("checker.png");
    write_png(&path, 128, 64, |x, y| checker(x, y, 8));
    let bound = subtexel_bound(subtexel, mipmap) * neighbour_range(&path) + 1e-4;
    let layers = [Layer::Depth, Layer::Normal, Layer::MaterialId];
    let render = |backend: Backend, scene: &Scene, with: bool| {
        let options = RenderOptions {
            backend,
            validate: true,
            no_cache: true,
            layers: with.then(|| layers.to_vec()),
            ..RenderOptions::default()
        };
        Renderer::new(&options)
            .expect("a renderer")
            .render(scene, Format::Exr)
            .expect("the textured scene renders")
    };
    for shading in ["flat", "gouraud", "phong"] {
        let scene = perspective_scene(&path, "trilinear", shading, 4);
        let g = render(Backend::Gpu, &scene, true);
        let c = render(Backend::Cpu, &scene, true);
        let plain = render(Backend::Gpu, &scene, false);
        assert_eq!(g.image, plain.image, "{shading}: layers changed the colour");
        let cmp = compare(&g.image, &c.image).expect("same size");
        assert!(
            cmp.interior.max_abs <= bound,
            "{shading}: colour {:.3e} > {bound:.3e}",
            cmp.interior.max_abs
        );
        // The normal layer is the geometric (interpolated) one: textures change no layer.
        let (gn, cn) = (
            g.layers.get(Layer::Normal).unwrap(),
            c.layers.get(Layer::Normal).unwrap(),
        );
        let ids = c.layers.get(Layer::MaterialId).unwrap();
        let mut worst = 0.0f64;
        let mut counted = 0;
        for y in 1..63 {
            for x in 1..95 {
                let here = ids.at(x, y)[0];
                let inside = here > 0.0
                    && [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)]
                        .iter()
                        .all(|&(a, b)| ids.at(a, b)[0] == here);
                if inside {
                    counted += 1;
                    for (u, v) in gn.at(x, y).iter().zip(&cn.at(x, y)) {
                        worst = worst.max((u - v).abs());
                    }
                }
            }
        }
        assert!(
            counted > 500 && worst <= 1e-4,
            "{shading}: normals {worst:e} over {counted} px"
        );
    }
}

/// A scene of one model from tests/data/textured (made by others, from registry packages:
/// each folder's SOURCE.md), scaled by `scale`, turned by `rotate` and raised by `lift`,
/// under its own MTL material and map.
fn real_model(path: &str, scale: f64, rotate: [f64; 3], lift: f64, shading: &str) -> Scene {
    let mesh = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/textured")
        .join(path);
    let text = format!(
        r#"
[output]
width = 96
height = 96

[ambient]
intensity = [0.3, 0.3, 0.3]

[[light]]
type = "point"
position = [3.0, 4.0, 5.0]

[[light]]
type = "directional"
direction = [1.0, -0.5, -1.0]
intensity = [0.4, 0.4, 0.4]

[[object]]
mesh = "{}"
materials = "file"
shading = "{shading}"
scale = [{scale}, {scale}, {scale}]
rotate_degrees = [{}, {}, {}]
translate = [0.0, {lift}, 0.0]
"#,
        mesh.display(),
        rotate[0],
        rotate[1],
        rotate[2]
    );
    Scene::from_toml(&text, None).expect("the model's scene parses")
}

#[test]
fn real_textured_models_match_the_reference() {
    let (subtexel, mipmap) = precision();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/textured");
    for (model, image, scale, rotate, lift) in [
        (
            "fox/fox.obj",
            "fox/fox_texture.png",
            0.03,
            [0.0, 70.0, 0.0],
            -1.2,
        ),
        (
            "bullet_torus/torus_textured.obj",
            "bullet_torus/cube.png",
            2.0,
            [50.0, 0.0, 10.0],
            0.0,
        ),
        (
            "pyglet_box/box.obj",
            "pyglet_box/pyglet.png",
            1.0,
            [25.0, 35.0, 0.0],
            0.0,
        ),
    ] {
        let bound = subtexel_bound(subtexel, mipmap) * neighbour_range(&root.join(image)) + 1e-4;
        for shading in ["flat", "gouraud", "phong"] {
            let scene = real_model(model, scale, rotate, lift, shading);
            let name = format!(
                "real-{}-{shading}",
                model.split('/').next().unwrap_or(model)
            );
            let g = gpu(&scene, Format::Exr);
            let c = cpu(&scene, Format::Exr);
            let cmp = compare(&g, &c).expect("same size");
            eprintln!(
                "{name}: interior max abs {:.2e} mean {:.2e} (bound {bound:.2e}) over {} px",
                cmp.interior.max_abs, cmp.interior.mean_abs, cmp.interior.pixels
            );
            if cmp.interior.pixels < 1000 || cmp.interior.max_abs > bound {
                let dir = save_artifacts(&name, &g, &c);
                panic!(
                    "{name}: {:.3e} > {bound:.3e} over {} px; images in {}",
                    cmp.interior.max_abs,
                    cmp.interior.pixels,
                    dir.display()
                );
            }
        }
    }
}

/// `scene` drawn by the analytic backend (its exact surfaces and coordinates) with `ss` x
/// `ss` samples a pixel.
fn analytic(scene: &Scene, ss: u32) -> Image {
    sheen::analytic::render(scene, ss).expect("the analytic backend draws built-in shapes")
}

#[test]
fn the_exact_surface_is_sampled_as_the_gpu_samples_a_tessellation_that_is_exact() {
    // The plane's map is affine, so its tessellation's coordinates are the exact ones and
    // the analytic backend's footprint (the next pixel's coordinates) is the quad's.
    let (subtexel, mipmap) = precision();
    let dir = scratch("exact");
    let path = dir.join("checker.png");
    write_png(&path, 200, 200, |x, y| checker(x, y, 8));
    let range = neighbour_range(&path);
    for (filter, mip_bits) in [("bilinear", u32::MAX), ("trilinear", mipmap)] {
        let scene = facing_plane(&path, filter, "phong", 64);
        let bound = subtexel_bound(subtexel, mip_bits) * range * 0.95 + 1e-5;
        let g = gpu(&scene, Format::Exr);
        let truth = analytic(&scene, 1);
        let cmp = compare(&g, &truth).expect("same size");
        eprintln!(
            "exact-{filter}: max abs {:.2e} (bound {bound:.2e})",
            cmp.all.max_abs
        );
        assert!(
            cmp.all.max_abs <= bound,
            "{filter}: {:.3e} > {bound:.3e}",
            cmp.all.max_abs
        );
    }
}

#[test]
fn tessellated_textured_spheres_converge_on_the_exact_one() {
    let dir = scratch("converge");
    let path = dir.join("checker.png");
    write_png(&path, 128, 64, |x, y| checker(x, y, 8));
    // One sample a pixel on both sides and the bilinear filter, whose value does not depend
    // on the footprint: what is left is the tessellation's error. (With trilinear filtering
    // the footprints differ too — the exact surface's from each pixel to the next, the
    // GPU's once per 2x2 quad — which floors the RMSE near 5e-3 here.)
    let mut scene = perspective_scene(&path, "bilinear", "phong", 1);
    scene.objects.truncate(1);
    let truth = analytic(&scene, 1);
    let mut last = f64::INFINITY;
    for s in [8, 32, 128] {
        scene.objects[0].subdivisions = s;
        let g = gpu(&scene, Format::Exr);
        let cmp = compare(&g, &truth).expect("same size");
        eprintln!("converge s={s}: interior rmse {:.3e}", cmp.interior.rmse);
        assert!(
            cmp.interior.rmse < last,
            "s = {s}: {:.3e} >= {last:.3e}",
            cmp.interior.rmse
        );
        last = cmp.interior.rmse;
    }
    assert!(
        last < 0.005,
        "at 128 subdivisions the interior RMSE is {last:.3e}"
    );
}

/// An 8-bit RGBA PNG of `w` x `h` whose texel (x, y) is `f(x, y)`.
fn write_rgba(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba(f(x, y)));
    img.save(path).expect("the test PNG is written");
}

#[test]
fn a_constant_normal_map_tilts_the_normal_by_the_hand_computed_amount() {
    // Every texel the normal (200, 128, 230) / 255 * 2 - 1 in the plane's tangent frame;
    // the plane faces the camera and a directional light along the view: the diffuse
    // term is K_d I_p n'.L with n' the normalized mapped normal and L = +z. Data maps are
    // linear: the code c reads as c / 255 exactly (c * 257 in UNORM16).
    let dir = scratch("normal");
    let path = dir.join("normal.png");
    write_png(&path, 16, 16, |_, _| [200, 128, 230]);
    let m = glam::DVec3::new(200.0, 128.0, 230.0) / 255.0 * 2.0 - glam::DVec3::ONE;
    let nl = m.normalize().z;
    let text = format!(
        r#"
[output]
width = 16
height = 16
[camera]
projection = "orthographic"
view_height = 2.0
[ambient]
intensity = [0.1, 0.1, 0.1]
[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
intensity = [0.8, 0.8, 0.8]
[[object]]
mesh = "plane"
rotate_degrees = [90.0, 0.0, 0.0]
shading = "phong"
[object.material]
ka = [1.0, 1.0, 1.0]
kd = [0.5, 0.6, 0.7]
ks = [0.0, 0.0, 0.0]
normal_texture = "{}"
texture_filter = "nearest"
"#,
        path.display()
    );
    let scene = Scene::from_toml(&text, None).unwrap();
    let want = [0.5, 0.6, 0.7].map(|kd| 0.1 + kd * 0.8 * nl);
    for (name, img) in [
        ("gpu", gpu(&scene, Format::Exr)),
        ("cpu", cpu(&scene, Format::Exr)),
        ("analytic", analytic(&scene, 1)),
    ] {
        let px = img.linear();
        for (i, texel) in px.chunks_exact(4).enumerate() {
            for c in 0..3 {
                let err = (f64::from(texel[c]) - want[c]).abs();
                assert!(
                    err < 2e-6,
                    "{name} pixel {i} channel {c}: {} vs {}",
                    texel[c],
                    want[c]
                );
            }
        }
    }
    // Untextured, the plane's own normal: n.L = 1.
    let flat = Scene::from_toml(&text.replace("normal_texture", "# normal_texture"), None).unwrap();
    let px = gpu(&flat, Format::Exr).linear();
    assert!(
        (f64::from(px[0]) - (0.1 + 0.5 * 0.8)).abs() < 2e-6,
        "{}",
        px[0]
    );
}

#[test]
fn every_mtl_map_matches_the_reference_and_cut_outs_leave_holes() {
    // A quad with map_Ka, map_Kd, map_Ks, map_Ns, map_d and norm, each its own image; flat
    // and Gouraud leave out map_Ns and the normal map (with a note), Phong applies them all.
    let (subtexel, mipmap) = precision();
    let dir = scratch("mtl");
    write_png(&dir.join("kd.png"), 64, 64, |x, y| checker(x, y, 8));
    write_png(&dir.join("ka.png"), 32, 32, |x, y| {
        [(x * 8) as u8, (y * 8) as u8, 128]
    });
    write_png(&dir.join("ks.png"), 32, 32, |x, _| [255 - (x * 8) as u8; 3]);
    write_png(&dir.join("ns.png"), 16, 16, |x, y| [((x + y) * 8) as u8; 3]);
    write_png(&dir.join("n.png"), 32, 32, |x, y| {
        [(128 + x * 3) as u8, (128 + y * 2) as u8, 220]
    });
    // Coverage in alpha: a disc cut out of the middle.
    write_rgba(&dir.join("d.png"), 64, 64, |x, y| {
        let (dx, dy) = (x as f64 - 31.5, y as f64 - 31.5);
        [255, 255, 255, if dx.hypot(dy) < 16.0 { 0 } else { 255 }]
    });
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         vn 0 0 1\nusemtl all\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl all\nKa 0.3 0.3 0.3\nKd 1 1 1\nKs 0.8 0.8 0.8\nNs 60\nillum 2\nmap_Ka ka.png\n\
         map_Kd kd.png\nmap_Ks ks.png\nmap_Ns ns.png\nmap_d d.png\nnorm n.png\n",
    )
    .unwrap();
    let range = ["kd.png", "ka.png", "ks.png"]
        .iter()
        .map(|f| neighbour_range(&dir.join(f)))
        .fold(0.0, f64::max);
    for shading in ["flat", "gouraud", "phong"] {
        let text = format!(
            r#"
[output]
width = 64
height = 64
[ambient]
intensity = [0.4, 0.4, 0.4]
[[light]]
type = "point"
position = [0.5, 0.8, 3.0]
[[object]]
mesh = "{}"
materials = "file"
shading = "{shading}"
rotate_degrees = [-25.0, 20.0, 0.0]
scale = [1.6, 1.6, 1.6]
"#,
            dir.join("quad.obj").display()
        );
        let scene = Scene::from_toml(&text, None).unwrap();
        let g = gpu(&scene, Format::Exr);
        let c = cpu(&scene, Format::Exr);
        let cmp = compare(&g, &c).expect("same size");
        // Three maps scale three parts, each within its bound.
        let bound = 3.0 * subtexel_bound(subtexel, mipmap) * range + 1e-4;
        eprintln!(
            "mtl-{shading}: interior max abs {:.2e} (bound {bound:.2e}) over {} px, {} coverage mismatches",
            cmp.interior.max_abs, cmp.interior.pixels, cmp.coverage_mismatch
        );
        assert!(
            cmp.interior.max_abs <= bound,
            "{shading}: {:.3e} > {bound:.3e}",
            cmp.interior.max_abs
        );
        // The hole: the quad's middle pixel is background on both, its ring covered.
        let alpha = |img: &Image, x: usize, y: usize| img.linear()[4 * (y * 64 + x) + 3];
        for img in [&g, &c] {
            assert_eq!(alpha(img, 32, 32), 0.0, "{shading}: the cut-out is drawn");
        }
        let covered = g.linear().chunks_exact(4).filter(|p| p[3] > 0.0).count();
        let reference = c.linear().chunks_exact(4).filter(|p| p[3] > 0.0).count();
        assert!(
            covered.abs_diff(reference) * 50 <= reference && reference > 1000,
            "{shading}: {covered} covered against {reference}"
        );
    }
}

/// A closed UV sphere as OBJ text: `n` segments around and `n / 2` rings, welded at the
/// seam and poles (texture coordinates split there), wound outwards.
fn obj_sphere(n: u32, mtl: &str) -> String {
    use std::f64::consts::PI;
    let rings = n / 2;
    let mut out = format!("mtllib {mtl}\n");
    // Positions: the north pole, the rings' points, the south pole.
    out += "v 0 1 0\n";
    for i in 1..rings {
        let theta = PI * f64::from(i) / f64::from(rings);
        for j in 0..n {
            let phi = 2.0 * PI * f64::from(j) / f64::from(n);
            out += &format!(
                "v {} {} {}\n",
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos()
            );
        }
    }
    out += "v 0 -1 0\n";
    for i in 0..=rings {
        for j in 0..=n {
            out += &format!(
                "vt {} {}\n",
                f64::from(j) / f64::from(n),
                1.0 - f64::from(i) / f64::from(rings)
            );
        }
    }
    let south = 2 + (rings - 1) * n;
    let at = |i: u32, j: u32| match i {
        0 => 1,
        _ if i == rings => south,
        _ => 2 + (i - 1) * n + j % n,
    };
    let uv = |i: u32, j: u32| 1 + i * (n + 1) + j;
    out += "usemtl holes\n";
    for i in 0..rings {
        for j in 0..n {
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let corners: Vec<String> = c
                .iter()
                // A pole is one corner, not two: its second is left out.
                .filter(|&&(ci, cj)| {
                    let pole = (i == 0 && ci == 0) || (i + 1 == rings && ci == rings);
                    !(pole && cj == j + 1)
                })
                .map(|&(ci, cj)| format!("{}/{}", at(ci, cj), uv(ci, cj)))
                .collect();
            out += &format!("f {}\n", corners.join(" "));
        }
    }
    out
}

#[test]
fn a_closed_mesh_with_holes_shows_its_back_faces_through_them() {
    // A closed sphere wound outwards (culling would leave out the back faces it can prove
    // hidden) with a map_d that cuts a checkerboard of holes: through each hole the inside
    // of the far side is seen, on the GPU as on the reference, which culls nothing.
    let (subtexel, mipmap) = precision();
    let dir = scratch("holes");
    std::fs::write(dir.join("ball.obj"), obj_sphere(32, "ball.mtl")).unwrap();
    write_png(&dir.join("kd.png"), 64, 32, |x, y| checker(x, y, 4));
    write_rgba(&dir.join("holes.png"), 64, 32, |x, y| {
        [
            255,
            255,
            255,
            if (x / 8 + y / 8) % 2 == 0 { 0 } else { 255 },
        ]
    });
    std::fs::write(
        dir.join("ball.mtl"),
        "newmtl holes\nKa 0.2 0.2 0.2\nKd 1 1 1\nKs 0.3 0.3 0.3\nNs 20\nmap_Kd kd.png\nmap_d holes.png\n",
    )
    .unwrap();
    let range = neighbour_range(&dir.join("kd.png"));
    let text = format!(
        r#"
[output]
width = 96
height = 96
[ambient]
intensity = [0.3, 0.3, 0.3]
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[object]]
mesh = "{}"
materials = "file"
shading = "phong"
rotate_degrees = [25.0, 35.0, 0.0]
scale = [1.8, 1.8, 1.8]
"#,
        dir.join("ball.obj").display()
    );
    let scene = Scene::from_toml(&text, None).unwrap();
    let g = gpu(&scene, Format::Exr);
    let c = cpu(&scene, Format::Exr);
    let cmp = compare(&g, &c).expect("same size");
    let bound = subtexel_bound(subtexel, mipmap) * range + 1e-4;
    eprintln!(
        "holes: interior max abs {:.2e} (bound {bound:.2e}), {} coverage mismatches",
        cmp.interior.max_abs, cmp.coverage_mismatch
    );
    if cmp.interior.max_abs > bound || cmp.coverage_mismatch * 100 > cmp.all.pixels {
        let dir = save_artifacts("holes", &g, &c);
        panic!(
            "{:.3e} > {bound:.3e} or {} coverage mismatches; images in {}",
            cmp.interior.max_abs,
            cmp.coverage_mismatch,
            dir.display()
        );
    }
}

#[test]
fn anisotropic_filtering_is_closer_to_the_box_filtered_truth_at_a_grazing_angle_and_off_by_default()
{
    // A checker plane seen at a grazing angle: trilinear filtering takes the LOD from the
    // footprint's long axis and blurs the far checks; texture_anisotropy = 16 samples along
    // it and keeps more of them. 1 is the default and changes no byte; the f64 reference
    // samples isotropically whatever the value (its image does not change).
    let checker = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/textures/checker.png");
    let scene = |anisotropy: Option<f64>| {
        let key = anisotropy.map_or(String::new(), |a| format!("texture_anisotropy = {a:.1}\n"));
        let text = format!(
            r#"
[output]
width = 128
height = 96
[ambient]
intensity = [0.3, 0.3, 0.3]
[[light]]
type = "directional"
direction = [0.0, -1.0, -0.3]
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
translate = [0.0, -0.6, 0.0]
shading = "phong"
[object.material]
kd = [1.0, 1.0, 1.0]
ks = [0.0, 0.0, 0.0]
kd_texture = "{}"
{key}"#,
            checker.display()
        );
        Scene::from_toml(&text, None).expect("the scene parses")
    };
    let plain = gpu(&scene(None), Format::Png);
    assert_eq!(plain.rgba8(), gpu(&scene(Some(1.0)), Format::Png).rgba8());
    let sharp = gpu(&scene(Some(16.0)), Format::Png);
    // Against the map box-filtered over each pixel (the analytic backend, 8 x 8 samples a
    // pixel, each with its own small footprint): anisotropic filtering is the closer.
    let truth = analytic(&scene(None), 8);
    let error = |anisotropy: Option<f64>| {
        let img = gpu(&scene(anisotropy), Format::Exr);
        compare(&img, &truth).expect("same size").interior.rmse
    };
    let (blurred, kept) = (error(None), error(Some(16.0)));
    eprintln!("grazing plane, interior RMSE against ss 8: trilinear {blurred:.4}, anisotropic 16 {kept:.4}");
    assert!(kept < 0.9 * blurred, "{kept} against {blurred}");
    assert_ne!(sharp.rgba8(), plain.rgba8());
    assert_eq!(
        cpu(&scene(Some(16.0)), Format::Png),
        cpu(&scene(None), Format::Png)
    );
    // Out of range is named.
    let e = Scene::from_toml(
        "[[object]]\nmesh = \"sphere\"\n[object.material]\ntexture_anisotropy = 32.0\n",
        None,
    )
    .and_then(|s| s.validate())
    .unwrap_err()
    .to_string();
    assert!(e.contains("texture_anisotropy") && e.contains("32"), "{e}");
}
