//! Builds a scene in code (no TOML), renders it on the GPU and on the f64 reference, and
//! checks that they agree — the loop an engine or a test harness runs.
//!
//! `cargo run --release --example render_in_code [OUT.png]`

use sheen::compare::compare;
use sheen::image::Format;
use sheen::scene::{Light, Material, Object, Output, Shading, SpecularModel};
use sheen::{Backend, RenderOptions, Renderer, Scene};

fn main() -> Result<(), sheen::Error> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "render_in_code.png".into());
    let mut scene = Scene {
        output: Output {
            width: 320,
            height: 200,
            background: [0.02, 0.02, 0.05],
            ..Output::default()
        },
        lights: vec![
            Light::Point {
                position: [2.0, 3.0, 4.0],
                intensity: [1.0, 0.95, 0.9],
                attenuation: [1.0, 0.0, 0.01],
                shadows: false,
            },
            Light::Directional {
                direction: [-1.0, -0.5, -0.8],
                intensity: [0.2, 0.25, 0.35],
                shadows: false,
            },
        ],
        ..Scene::default()
    };
    for (i, shading) in Shading::ALL.into_iter().enumerate() {
        scene.objects.push(Object {
            shading,
            subdivisions: 16,
            translate: [-2.2 + 2.2 * i as f64, 0.0, 0.0],
            material: Material {
                kd: [0.2, 0.5, 0.8],
                specular: SpecularModel::Blinn,
                shininess: 64.0,
                ..Material::default()
            },
            ..Object::new("torus")
        });
        scene
            .objects
            .last_mut()
            .expect("just pushed")
            .rotate_degrees = [60.0, 0.0, 0.0];
    }
    scene.validate()?;

    // One renderer, many renders: the device is created once.
    let gpu = Renderer::new(&RenderOptions::default())?;
    let cpu = Renderer::new(&RenderOptions {
        backend: Backend::Cpu,
        ..RenderOptions::default()
    })?;
    let a = gpu.render(&scene, Format::Exr)?;
    let b = cpu.render(&scene, Format::Exr)?;
    let c = compare(&a.image, &b.image)?;
    println!(
        "{} triangles on {}: GPU {:.2} ms (timestamps), interior max abs error vs the f64 reference {:.2e}",
        a.report.triangles,
        a.report.device,
        a.report.timings_ms.gpu.unwrap_or(f64::NAN),
        c.interior.max_abs
    );
    // Pixels are plain slices: 8-bit RGBA for PNG targets, f32 RGBA for EXR.
    let png = gpu.render(&scene, Format::Png)?.image;
    if let sheen::image::Pixels::Rgba8(bytes) = &png.pixels {
        let covered = bytes.chunks_exact(4).filter(|p| p[3] > 0).count();
        println!("{covered} of {} pixels covered", png.len());
    }
    png.save(out.as_ref())?;
    println!("wrote {out}");
    if c.interior.max_abs > 1e-4 {
        return Err(sheen::Error::Usage(format!(
            "GPU and reference disagree by {:.2e}",
            c.interior.max_abs
        )));
    }
    Ok(())
}
