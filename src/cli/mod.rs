//! The `sheen` front end: one file per subcommand, each with its arguments and one `exec`
//! that maps them to library calls and prints the result. What is shared between them is
//! here: the value enums, the `--shard` and layer flags, the printing of reports and the
//! [`Failed`] error that makes a check's exit status 1.

pub mod bench;
pub mod compare;
pub mod devices;
pub mod render;
pub mod soak;
pub mod study;
pub mod test;

use anyhow::Result;
use clap::ValueEnum;
use sheen::scene::Shading;
use sheen::{Backend, MemoryPath};
use std::time::Instant;

#[derive(Clone, Copy, ValueEnum)]
pub enum BackendArg {
    Gpu,
    Cpu,
    Analytic,
}

impl BackendArg {
    pub fn backend(self) -> Backend {
        match self {
            BackendArg::Gpu => Backend::Gpu,
            BackendArg::Cpu => Backend::Cpu,
            BackendArg::Analytic => Backend::Analytic,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum MemoryArg {
    /// Host memory on a CPU device (lavapipe), staged on every other.
    Auto,
    /// Staged upload, optimal-tiled target, copy to a readback buffer (the GPU path).
    Staged,
    /// Written and read in place in host-visible memory.
    Host,
}

impl MemoryArg {
    pub fn path(self) -> MemoryPath {
        match self {
            MemoryArg::Auto => MemoryPath::Auto,
            MemoryArg::Staged => MemoryPath::Staged,
            MemoryArg::Host => MemoryPath::Host,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ShadingArg {
    Flat,
    Gouraud,
    Phong,
}

impl ShadingArg {
    pub fn shading(self) -> Shading {
        match self {
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Gouraud => Shading::Gouraud,
            ShadingArg::Phong => Shading::Phong,
        }
    }
}

/// `--shard` and `--force`, on `render`, `study` and `test` (see docs/cluster.md).
#[derive(clap::Args)]
pub struct ShardArgs {
    /// Do shard I of N (0-based, e.g. 2/8) of the frames, scenes, study points or test
    /// cases, or `auto` to read Slurm's, a Kubernetes Indexed Job's or GitLab's variables.
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
    /// With --shard: redo units an earlier run of the shard already did.
    #[arg(long, requires = "shard")]
    pub force: bool,
}

impl ShardArgs {
    pub fn get(&self) -> Result<Option<sheen::shard::Shard>> {
        Ok(self
            .shard
            .as_deref()
            .map(sheen::shard::Shard::parse)
            .transpose()?)
    }
}

/// A check that ran and failed: exit status 1, where usage and I/O errors of `compare` and
/// `test` exit with 2.
#[derive(Debug)]
pub struct Failed(pub String);

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Failed {}

/// A progress bar in `template`, or the default one where the template does not parse.
/// `--gpu-timeout`'s value: seconds, at least 0.
pub fn seconds(s: &str) -> std::result::Result<std::time::Duration, String> {
    sheen::render::parse_seconds(s).ok_or_else(|| format!("{s:?}: expected seconds, at least 0"))
}

pub fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

pub fn print_explain(report: &sheen::report::Report) {
    match &report.explain {
        Some(e) => print!("{}", e.text(&report.pipelines)),
        None => println!(
            "--explain: the {} backend builds no GPU resources",
            report.backend
        ),
    }
    print!("{}", report.notes_text());
}

/// One `sheen: warning: ` line on standard error per thing loading let through.
pub fn print_warnings(report: &sheen::report::Report) {
    for w in &report.warnings {
        eprintln!("sheen: warning: {w}");
    }
}

/// What the `sheen: wrote ...` line says of a rendered image; the time runs to when the line
/// is printed, after the file is written.
pub struct Done {
    summary: String,
    start: Instant,
}

impl Done {
    pub fn new(r: &sheen::report::Report, start: Instant) -> Self {
        Done {
            summary: format!(
                "{}x{}, {} triangles, {} on {}",
                r.width, r.height, r.triangles, r.backend, r.device
            ),
            start,
        }
    }

    pub fn line(&self, out: impl std::fmt::Display) -> String {
        format!(
            "sheen: wrote {out} ({}, {:.1} ms)",
            self.summary,
            self.start.elapsed().as_secs_f64() * 1e3
        )
    }
}
