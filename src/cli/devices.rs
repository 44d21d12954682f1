//! `sheen devices`: the Vulkan devices the loader sees, or the time to open one.

use anyhow::{anyhow, Result};
use std::time::Instant;

#[derive(clap::Args)]
pub struct DevicesArgs {
    /// Also create the instance and device as rendering does, and print how long that
    /// took from the process's start: the floor under any first image.
    #[arg(long)]
    open: bool,
    /// With --open: then draw one triangle with the least pipeline and wait for it, and
    /// print how long that took from the process's start too: the floor under any first
    /// image drawn (on lavapipe a first draw compiles, whatever the shaders).
    #[arg(long, requires = "open")]
    draw: bool,
    /// With --open: pick the first device whose name contains NAME (also SHEEN_DEVICE).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
}

pub fn exec(args: DevicesArgs, process_start: Instant) -> Result<()> {
    if args.open {
        return open(args, process_start);
    }
    let devices = sheen::gpu::list_devices()?;
    if devices.is_empty() {
        return Err(anyhow!("the Vulkan loader sees no device: install mesa-vulkan-drivers (lavapipe) or your GPU's driver"));
    }
    for d in devices {
        println!(
            "{}\t{}\tVulkan {}\t{}",
            d.name,
            d.kind,
            d.api_version,
            if d.usable {
                "usable"
            } else {
                "unusable: needs Vulkan 1.3"
            }
        );
    }
    Ok(())
}

/// `devices --open [--draw]`: the device's name and the times from the process's start.
fn open(args: DevicesArgs, process_start: Instant) -> Result<()> {
    let ctx = sheen::gpu::core::Context::new(&sheen::gpu::ContextOptions {
        device: args.device,
        ..Default::default()
    })?;
    let opened = process_start.elapsed().as_secs_f64() * 1e3;
    if args.draw {
        ctx.draw_least()?;
    }
    println!("{}", ctx.info().name);
    println!("opened in {opened:.3} ms");
    if args.draw {
        println!(
            "drew in {:.3} ms",
            process_start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
