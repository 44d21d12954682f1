//! `sheen soak`: one renderer, one of the loops people write around `render` (or each in
//! turn), and what must stay flat, block by block; exit status 1 if a probe changed,
//! anything grew after the warm-up or an object outlived its render.

use super::{Failed, MemoryArg};
use anyhow::Result;
use sheen::image::{check_writable, write_atomic};
use sheen::soak::{Pattern, SoakBlock, SoakOptions, SoakReport};
use sheen::{Backend, RenderOptions, Renderer};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SoakArgs {
    /// The loop: one, kept, evicted, textured, mixed, or all of them in turn (each with a
    /// renderer of its own).
    #[arg(long, default_value = "mixed", value_parser = ["one", "kept", "evicted", "textured", "mixed", "all"])]
    pattern: String,
    /// Renders in all (for `all`: of each pattern).
    #[arg(long, default_value_t = 10_000)]
    renders: u64,
    /// Threads rendering at once with the one renderer [default: the pattern's: 1 for one,
    /// 4 for mixed, else 2].
    #[arg(long)]
    threads: Option<usize>,
    /// Renders per block; the figures are taken and printed between blocks.
    #[arg(long, default_value_t = 1_000)]
    block: u64,
    /// Renders before the steady state the later blocks are judged against [default: two
    /// of the pattern's cycles or a tenth of the run, whichever is longer].
    #[arg(long)]
    warmup: Option<u64>,
    /// Write every block's figures here as JSON (a list, one entry per pattern run).
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Draw memory, live objects and kept counts against renders here (SVG for .svg, else
    /// PNG).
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
    let patterns: Vec<Pattern> = match Pattern::parse(&args.pattern) {
        Some(p) => vec![p],
        None => Pattern::ALL.to_vec(),
    };
    let mut reports = Vec::new();
    let mut failures = Vec::new();
    for pattern in patterns {
        let renderer = Renderer::new(&RenderOptions {
            backend: Backend::parse(&args.backend).unwrap_or_default(),
            device: args.device.clone(),
            memory: args.memory.map(MemoryArg::path),
            keep_scenes: args.no_keep.then_some(0),
            ..RenderOptions::default()
        })?;
        let options = SoakOptions {
            pattern,
            renders: args.renders,
            threads: args.threads,
            block: args.block,
            warmup: args.warmup,
        };
        println!(
            "sheen soak {}: {} renders from {} threads on {}, figures every {}, judged after {}",
            pattern.name(),
            args.renders,
            args.threads.unwrap_or(pattern.threads()),
            renderer.device_name(),
            args.block,
            args.warmup.unwrap_or(options.default_warmup())
        );
        let report = sheen::soak::run(&renderer, &options, |b| println!("{}", line(b)))?;
        if let Some(g) = report.resident_growth_kib() {
            let steady = report.steady().map_or(0, |b| b.renders);
            let last = report.blocks.last().map_or(0, |b| b.renders);
            println!(
                "resident memory after the last block against after {steady} renders: {:+.2} MiB ({:+.2} MiB per 100,000 renders)",
                g as f64 / 1024.0,
                g as f64 / 1024.0 * 1e5 / (last - steady).max(1) as f64
            );
        }
        match report.check() {
            Ok(()) => println!("{}: passed", pattern.name()),
            Err(e) => {
                println!("{}: FAILED: {e}", pattern.name());
                failures.push(format!("{}: {e}", pattern.name()));
            }
        }
        reports.push(report);
    }
    write_outputs(&args, &reports)?;
    match failures.first() {
        None => Ok(()),
        Some(_) => Err(Failed(format!("soak {}", failures.join("; "))).into()),
    }
}

fn write_outputs(args: &SoakArgs, reports: &[SoakReport]) -> Result<()> {
    if let Some(r) = &args.report {
        write_atomic(r, serde_json::to_string_pretty(reports)?.as_bytes())?;
    }
    if let Some(p) = &args.plot {
        sheen::tools::soak_plot::write(reports, p)?;
    }
    Ok(())
}

fn line(b: &SoakBlock) -> String {
    let s = &b.stats;
    let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
    let kib = |k: Option<u64>| k.map_or("-".into(), |k| format!("{:.1} MiB", k as f64 / 1024.0));
    let resident = format!("{} resident, {} heap", kib(s.resident_kib), kib(s.heap_kib));
    let device = match s.live {
        Some(l) => format!(
            "{} scenes kept ({:.1} MiB), {} pipelines kept, {} built; alive: {} buffers, {} images, {} pipelines, {} descriptor pools, {} fences, {:.1} MiB allocated of {:.1}",
            s.kept_scenes,
            mib(s.kept_scene_bytes),
            s.kept_pipelines.unwrap_or(0),
            s.pipelines_built.unwrap_or(0),
            l.buffers,
            l.images,
            l.pipelines,
            l.descriptor_pools,
            l.fences,
            mib(l.allocated_bytes),
            mib(l.device_memory_bytes)
        ),
        None => "no device objects".into(),
    };
    format!(
        "{:>9} renders: {resident}; {device}; {:.2} ms a render; probe {}",
        b.renders,
        b.median_ms,
        if b.probe_identical {
            "identical"
        } else {
            "CHANGED"
        }
    )
}
