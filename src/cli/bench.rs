//! `sheen bench`: where a frame's time goes, and optionally the scaling table, threads and
//! layer costs.

use super::MemoryArg;
use anyhow::Result;
use sheen::image::{check_writable, write_atomic};
use sheen::layers::Layer;
use sheen::{RenderOptions, Scene};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene file (TOML); without it, the built-in default scene.
    scene: Option<PathBuf>,
    /// Frames measured per configuration (after 3 warm-up frames).
    #[arg(long, default_value_t = 30)]
    frames: usize,
    /// Write the JSON report here.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// Also time a sphere from 1e3 to 1e7 triangles and 256^2 to 4096^2 pixels and fit
    /// the log-log slope per axis.
    #[arg(long)]
    scaling: bool,
    /// With --scaling: stop the triangle axis at this many triangles.
    #[arg(long, default_value_t = 1e7)]
    max_triangles: f64,
    /// Also measure N threads rendering at once with one shared renderer, against one.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// GPU memory path [default: SHEEN_MEMORY, else auto].
    #[arg(long, value_enum)]
    memory: Option<MemoryArg>,
    /// Also measure what each of these output layers costs per frame, alone and all
    /// together, against colour alone (e.g. depth,normal,object_id).
    #[arg(long, value_name = "LIST")]
    layers: Option<String>,
}

pub fn exec(args: BenchArgs, process_start: Instant) -> Result<()> {
    let layers = args.layers.as_deref().map(Layer::parse_list).transpose()?;
    let t = Instant::now();
    let scene = match &args.scene {
        Some(p) => Scene::load(p)?,
        None => Scene::default_scene(),
    };
    let scene_load_ms = t.elapsed().as_secs_f64() * 1e3;
    if let Some(r) = &args.report {
        check_writable(r)?;
    }
    let options = sheen::bench::BenchOptions {
        scene_load_ms,
        frames: args.frames.max(1),
        device: args.device.clone(),
        validate: RenderOptions::default().validation_enabled(),
        memory: RenderOptions {
            memory: args.memory.map(MemoryArg::path),
            ..RenderOptions::default()
        }
        .memory_path()?,
        floor_command: std::env::current_exe().ok(),
        ..Default::default()
    };
    let result = sheen::bench::run(&scene, &options, process_start)?;
    print!("{}", result.table());
    let mut json = serde_json::to_value(&result)?;
    if args.scaling {
        let s = sheen::bench::scaling_table(&options, args.max_triangles, |line| {
            eprintln!("sheen: {line}")
        })?;
        print!("{}", s.table());
        json["scaling"] = serde_json::to_value(&s)?;
    }
    if let Some(n) = args.threads {
        let t = sheen::bench::threads(&scene, &options, n)?;
        print!("{}", t.line());
        json["threads"] = serde_json::to_value(&t)?;
    }
    if let Some(layers) = layers.filter(|l| !l.is_empty()) {
        let l = sheen::bench::layer_costs(&scene, &options, &layers)?;
        print!("{}", l.table());
        json["layers"] = serde_json::to_value(&l)?;
    }
    if let Some(r) = args.report {
        write_atomic(&r, serde_json::to_string_pretty(&json)?.as_bytes())?;
    }
    Ok(())
}
