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
    let (subtexel, mipmap) = gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision();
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
    let (subtexel, mipmap) = gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision();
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
    let (subtexel, mipmap) = gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision();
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
    let (subtexel, mipmap) = gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision();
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
    let (subtexel, mipmap) = gpu_renderer()
        .gpu()
        .expect("a GPU renderer")
        .texture_precision();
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
