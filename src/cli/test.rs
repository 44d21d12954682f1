//! `sheen test DIR`: the golden suite (sharded with `--shard`), and `test merge`.

use super::{Failed, MemoryArg, ShardArgs};
use anyhow::{anyhow, Context as _, Result};
use clap::Subcommand;
use sheen::golden::BlessMode;
use sheen::image::{check_writable, write_atomic};
use sheen::suite::Case;
use sheen::tools::html_report;
use sheen::{Backend, RenderOptions, Renderer};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct TestArgs {
    #[command(subcommand)]
    action: Option<TestAction>,
    /// The suite's folder.
    dir: Option<PathBuf>,
    /// Write missing or changed goldens instead of failing (also SHEEN_BLESS=1); MODE
    /// `missing` writes only absent goldens, `changed` rewrites only failing ones, `all`
    /// rewrites every one (SHEEN_BLESS takes the same words). `--bless=MODE` and
    /// `--bless MODE` both work; a word after a bare `--bless` that is no mode is the
    /// folder (`--bless suite`).
    #[arg(long, value_name = "MODE", num_args = 0..=1)]
    bless: Option<Option<String>>,
    /// Write a JUnit XML report here.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write an HTML report (index.html and its images) into this folder.
    #[arg(long, value_name = "REPORT_DIR")]
    html: Option<PathBuf>,
    /// Where actual/expected/diff images of failures go.
    #[arg(long, value_name = "DIR", default_value = "sheen-artifacts")]
    artifacts: PathBuf,
    /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// Render with the f64 CPU reference instead of the GPU.
    #[arg(long)]
    cpu: bool,
    /// GPU memory path [default: SHEEN_MEMORY, else auto].
    #[arg(long, value_enum)]
    memory: Option<MemoryArg>,
    /// Fail a case whose GPU wait takes longer than SECONDS, and open the device again
    /// (0: wait for ever) [default: SHEEN_GPU_TIMEOUT, else 120].
    #[arg(long, value_name = "SECONDS", value_parser = super::seconds)]
    gpu_timeout: Option<std::time::Duration>,
    #[command(flatten)]
    shard: ShardArgs,
}

/// `--bless`'s modes, by the words it takes.
const BLESS_MODES: [(&str, BlessMode); 3] = [
    ("missing", BlessMode::Missing),
    ("changed", BlessMode::Changed),
    ("all", BlessMode::All),
];

impl TestArgs {
    /// The flag's mode, joined with `SHEEN_BLESS`'s, and the suite's folder: a word after
    /// `--bless` that is no mode is the folder where none was given, as `--bless DIR` was
    /// written before the flag took modes.
    fn bless_and_dir(&self) -> Result<(BlessMode, PathBuf)> {
        let words = || {
            let names: Vec<&str> = BLESS_MODES.iter().map(|(w, _)| *w).collect();
            names.join(", ")
        };
        let (flag, dir) = match &self.bless {
            None => (BlessMode::Off, self.dir.clone()),
            Some(None) => (BlessMode::MissingAndChanged, self.dir.clone()),
            Some(Some(word)) => match BLESS_MODES.iter().find(|(w, _)| w == word) {
                Some((_, mode)) => (*mode, self.dir.clone()),
                None if self.dir.is_none() => {
                    (BlessMode::MissingAndChanged, Some(PathBuf::from(word)))
                }
                None => return Err(anyhow!("--bless {word:?}: MODE is one of {}", words())),
            },
        };
        let dir = dir.ok_or_else(|| anyhow!("sheen test: the suite's folder DIR is missing"))?;
        Ok((flag.or(BlessMode::from_env()), dir))
    }
}

#[derive(Subcommand)]
enum TestAction {
    /// Print the one summary table of a sharded suite from the shards' --artifacts folders.
    Merge {
        /// The shards' --artifacts folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Write one JUnit XML report of every case here.
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
    },
}

pub fn exec(args: TestArgs) -> Result<()> {
    if let Some(TestAction::Merge { dirs, junit }) = &args.action {
        return merge(dirs, junit.as_deref());
    }
    let (bless, dir) = args.bless_and_dir()?;
    let dir = dir.as_path();
    let sharded = args.shard.get()?;
    let artifacts = &args.artifacts;
    // A shard writes its own JUnit file, by default beside its manifest.
    let junit = args
        .junit
        .clone()
        .or_else(|| sharded.map(|s| artifacts.join(format!("junit-{}.xml", s.stem()))));
    if sharded.is_some() {
        std::fs::create_dir_all(artifacts)
            .with_context(|| format!("creating {}", artifacts.display()))?;
    }
    if let Some(j) = &junit {
        check_writable(j)?;
    }
    let options = RenderOptions {
        backend: if args.cpu { Backend::Cpu } else { Backend::Gpu },
        device: args.device.clone(),
        memory: args.memory.map(MemoryArg::path),
        gpu_timeout: args.gpu_timeout,
        ..RenderOptions::default()
    };
    let progress = |c: &Case| eprintln!("sheen: {}: {}", c.name, c.line());
    let cases = match sharded {
        Some(s) => {
            let (cases, run) = sheen::shard::suite::run(
                dir,
                &options,
                bless,
                artifacts,
                s,
                args.shard.force,
                progress,
            )?;
            eprintln!("{}", run.line("cases"));
            cases
        }
        None => {
            let renderer = Renderer::new(&options)?;
            let keep = args.html.is_some();
            sheen::suite::run_keeping(dir, &renderer, bless, artifacts, keep, progress)?
        }
    };
    print!("{}", sheen::suite::table(&cases));
    if let Some(line) = sheen::suite::written_line(&cases) {
        println!("{line}");
    }
    if let Some(j) = junit {
        let suite = sheen::suite::suite_name(dir);
        write_atomic(&j, sheen::suite::junit(&suite, &cases).as_bytes())?;
    }
    reports(&cases, args.html.as_deref(), artifacts)?;
    verdict(&cases)
}

/// `--html REPORT_DIR` (its path printed) and, in GitHub Actions, the step summary.
fn reports(cases: &[Case], html: Option<&Path>, artifacts: &Path) -> Result<()> {
    if let Some(out) = html {
        let page = html_report::write_html(cases, out, artifacts)?;
        println!("sheen: wrote {}", page.display());
    }
    html_report::append_step_summary(cases)?;
    Ok(())
}

/// `test merge DIR...`: the one table of a sharded suite.
fn merge(dirs: &[PathBuf], junit: Option<&Path>) -> Result<()> {
    if let Some(j) = junit {
        check_writable(j)?;
    }
    let m = sheen::shard::suite::merge(dirs)?;
    print!("{}", sheen::suite::table(&m.cases));
    if !m.missing.is_empty() {
        return Err(Failed(format!(
            "{} of {} cases are missing from the {} shards: {}",
            m.missing.len(),
            m.missing.len() + m.cases.len(),
            m.shards,
            m.missing.join(", ")
        ))
        .into());
    }
    if let Some(j) = junit {
        write_atomic(j, sheen::suite::junit(&m.suite, &m.cases).as_bytes())?;
    }
    verdict(&m.cases)
}

/// The closing verdict of a suite: an error naming the failed cases.
fn verdict(cases: &[Case]) -> Result<()> {
    match sheen::suite::failures(cases) {
        None => Ok(()),
        Some(message) => Err(Failed(message).into()),
    }
}
