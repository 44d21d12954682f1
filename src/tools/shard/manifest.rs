//! The per-shard manifest, `.sheen/shard-I-of-N.json` beside a shard's outputs: what the
//! job is (its units, their owners, the scene's hash), what this shard has done (each unit
//! with its content hash, outputs and time) and each run's device, host and timings.
//!
//! A [`Ledger`] keeps the manifest of a running shard: it decides which units an earlier
//! run already did, records units as they finish and rewrites the file atomically.
//! [`collect`] reads the manifests of every shard for a merge and checks that they belong to
//! one job.

use super::Shard;
use crate::image::write_atomic;
use crate::scene::{fnv1a, Study, FNV_OFFSET};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The folder of manifests inside an output folder.
pub const DIR: &str = ".sheen";

/// What a sharded job does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Frames of a camera path (`render --frames`).
    Frames,
    /// Several scenes (`render A.toml B.toml ...`).
    Scenes,
    /// The points of a study (`study`).
    Study,
    /// The cases of a golden suite (`test`).
    Test,
}

impl Kind {
    /// The word for its units.
    pub fn units(self) -> &'static str {
        match self {
            Kind::Frames => "frames",
            Kind::Scenes => "scenes",
            Kind::Study => "points",
            Kind::Test => "cases",
        }
    }
}

/// One unit done.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Done {
    /// Its index in the job's units.
    pub unit: usize,
    /// Its name.
    pub name: String,
    /// The content hash of what it was made from (scene, settings, unit).
    pub hash: String,
    /// The files it wrote, relative to the output folder.
    pub outputs: Vec<String>,
    /// Its wall time.
    pub ms: f64,
    /// Its result, where the merge needs one (a study's row, a suite's case).
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub result: serde_json::Value,
}

/// One run of the shard (a first run, a retry, a rerun).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    /// The machine.
    pub host: String,
    /// Start, in seconds since the Unix epoch.
    pub started_unix_s: u64,
    /// The device, where one was created.
    pub device: Option<String>,
    /// Device creation, where a device was created.
    pub setup_ms: Option<f64>,
    /// Units done by this run.
    pub done: usize,
    /// Units skipped as done before.
    pub skipped: usize,
    /// Wall time of the run.
    pub wall_ms: f64,
    /// `complete`, or the error that stopped the run.
    pub status: String,
}

/// What a study's manifest adds: what the merge needs to write the table and diagram.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StudyInfo {
    /// The scene's file name, for the diagram's title.
    pub scene_name: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// The sweep's settings.
    pub study: Study,
    /// The hash of the ground truth's pixels; `None` for a shard that had nothing to do.
    pub ground_truth_hash: Option<String>,
    /// Wall time of the ground truth, where this shard rendered it.
    pub ground_truth_ms: Option<f64>,
}

/// The manifest of one shard.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// What the job does.
    pub kind: Kind,
    /// The sheen that wrote it.
    pub sheen_version: String,
    /// Which shard.
    pub shard: Shard,
    /// The content hash of the scene (or scenes) and the settings that shape the outputs.
    pub scene_hash: String,
    /// A hash of the job's units and their owners: equal for the shards of one job.
    pub plan_hash: String,
    /// The name of every unit of the job, all shards.
    pub units: Vec<String>,
    /// The shard of every unit.
    pub owners: Vec<u32>,
    /// This shard's units that are done, in unit order.
    pub done: Vec<Done>,
    /// Every run of this shard, oldest first.
    pub runs: Vec<RunRecord>,
    /// What a study's merge needs besides the rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<StudyInfo>,
}

/// A hash as the manifests write it: 16 hex digits.
pub fn hex(h: u64) -> String {
    format!("{h:016x}")
}

/// The hash of several parts, each length-prefixed so that parts cannot run together.
pub fn hash_parts(parts: &[&[u8]]) -> String {
    let mut h = FNV_OFFSET;
    for p in parts {
        h = fnv1a(&(p.len() as u64).to_le_bytes(), h);
        h = fnv1a(p, h);
    }
    hex(h)
}

/// The manifest file of `shard` in the output folder `root`.
pub fn path(root: &Path, shard: Shard) -> PathBuf {
    root.join(DIR).join(format!("{}.json", shard.stem()))
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Reads a manifest; an error names the file.
pub fn load(file: &Path) -> Result<Manifest> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
    serde_json::from_str(&text).map_err(|e| {
        Error::Usage(format!(
            "{}: not a sheen shard manifest ({e}); remove it, or rerun the shard with --force",
            file.display()
        ))
    })
}

