//! `sheen study SCENE --out DIR` (sharded with `--shard`), and `study merge`.

use super::{MemoryArg, ShadingArg, ShardArgs};
use anyhow::{anyhow, Result};
use clap::Subcommand;
use sheen::study::{Diagrams, StudyOverrides};
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    action: Option<StudyAction>,
    /// Scene file (TOML) of built-in shapes; its `[study]` table sets the sweep.
    #[arg(required = true)]
    scene: Option<PathBuf>,
    /// Folder for study.csv, study.json, study.png, study.svg and the images.
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// Techniques, e.g. `flat,phong` (overrides study.shading).
    #[arg(long, value_enum, value_delimiter = ',')]
    shading: Option<Vec<ShadingArg>>,
    /// Subdivisions, e.g. `8,16,32` (overrides study.subdivisions).
    #[arg(long, value_delimiter = ',')]
    subdivisions: Option<Vec<u32>>,
    /// Distributed-light samples, e.g. `1,16,256` (overrides study.samples).
    #[arg(long, value_delimiter = ',')]
    samples: Option<Vec<u32>>,
    /// MSAA counts, e.g. `1,4` (overrides study.msaa).
    #[arg(long, value_delimiter = ',')]
    msaa: Option<Vec<u32>>,
    /// Timed frames per point (overrides study.frames).
    #[arg(long)]
    frames: Option<u32>,
    /// Ground truth supersampling (overrides study.ss).
    #[arg(long)]
    ss: Option<u32>,
    /// The error metric of the diagram, the front and the summary (overrides
    /// study.metric): rmse, interior_rmse, psnr, interior_psnr, max_abs, flip,
    /// interior_flip, or `all` for one diagram per metric as well.
    #[arg(long, value_name = "METRIC")]
    metric: Option<String>,
    /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// Enable the Vulkan validation layer (also SHEEN_VALIDATE=1).
    #[arg(long)]
    validate: bool,
    /// GPU memory path [default: SHEEN_MEMORY, else auto].
    #[arg(long, value_enum)]
    memory: Option<MemoryArg>,
    #[command(flatten)]
    shard: ShardArgs,
}

#[derive(Subcommand)]
enum StudyAction {
    /// Merge the shards of a study into one study.csv, study.json and diagram.
    Merge {
        /// The shards' --out folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged study goes [default: the first DIR].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The metric of the diagram, the front and the summary (as `study --metric`).
        #[arg(long, value_name = "METRIC")]
        metric: Option<String>,
    },
}

pub fn exec(args: StudyArgs) -> Result<()> {
    if let Some(StudyAction::Merge { dirs, out, metric }) = args.action {
        return merge(&dirs, out, metric.as_deref());
    }
    let (scene, out) = args
        .scene
        .zip(args.out)
        .ok_or_else(|| anyhow!("sheen study: SCENE and --out DIR are both needed"))?;
    let scene_data = Scene::load(&scene)?;
    let (metric, diagrams) = Diagrams::from_metric(args.metric.as_deref())?;
    let overrides = StudyOverrides {
        shading: args
            .shading
            .map(|v| v.into_iter().map(ShadingArg::shading).collect()),
        subdivisions: args.subdivisions,
        samples: args.samples,
        msaa: args.msaa,
        frames: args.frames,
        ss: args.ss,
        metric,
    };
    let study = overrides.apply(&scene_data.study.clone().unwrap_or_default());
    let options = RenderOptions {
        backend: Backend::Gpu,
        validate: args.validate,
        device: args.device,
        memory: args.memory.map(MemoryArg::path),
        ..RenderOptions::default()
    };
    match args.shard.get()? {
        Some(s) => shard(&scene_data, &study, &out, &options, s, args.shard.force),
        None => run(&scene_data, &study, &out, &options, diagrams),
    }
}

/// `study merge DIR...`.
fn merge(dirs: &[PathBuf], out: Option<PathBuf>, metric: Option<&str>) -> Result<()> {
    let (metric, diagrams) = Diagrams::from_metric(metric)?;
    let out = out.unwrap_or_else(|| dirs[0].clone());
    let m = sheen::shard::study::merge(dirs, &out, metric, diagrams)?;
    println!(
        "sheen: merged {} points of {} shards on {} ({}x{}); wrote {}",
        m.outcome.points.len(),
        m.shards,
        m.outcome.device,
        m.outcome.width,
        m.outcome.height,
        m.out.join("study.png").display()
    );
    print!("{}", sheen::study::summary_text(&m.outcome));
    Ok(())
}

/// `sheen study`: one GPU renderer for every point, a progress bar, the summary at the end.
fn run(
    scene: &Scene,
    study: &sheen::scene::Study,
    out: &Path,
    options: &RenderOptions,
    diagrams: Diagrams,
) -> Result<()> {
    let renderer = Renderer::new(options)?;
    let bar = super::progress_bar(1, "{bar:40} {pos}/{len} {elapsed} {msg}");
    let outcome = sheen::study::run(scene, study, &renderer, out, diagrams, &mut |p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(p.label.to_string());
    });
    bar.finish_and_clear();
    let outcome = outcome?;
    println!(
        "sheen: studied {} points on {} ({}x{}; ground truth {:.0} ms); wrote {}",
        outcome.points.len(),
        outcome.device,
        outcome.width,
        outcome.height,
        outcome.ground_truth_ms,
        out.join("study.png").display()
    );
    print!("{}", sheen::study::summary_text(&outcome));
    Ok(())
}

/// `study --shard`: this shard's points, with a progress bar.
fn shard(
    scene: &Scene,
    study: &sheen::scene::Study,
    out: &Path,
    options: &RenderOptions,
    shard: sheen::shard::Shard,
    force: bool,
) -> Result<()> {
    let bar = indicatif::ProgressBar::new(1);
    let run = sheen::shard::study::run(scene, study, options, out, shard, force, &mut |p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
    });
    bar.finish_and_clear();
    println!("{}", run?.line("points"));
    Ok(())
}
