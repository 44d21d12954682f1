//! Sharding: a batch of frames, a set of scenes, a study or a golden suite split over N
//! independent tasks of a cluster engine — a Slurm job array, a Kubernetes Indexed Job, a
//! CI matrix — and merged back into one result. sheen brings no scheduler: each task is
//! told (or finds in its environment, [`env`](mod@env)) which shard it is, does its part, and leaves
//! a manifest; a merge reads the manifests.
//!
//! - **Units.** A job is a list of units: the frames of a camera path, the scenes of a
//!   several-scene render, the points of a study's sweep, the cases of a golden suite.
//!   Every task computes the same list from the same inputs.
//! - **Assignment** ([`assign`]): greedy longest-processing-time on an estimated cost
//!   (triangles × pixels × samples), ties broken by index, so every task derives the same
//!   assignment and every unit lands in exactly one shard.
//! - **Manifest** ([`manifest`]): each shard writes `.sheen/shard-I-of-N.json` beside its
//!   outputs: the job's units and their owners, the units done with their content hashes
//!   and timings, the device, the host, sheen's version, the scene's hash. It is rewritten
//!   atomically as units finish, so a killed task leaves a manifest of what it finished.
//! - **Resumption.** Outputs are written atomically (a present file is complete), so a
//!   rerun of a shard skips every unit whose manifest record has the current hash and whose
//!   outputs are present, and redoes the rest; `--force` redoes everything. Units are
//!   deterministic, so a task killed half-way and rerun leaves the same files as one that
//!   never failed (the temporary files a killed write left behind are removed on restart).
//! - **Merges** ([`study::merge`], [`suite::merge`], [`render::merge`]) check that the
//!   shards agree (sheen version, scene hash, plan, ground truth) and name every missing
//!   unit.

#![forbid(unsafe_code)]

pub mod assign;
pub mod env;
pub mod manifest;
pub mod render;
pub mod study;
pub mod suite;

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// One shard of N: `index` in `0..count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based.
    pub index: u32,
    /// How many shards the job has (at least 1).
    pub count: u32,
}

impl Shard {
    /// Shard `index` of `count`, or an error if `index` is not below `count`.
    pub fn new(index: u32, count: u32) -> Result<Shard> {
        if count == 0 {
            return Err(Error::Usage(
                "--shard: the shard count must be at least 1".into(),
            ));
        }
        if index >= count {
            return Err(Error::Usage(format!(
                "--shard {index}/{count}: the index is 0-based and must be below the count (0/{count} to {}/{count})",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// `I/N` (0-based), or `auto` for the cluster engine's variables (see [`env`](mod@env)), read
    /// from the process environment.
    pub fn parse(arg: &str) -> Result<Shard> {
        Self::parse_with(arg, &|name| std::env::var(name).ok())
    }

    /// [`parse`](Self::parse) with the variables `get` returns.
    pub fn parse_with(arg: &str, get: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
        if arg.trim() == "auto" {
            return env::from_env(get);
        }
        let bad = || {
            Error::Usage(format!(
                "--shard {arg:?}: expected I/N (0-based, e.g. 0/4) or auto"
            ))
        };
        let (i, n) = arg.split_once('/').ok_or_else(bad)?;
        let (i, n): (u32, u32) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(i, n)
    }

    /// The manifest's file stem, `shard-I-of-N`.
    pub fn stem(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What one run of a shard did.
#[derive(Clone, Debug, Serialize)]
pub struct ShardRun {
    /// The shard.
    pub shard: Shard,
    /// Units of the whole job.
    pub units: usize,
    /// Units of this shard.
    pub assigned: usize,
    /// Units done by this run.
    pub done: usize,
    /// Units skipped because an earlier run had done them.
    pub skipped: usize,
    /// The device, where one was created.
    pub device: Option<String>,
    /// Device creation (0 when nothing was rendered).
    pub setup_ms: f64,
    /// Wall time of the run.
    pub wall_ms: f64,
    /// The manifest written.
    pub manifest: std::path::PathBuf,
}

impl ShardRun {
    /// The line printed at the end of a shard's run.
    pub fn line(&self, what: &str) -> String {
        format!(
            "sheen: shard {}: {} of {} {what} done now, {} already done, {} in other shards ({:.0} ms{}); manifest {}",
            self.shard,
            self.done,
            self.assigned,
            self.skipped,
            self.units - self.assigned,
            self.wall_ms,
            self.device
                .as_deref()
                .map_or(String::new(), |d| format!(" on {d}")),
            self.manifest.display()
        )
    }
}

/// Opens the renderer a shard renders with, and the milliseconds that took: the start-up
/// cost a user pays once per shard, which each manifest records.
fn open_renderer(options: &crate::RenderOptions) -> Result<(crate::Renderer, f64)> {
    let t = std::time::Instant::now();
    let renderer = crate::Renderer::new(options)?;
    Ok((renderer, t.elapsed().as_secs_f64() * 1e3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_arguments() {
        let none = |_: &str| None;
        assert_eq!(
            Shard::parse_with("2/5", &none).unwrap(),
            Shard { index: 2, count: 5 }
        );
        assert_eq!(Shard::parse_with(" 0 / 1 ", &none).unwrap().count, 1);
        for (arg, says) in [
            ("5/5", "must be below the count (0/5 to 4/5)"),
            ("0/0", "at least 1"),
            ("1", "expected I/N"),
            ("a/b", "expected I/N"),
            ("-1/4", "expected I/N"),
        ] {
            let e = Shard::parse_with(arg, &none).unwrap_err().to_string();
            assert!(e.contains(says), "{arg}: {e}");
        }
        let k8s = |n: &str| match n {
            "JOB_COMPLETION_INDEX" => Some("1".to_string()),
            "SHEEN_SHARD_COUNT" => Some("3".to_string()),
            _ => None,
        };
        assert_eq!(
            Shard::parse_with("auto", &k8s).unwrap(),
            Shard { index: 1, count: 3 }
        );
        assert_eq!(Shard { index: 1, count: 3 }.stem(), "shard-1-of-3");
    }
}