/// The job as every shard computes it.
pub struct Plan {
    /// What the job does.
    pub kind: Kind,
    /// The scene (or scenes) and settings hash.
    pub scene_hash: String,
    /// Every unit's name.
    pub units: Vec<String>,
    /// Every unit's shard.
    pub owners: Vec<u32>,
    /// Every unit's content hash.
    pub hashes: Vec<String>,
    /// Every unit's outputs, relative to the output folder.
    pub outputs: Vec<Vec<String>>,
}

impl Plan {
    fn hash(&self) -> String {
        let mut parts: Vec<Vec<u8>> = vec![format!("{:?}", self.kind).into_bytes()];
        for (name, owner) in self.units.iter().zip(&self.owners) {
            parts.push(name.as_bytes().to_vec());
            parts.push(owner.to_le_bytes().to_vec());
        }
        hash_parts(&parts.iter().map(Vec::as_slice).collect::<Vec<_>>())
    }
}

/// The manifest of a running shard.
pub struct Ledger {
    file: PathBuf,
    manifest: Manifest,
    throttle: Duration,
    /// `None` until the first save, so the first unit done is on disk at once.
    last_save: Option<Instant>,
    started: Instant,
    started_unix_s: u64,
    done_now: usize,
    skipped: usize,
}

impl Ledger {
    /// Opens the manifest of `shard` in `root` for `plan`, and returns it with the units
    /// still to do. A unit of this shard is skipped when the manifest records it with the
    /// same hash and its outputs are present, unless `force`. Leftover temporary files of
    /// this shard's outputs (from a write that was killed) are removed. `throttle` is how
    /// often at most the manifest is rewritten while units finish.
    pub fn open(
        root: &Path,
        shard: Shard,
        plan: Plan,
        force: bool,
        throttle: Duration,
    ) -> Result<(Ledger, Vec<usize>)> {
        let file = path(root, shard);
        let dir = root.join(DIR);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let mine: Vec<usize> = super::assign::units_of(&plan.owners, shard.index);
        let earlier = if force || !file.exists() {
            None
        } else {
            Some(load(&file)?)
        };
        let mut kept = BTreeMap::new();
        if let Some(m) = &earlier {
            for d in &m.done {
                let current = d.unit < plan.units.len()
                    && plan.owners[d.unit] == shard.index
                    && plan.units[d.unit] == d.name
                    && plan.hashes[d.unit] == d.hash
                    && plan.outputs[d.unit].iter().all(|o| root.join(o).is_file());
                if current {
                    kept.insert(d.unit, d.clone());
                }
            }
        }
        let todo: Vec<usize> = mine
            .iter()
            .copied()
            .filter(|u| !kept.contains_key(u))
            .collect();
        remove_stale_temporaries(
            root,
            todo.iter()
                .flat_map(|&u| plan.outputs[u].iter().map(String::as_str))
                .chain(std::iter::once(
                    file.strip_prefix(root)
                        .ok()
                        .and_then(Path::to_str)
                        .unwrap_or(""),
                )),
        );
        let plan_hash = plan.hash();
        let manifest = Manifest {
            kind: plan.kind,
            sheen_version: env!("CARGO_PKG_VERSION").into(),
            shard,
            scene_hash: plan.scene_hash.clone(),
            plan_hash,
            units: plan.units,
            owners: plan.owners,
            done: kept.into_values().collect(),
            study: earlier
                .as_ref()
                .filter(|m| m.scene_hash == plan.scene_hash)
                .and_then(|m| m.study.clone()),
            runs: earlier.map(|m| m.runs).unwrap_or_default(),
        };
        let skipped = mine.len() - todo.len();
        let now = Instant::now();
        Ok((
            Ledger {
                file,
                manifest,
                throttle,
                last_save: None,
                started: now,
                started_unix_s: SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs()),
                done_now: 0,
                skipped,
            },
            todo,
        ))
    }

    /// The manifest as it stands.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The manifest, to change what a kind adds to it.
    pub fn manifest_mut(&mut self) -> &mut Manifest {
        &mut self.manifest
    }

    /// Records unit `unit` as done, with `outputs` and its time; rewrites the manifest unless
    /// it was rewritten less than the throttle ago.
    pub fn record(
        &mut self,
        unit: usize,
        hash: &str,
        outputs: Vec<String>,
        ms: f64,
        result: serde_json::Value,
    ) -> Result<()> {
        let d = Done {
            unit,
            name: self.manifest.units[unit].clone(),
            hash: hash.to_string(),
            outputs,
            ms,
            result,
        };
        let at = self.manifest.done.partition_point(|x| x.unit < unit);
        match self.manifest.done.get(at) {
            Some(x) if x.unit == unit => self.manifest.done[at] = d,
            _ => self.manifest.done.insert(at, d),
        }
        self.done_now += 1;
        if self.last_save.is_none_or(|t| t.elapsed() >= self.throttle) {
            self.save()?;
        }
        Ok(())
    }

    /// Rewrites the manifest now.
    pub fn save(&mut self) -> Result<()> {
        let json = serde_json::to_string_pretty(&self.manifest).map_err(|e| Error::Image {
            path: self.file.clone(),
            message: e.to_string(),
        })?;
        write_atomic(&self.file, json.as_bytes())?;
        self.last_save = Some(Instant::now());
        Ok(())
    }

    /// Ends the run: records it (with `device`, `setup_ms` and `status`) and rewrites the
    /// manifest.
    pub fn finish(
        &mut self,
        device: Option<String>,
        setup_ms: Option<f64>,
        status: &Result<()>,
    ) -> Result<PathBuf> {
        self.manifest.runs.push(RunRecord {
            host: host(),
            started_unix_s: self.started_unix_s,
            device,
            setup_ms,
            done: self.done_now,
            skipped: self.skipped,
            wall_ms: self.started.elapsed().as_secs_f64() * 1e3,
            status: match status {
                Ok(()) => "complete".into(),
                Err(e) => e.to_string(),
            },
        });
        self.save()?;
        Ok(self.file.clone())
    }

    /// What this run did, for its closing line.
    pub fn run(&self, device: Option<String>, setup_ms: f64) -> super::ShardRun {
        let m = &self.manifest;
        super::ShardRun {
            shard: m.shard,
            units: m.units.len(),
            assigned: super::assign::units_of(&m.owners, m.shard.index).len(),
            done: self.done_now,
            skipped: self.skipped,
            device,
            setup_ms,
            wall_ms: self.started.elapsed().as_secs_f64() * 1e3,
            manifest: self.file.clone(),
        }
    }
}

