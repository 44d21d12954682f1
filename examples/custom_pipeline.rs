//! An engine adding its own shader through sheen's Vulkan layer (`sheen::gpu::core`),
//! without the scene model: a full-screen gradient drawn offscreen and read back.
//!
//! The GLSL lives in `examples/shaders/`; sheen's build script compiles it with glslang at
//! build time, as it does sheen's own shaders.
//!
//! `cargo run --release --example custom_pipeline [OUT.png]`

use sheen::gpu::core::{vk, Context, DrawCall, PipelineSpec, ShaderPipeline, Target};
use sheen::gpu::ContextOptions;

mod spirv {
    #![allow(dead_code)]
    include!(concat!(env!("OUT_DIR"), "/example_shaders.rs"));
}

fn main() -> Result<(), sheen::Error> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "custom_pipeline.png".into());
    let validate = std::env::var("SHEEN_VALIDATE").is_ok_and(|v| v == "1");
    let ctx = Context::new(&ContextOptions {
        validate,
        ..ContextOptions::default()
    })?;
    let format = vk::Format::R8G8B8A8_UNORM;
    let pipeline = ShaderPipeline::new(
        &ctx,
        &PipelineSpec {
            vertex: spirv::GRADIENT_VERT,
            fragment: spirv::GRADIENT_FRAG,
            color_format: format,
            vertex_stride: 0,
            attributes: vec![],
            push_constant_bytes: 16,
        },
    )?;
    let mut target = Target::new(&ctx, 256, 256, format)?;
    let tint: [f32; 4] = [1.0, 0.8, 0.6, 1.0];
    let push: Vec<u8> = tint.iter().flat_map(|f| f.to_ne_bytes()).collect();
    let image = ctx.draw(
        &mut target,
        [0.0, 0.0, 0.0, 1.0],
        &[DrawCall {
            pipeline: &pipeline,
            vertices: None,
            vertex_count: 3,
            push_constants: &push,
        }],
    )?;
    // The gradient's red channel grows left to right: check it, as an engine's test would.
    let (left, right) = (image.pixel(8, 128)[0], image.pixel(247, 128)[0]);
    if !(left < 0.1 && right > 0.9) {
        return Err(sheen::Error::Usage(format!(
            "unexpected gradient: red {left} at the left, {right} at the right"
        )));
    }
    let messages = ctx.take_messages();
    if !messages.is_empty() {
        return Err(sheen::Error::Validation(messages));
    }
    image.save(out.as_ref())?;
    println!(
        "{} drew {}x{} with its own pipeline; wrote {out}",
        ctx.info().name,
        image.width,
        image.height
    );
    Ok(())
}
