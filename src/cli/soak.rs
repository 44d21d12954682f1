//! `sheen soak`: one renderer, many varied renders from several threads, and what must stay
//! flat, block by block; exit status 1 if a probe changed or an object outlived its render.

use super::{Failed, MemoryArg};
use anyhow::Result;
use sheen::image::{check_writable, write_atomic};
use sheen::soak::{SoakBlock, SoakOptions};
use sheen::{Backend, RenderOptions, Renderer};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SoakArgs {
    /// Renders in all.
    #[arg(long, default_value_t = 10_000)]
    renders: u64,
    /// Threads rendering at once with the one renderer.
    #[arg(long, default_value_t = 4)]
    threads: usize,
    /// Renders per block; the figures are taken and printed between blocks.
    #[arg(long, default_value_t = 1_000)]
    block: u64,
    /// Write every block's figures here as JSON.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Draw memory and time against renders here (SVG for .svg, else PNG).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// The renderer (the CPU backends have no device objects to count).
    #[arg(long, default_value = "gpu", value_parser = ["gpu", "cpu"])]
    backend: String,
    /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// GPU memory path [default: SHEEN_MEMORY, else auto].
    #[arg(long, value_enum)]
    memory: Option<MemoryArg>,
    /// Keep no prepared scene between renders: every render prepares its scene afresh, so
    /// the run exercises creating and freeing device objects on every render.
    #[arg(long)]
    no_keep: bool,
}

pub fn exec(args: SoakArgs) -> Result<()> {
    for f in args.report.iter().chain(&args.plot) {
        check_writable(f)?;
    }
    let renderer = Renderer::new(&RenderOptions {
        backend: Backend::parse(&args.backend).unwrap_or_default(),
        device: args.device.clone(),
        memory: args.memory.map(MemoryArg::path),
        keep_scenes: args.no_keep.then_some(0),
        ..RenderOptions::default()
    })?;
    let options = SoakOptions {
        renders: args.renders,
        threads: args.threads,
        block: args.block,
    };
    println!(
        "sheen soak: {} renders from {} threads on {}, figures every {}",
        args.renders,
        args.threads,
        renderer.device_name(),
        args.block
    );
    let report = sheen::soak::run(&renderer, &options, |b| println!("{}", line(b)))?;
    if let Some(r) = &args.report {
        write_atomic(r, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if let Some(p) = &args.plot {
        sheen::tools::soak_plot::write(&report, p)?;
    }
    if let Some(g) = report.resident_growth_kib() {
        println!(
            "resident memory after the last block against the first: {:+.1} MiB",
            g as f64 / 1024.0
        );
    }
    report
        .check()
        .map_err(|e| Failed(format!("soak: {e}")).into())
}

fn line(b: &SoakBlock) -> String {
    let resident = b
        .resident_kib
        .map_or("-".into(), |k| format!("{:.1} MiB", k as f64 / 1024.0));
    let device = match b.live {
        Some(l) => format!(
            "{} scenes kept, {} buffers, {} images, {} pipelines ({} kept), {} fences, {:.1} MiB allocated of {:.1}",
            b.kept_scenes.map_or(0, |k| k.0),
            l.buffers,
            l.images,
            l.pipelines,
            b.kept_pipelines.unwrap_or(0),
            l.fences,
            l.allocated_bytes as f64 / (1 << 20) as f64,
            l.device_memory_bytes as f64 / (1 << 20) as f64
        ),
        None => "no device objects".into(),
    };
    format!(
        "{:>9} renders: {resident} resident; {device}; {:.2} ms a render; probe {}",
        b.renders,
        b.median_ms,
        if b.probe_identical {
            "identical"
        } else {
            "CHANGED"
        }
    )
}