/// Removes `.NAME.DIGITS.tmp` files (what [`write_atomic`] leaves when killed mid-write) of the
/// given outputs, each relative to `root`. Only these names are touched: other shards'
/// outputs in a shared folder are left alone.
fn remove_stale_temporaries<'a>(root: &Path, outputs: impl Iterator<Item = &'a str>) {
    let mut by_dir: BTreeMap<PathBuf, BTreeSet<String>> = BTreeMap::new();
    for o in outputs.filter(|o| !o.is_empty()) {
        let p = root.join(o);
        if let (Some(dir), Some(name)) = (p.parent(), p.file_name()) {
            by_dir
                .entry(dir.to_path_buf())
                .or_default()
                .insert(name.to_string_lossy().into_owned());
        }
    }
    for (dir, names) in by_dir {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            let stale = file
                .strip_prefix('.')
                .and_then(|f| f.strip_suffix(".tmp"))
                .and_then(|f| f.rsplit_once('.'))
                .is_some_and(|(name, pid)| {
                    names.contains(name)
                        && !pid.is_empty()
                        && pid.bytes().all(|b| b.is_ascii_digit())
                });
            if stale {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// The manifests of one job, read from the output folders of its shards.
pub struct Collected {
    /// Each manifest with its output folder and file.
    pub manifests: Vec<(PathBuf, PathBuf, Manifest)>,
    /// Per unit: the manifest (index into `manifests`) and record that did it.
    pub results: Vec<Option<(usize, Done)>>,
    /// Per unit, where it is missing: why.
    why_missing: Vec<Option<String>>,
}

impl Collected {
    /// The job's unit names.
    pub fn units(&self) -> &[String] {
        &self.manifests[0].2.units
    }

    /// The shard count.
    pub fn count(&self) -> u32 {
        self.manifests[0].2.shard.count
    }

    /// Every missing unit, named, with why: `NAME (shard I/N: why)`.
    pub fn missing(&self) -> Vec<String> {
        self.why_missing
            .iter()
            .enumerate()
            .filter_map(|(u, w)| w.as_ref().map(|w| format!("{} ({w})", self.units()[u])))
            .collect()
    }

    /// An error naming every missing unit, if any is.
    pub fn require_complete(&self) -> Result<()> {
        let missing = self.missing();
        if missing.is_empty() {
            return Ok(());
        }
        let kind = self.manifests[0].2.kind.units();
        Err(Error::Usage(format!(
            "{} of {} {kind} are missing: {}; rerun those shards (a rerun skips what is done)",
            missing.len(),
            self.units().len(),
            missing.join(", ")
        )))
    }

    /// The devices the shards ran on, in first-seen order.
    pub fn devices(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for (_, _, m) in &self.manifests {
            for r in &m.runs {
                if let Some(d) = &r.device {
                    if !out.contains(d) {
                        out.push(d.clone());
                    }
                }
            }
        }
        out
    }
}

/// Reads every `.sheen/shard-*-of-*.json` in `dirs` and checks that they are the shards of
/// one job of one of `kinds`: the same shard count, sheen version, scene hash and plan, and
/// no shard twice. A unit counts as done when its shard's manifest records it and its
/// outputs are present.
pub fn collect(dirs: &[PathBuf], kinds: &[Kind]) -> Result<Collected> {
    let mut manifests: Vec<(PathBuf, PathBuf, Manifest)> = Vec::new();
    for dir in dirs {
        let folder = dir.join(DIR);
        let entries = std::fs::read_dir(&folder).map_err(|e| {
            Error::Usage(format!(
                "{}: no shard manifests ({}: {e})",
                dir.display(),
                folder.display()
            ))
        })?;
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                    n.starts_with("shard-") && n.ends_with(".json") && n.contains("-of-")
                })
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(Error::Usage(format!(
                "{}: no shard manifests (.sheen/shard-I-of-N.json)",
                dir.display()
            )));
        }
        for f in files {
            let m = load(&f)?;
            manifests.push((dir.clone(), f, m));
        }
    }
    let (_, first_file, first) = &manifests[0];
    for (_, f, m) in &manifests {
        if !kinds.contains(&m.kind) {
            return Err(Error::Usage(format!(
                "{}: a shard of a {:?} job, not of {}",
                f.display(),
                m.kind,
                kinds
                    .iter()
                    .map(|k| format!("{k:?}"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            )));
        }
        let differ = |what: &str, a: &str, b: &str| {
            Error::Usage(format!(
                "{}: {what} {b} differs from {}'s {a}; these are not shards of one job",
                f.display(),
                first_file.display()
            ))
        };
        if m.shard.count != first.shard.count {
            return Err(differ(
                "shard count",
                &first.shard.count.to_string(),
                &m.shard.count.to_string(),
            ));
        }
        if m.sheen_version != first.sheen_version {
            return Err(differ(
                "sheen version",
                &first.sheen_version,
                &m.sheen_version,
            ));
        }
        if m.scene_hash != first.scene_hash {
            return Err(differ("scene hash", &first.scene_hash, &m.scene_hash));
        }
        if m.plan_hash != first.plan_hash || m.units != first.units || m.owners != first.owners {
            return Err(differ("plan", &first.plan_hash, &m.plan_hash));
        }
    }
    let count = first.shard.count;
    let mut by_shard: BTreeMap<u32, usize> = BTreeMap::new();
    for (i, (_, f, m)) in manifests.iter().enumerate() {
        if let Some(&j) = by_shard.get(&m.shard.index) {
            return Err(Error::Usage(format!(
                "{} and {} are both shard {}: merge one of them",
                manifests[j].1.display(),
                f.display(),
                m.shard
            )));
        }
        by_shard.insert(m.shard.index, i);
    }
    let units = first.units.len();
    let owners = first.owners.clone();
    let mut results: Vec<Option<(usize, Done)>> = vec![None; units];
    let mut why_missing: Vec<Option<String>> = vec![None; units];
    for (u, &owner) in owners.iter().enumerate() {
        let shard = format!("shard {owner}/{count}");
        let Some(&i) = by_shard.get(&owner) else {
            why_missing[u] = Some(format!("{shard}: no manifest"));
            continue;
        };
        let (root, _, m) = &manifests[i];
        match m.done.iter().find(|d| d.unit == u) {
            None => why_missing[u] = Some(format!("{shard}: not done")),
            Some(d) => match d.outputs.iter().find(|o| !root.join(o).is_file()) {
                Some(o) => {
                    why_missing[u] = Some(format!("{shard}: {} is missing", root.join(o).display()))
                }
                None => results[u] = Some((i, d.clone())),
            },
        }
    }
    Ok(Collected {
        manifests,
        results,
        why_missing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sheen-manifest-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn plan(hashes: [&str; 4]) -> Plan {
        Plan {
            kind: Kind::Frames,
            scene_hash: "s".into(),
            units: (0..4).map(|i| format!("frame {i}")).collect(),
            owners: vec![0, 1, 0, 1],
            hashes: hashes.iter().map(|h| h.to_string()).collect(),
            outputs: (0..4).map(|i| vec![format!("f-{i}.png")]).collect(),
        }
    }

    #[test]
    fn a_rerun_skips_recorded_units_with_their_outputs_and_redoes_the_rest() {
        let root = scratch("rerun");
        let shard = Shard::new(0, 2).unwrap();
        let (mut l, todo) =
            Ledger::open(&root, shard, plan(["a"; 4]), false, Duration::ZERO).unwrap();
        assert_eq!(todo, [0, 2]);
        std::fs::write(root.join("f-0.png"), b"x").unwrap();
        l.record(0, "a", vec!["f-0.png".into()], 1.0, serde_json::Value::Null)
            .unwrap();
        // Killed here: unit 2 was never recorded, and a write of it left a temporary file.
        std::fs::write(root.join(".f-2.png.4242.tmp"), b"partial").unwrap();
        std::fs::write(root.join(".f-1.png.4242.tmp"), b"another shard's").unwrap();
        drop(l);
        let (l, todo) = Ledger::open(&root, shard, plan(["a"; 4]), false, Duration::ZERO).unwrap();
        assert_eq!(todo, [2]);
        assert!(
            !root.join(".f-2.png.4242.tmp").exists(),
            "stale temporary removed"
        );
        assert!(
            root.join(".f-1.png.4242.tmp").exists(),
            "shard 1's file untouched"
        );
        drop(l);
        // A changed unit hash, a missing output or --force redo the unit.
        let (_, todo) = Ledger::open(
            &root,
            shard,
            plan(["b", "a", "a", "a"]),
            false,
            Duration::ZERO,
        )
        .unwrap();
        assert_eq!(todo, [0, 2]);
        let (mut l, _) = Ledger::open(&root, shard, plan(["a"; 4]), false, Duration::ZERO).unwrap();
        l.record(0, "a", vec!["f-0.png".into()], 1.0, serde_json::Value::Null)
            .unwrap();
        l.finish(None, None, &Ok(())).unwrap();
        let (_, todo) = Ledger::open(&root, shard, plan(["a"; 4]), true, Duration::ZERO).unwrap();
        assert_eq!(todo, [0, 2]);
        std::fs::remove_file(root.join("f-0.png")).unwrap();
        let (_, todo) = Ledger::open(&root, shard, plan(["a"; 4]), false, Duration::ZERO).unwrap();
        assert_eq!(todo, [0, 2]);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn collect_names_missing_units_and_refuses_other_jobs() {
        let root = scratch("collect");
        let s0 = Shard::new(0, 2).unwrap();
        let (mut l, _) = Ledger::open(&root, s0, plan(["a"; 4]), false, Duration::ZERO).unwrap();
        std::fs::write(root.join("f-0.png"), b"x").unwrap();
        l.record(0, "a", vec!["f-0.png".into()], 1.0, serde_json::Value::Null)
            .unwrap();
        l.finish(None, None, &Ok(())).unwrap();
        let c = collect(std::slice::from_ref(&root), &[Kind::Frames]).unwrap();
        assert_eq!(
            c.missing(),
            [
                "frame 1 (shard 1/2: no manifest)",
                "frame 2 (shard 0/2: not done)",
                "frame 3 (shard 1/2: no manifest)"
            ]
        );
        let e = c.require_complete().unwrap_err().to_string();
        assert!(e.starts_with("3 of 4 frames are missing: frame 1"), "{e}");
        // Another kind is refused, and so is a shard of another scene.
        let e = collect(std::slice::from_ref(&root), &[Kind::Study])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not of Study"), "{e}");
        let s1 = Shard::new(1, 2).unwrap();
        let mut other = plan(["a"; 4]);
        other.scene_hash = "t".into();
        let (mut l, _) = Ledger::open(&root, s1, other, false, Duration::ZERO).unwrap();
        l.save().unwrap();
        let e = collect(std::slice::from_ref(&root), &[Kind::Frames])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("scene hash t differs"), "{e}");
        // A manifest that is not one names its file.
        std::fs::write(path(&root, s1), "{").unwrap();
        let e = collect(std::slice::from_ref(&root), &[Kind::Frames])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("shard-1-of-2.json: not a sheen shard manifest"),
            "{e}"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
