//! The least first draw a device can do: what any renderer's first image costs above
//! creating the device, whatever its shaders.
//!
//! Why measure it: on lavapipe a first draw compiles (a one-triangle pipeline's first draw
//! takes about 10 ms more than its later ones), so the instance-and-device floor alone
//! understates what a first image must cost. `sheen devices --open --draw` times this, and
//! `sheen bench` reports the first image above both floors (docs/performance.md, "The
//! first image against the driver's floor").

use super::commands::Commands;
use super::context::Device;
use super::core::{PipelineSpec, ShaderPipeline, Target};
use super::pass::{Pass, Readback};
use super::shaders;
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// The target's side in pixels.
const SIDE: u32 = 8;

/// Builds the least pipeline (a full-target triangle of one colour, no vertex buffer, no
/// descriptors, no depth), draws it once, waits, and returns the pixels: tightly packed
/// RGBA8 rows of an 8x8 target.
pub(crate) fn least_draw(device: &Arc<Device>) -> Result<Vec<u8>> {
    let format = vk::Format::R8G8B8A8_UNORM;
    let pipeline = ShaderPipeline::on(
        device,
        &PipelineSpec {
            vertex: shaders::LEAST_VERT,
            fragment: shaders::LEAST_FRAG,
            color_format: format,
            vertex_stride: 0,
            attributes: vec![],
            push_constant_bytes: 0,
        },
    )?;
    let target = Target::on(device, SIDE, SIDE, format)?;
    let mut commands = Commands::new(device)?;
    let recording = commands.begin()?;
    let cb = recording.raw();
    let pass = Pass {
        target: target.image(),
        msaa: None,
        depth: None,
        clear: [0.0; 4],
        readback: Readback::Copy(target.readback()),
        timestamps: None,
        passes: 1,
    };
    pass.record(device, cb, |_| {
        // SAFETY: the pipeline renders to the target's format and reads no buffer.
        unsafe {
            device
                .raw
                .cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline.raw());
            device.raw.cmd_draw(cb, 3, 1, 0, 0);
        }
    });
    recording.submit()?;
    commands.wait()?;
    Ok(target.readback().mapped().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::ContextOptions;

    /// What shaders/least.frag writes over every pixel: opaque black, against a clear to
    /// transparent black.
    const COLOUR: [u8; 4] = [0, 0, 0, 255];

    /// The draw must really run, or the time measured is not a draw's: a recording without
    /// it leaves the clear colour. The validation layer sees the whole of it.
    #[test]
    fn the_least_draw_covers_its_target_and_is_valid() {
        let device = Device::new(&ContextOptions {
            validate: true,
            ..Default::default()
        })
        .expect("a Vulkan device with validation");
        let pixels = least_draw(&device).expect("the least draw");
        assert_eq!(pixels.len(), (SIDE * SIDE * 4) as usize);
        for (i, px) in pixels.chunks(4).enumerate() {
            assert_eq!(px, COLOUR, "pixel {i}");
        }
        let messages = device.take_messages();
        assert!(messages.is_empty(), "{messages:?}");
    }
}
