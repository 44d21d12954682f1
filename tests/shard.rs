//! `--shard` through the command line, on lavapipe with validation on: shards of frames, of
//! a study and of a golden suite give the files an unsharded run gives, byte for byte; a
//! shard killed half-way and rerun gives them too; reruns skip what is done and redo what
//! changed; merges refuse other jobs and name every missing unit; bad input fails in one
//! line with no output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The engines' variables, removed so that a test's `--shard auto` sees only its own.
const ENGINE_VARS: [&str; 10] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "CI_NODE_INDEX",
    "CI_NODE_TOTAL",
    "SHEEN_SHARD_COUNT",
    "SHEEN_MEMORY",
];

fn sheen() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sheen"));
    c.env("SHEEN_VALIDATE", "1").env("NODEVICE_SELECT", "1");
    for v in ENGINE_VARS {
        c.env_remove(v);
    }
    c
}

fn run(c: &mut Command) -> Output {
    c.output().expect("sheen runs")
}

fn ok(c: &mut Command) -> String {
    let r = run(c);
    assert!(
        r.status.success(),
        "{:?} failed: {}",
        c,
        String::from_utf8_lossy(&r.stderr)
    );
    String::from_utf8_lossy(&r.stdout).into_owned()
}

/// The one line of a failed run (lavapipe's conformance warning aside), asserting exit 1.
fn fails(c: &mut Command) -> String {
    let r = run(c);
    assert_eq!(r.status.code(), Some(1), "{c:?}: {r:?}");
    let err = String::from_utf8_lossy(&r.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.contains("not a conformant vulkan implementation"))
        .collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    lines[0].to_string()
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-artifacts")
        .join(format!("shard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("target/ is writable");
    d
}

/// Every file under `dir` but the manifests, relative, sorted, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.file_name().is_some_and(|n| n == ".sheen") {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn names(f: &[(String, Vec<u8>)]) -> Vec<&str> {
    f.iter().map(|(n, _)| n.as_str()).collect()
}

fn manifest(file: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

const FRAMES: &str = r#"
[output]
width = 40
height = 30
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[object]]
mesh = "torus"
[animation]
frames = 30
[[animation.key]]
frame = 0
position = [0.0, 1.0, 5.0]
[[animation.key]]
frame = 29
position = [5.0, 1.0, 0.0]
"#;

fn frames(scene: &Path, range: &str, pattern: &Path) -> Command {
    let mut c = sheen();
    c.arg("render")
        .arg(scene)
        .args(["--frames", range, "-o"])
        .arg(pattern);
    c
}

#[test]
fn frame_shards_equal_the_unsharded_batch_and_reruns_skip_what_is_done() {
    let dir = scratch("frames");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, FRAMES).unwrap();
    for d in ["ref", "sharded"] {
        std::fs::create_dir(dir.join(d)).unwrap();
    }
    ok(&mut frames(&scene, "2..12", &dir.join("ref/f-##.png")));
    let pattern = dir.join("sharded/f-##.png");
    for i in 0..3 {
        let out = ok(frames(&scene, "2..12", &pattern).args(["--shard", &format!("{i}/3")]));
        // Ten frames round-robin over three shards: 4, 3, 3.
        let mine = [4, 3, 3][i];
        assert!(
            out.contains(&format!("{mine} of {mine} frames done now, 0 already done")),
            "{out}"
        );
    }
    let (a, b) = (files(&dir.join("ref")), files(&dir.join("sharded")));
    assert_eq!(names(&a), names(&b));
    assert!(a == b, "sharded frames differ from the unsharded ones");
    let m = manifest(&dir.join("sharded/.sheen/shard-1-of-3.json"));
    assert_eq!(m["kind"], "frames");
    assert_eq!(m["sheen_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["shard"]["index"], 1);
    assert_eq!(m["units"].as_array().unwrap().len(), 10);
    // Frame 2 + i belongs to shard i mod 3.
    let done: Vec<&str> = m["done"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(done, ["frame 3", "frame 6", "frame 9"]);
    assert!(m["runs"][0]["device"]
        .as_str()
        .unwrap()
        .contains("llvmpipe"));
    assert!(
        ok(sheen().args(["render", "merge"]).arg(dir.join("sharded")))
            .contains("all 10 frames of 3 shards are in place")
    );

    // A rerun does nothing; a deleted frame is redone; a changed scene redoes the shard;
    // --force redoes it too.
    let again = || frames(&scene, "2..12", &pattern);
    assert!(ok(again().args(["--shard", "1/3"])).contains("0 of 3 frames done now, 3 already done"));
    std::fs::remove_file(dir.join("sharded/f-06.png")).unwrap();
    let e = fails(sheen().args(["render", "merge"]).arg(dir.join("sharded")));
    assert!(
        e.contains("1 of 10 frames are missing: frame 6 (shard 1/3:"),
        "{e}"
    );
    assert!(ok(again().args(["--shard", "1/3"])).contains("1 of 3 frames done now, 2 already done"));
    assert!(ok(again().args(["--shard", "1/3", "--force"])).contains("3 of 3 frames done now"));
    std::fs::write(
        &scene,
        FRAMES.replace("mesh = \"torus\"", "mesh = \"sphere\""),
    )
    .unwrap();
    assert!(ok(again().args(["--shard", "1/3"])).contains("3 of 3 frames done now"));
    // Now the shards disagree on the scene: the merge refuses them.
    let e = fails(sheen().args(["render", "merge"]).arg(dir.join("sharded")));
    assert!(
        e.contains("scene hash") && e.contains("not shards of one job"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_shard_killed_half_way_and_rerun_leaves_the_files_of_one_that_never_failed() {
    let dir = scratch("killed");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        FRAMES
            .replace("width = 40", "width = 96")
            .replace("height = 30", "height = 72"),
    )
    .unwrap();
    for d in ["ref", "killed"] {
        std::fs::create_dir(dir.join(d)).unwrap();
    }
    ok(&mut frames(&scene, "0..30", &dir.join("ref/f-##.png")));
    let pattern = dir.join("killed/f-##.png");
    let file = dir.join("killed/.sheen/shard-0-of-1.json");
    let mut child = frames(&scene, "0..30", &pattern)
        .args(["--shard", "0/1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it as soon as its manifest records a frame.
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(60) {
        let recorded = std::fs::read_to_string(&file)
            .ok()
            .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
            .is_some_and(|m| !m["done"].as_array().unwrap().is_empty());
        if recorded || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    child.wait().unwrap();
    let out = ok(frames(&scene, "0..30", &pattern).args(["--shard", "0/1"]));
    let skipped: usize = out
        .split(" already done")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        skipped >= 1,
        "the rerun skips what the killed run recorded: {out}"
    );
    let (a, b) = (files(&dir.join("ref")), files(&dir.join("killed")));
    assert_eq!(names(&a), names(&b), "no temporary file is left behind");
    assert!(a == b, "the frames differ from an uninterrupted run's");
    std::fs::remove_dir_all(&dir).unwrap();
}

const STUDY: &str = r#"
[output]
width = 32
height = 24
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[light]]
type = "rect"
center = [0.0, 3.0, 1.0]
edge_u = [2.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
intensity = [6.0, 6.0, 6.0]
attenuation = [0.0, 0.0, 1.0]
samples = 4
[[object]]
mesh = "sphere"
[study]
subdivisions = [6, 12]
samples = [1, 4]
msaa = [1]
frames = 1
warmup = 0
ss = 2
"#;

/// The study table without its timing columns (times, their intervals, and the front,
/// which the intervals decide).
fn untimed(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| {
            !(h.ends_with("_ms")
                || h.ends_with("_lo")
                || h.ends_with("_hi")
                || **h == "interval_coverage"
                || **h == "pareto")
        })
        .map(|(i, _)| i)
        .collect();
    assert_eq!(keep.len(), 21, "{header:?}");
    text.lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn study_shards_merge_into_the_unsharded_table_and_other_scenes_are_refused() {
    let dir = scratch("study");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, STUDY).unwrap();
    let study = |out: &Path| {
        let mut c = sheen();
        c.arg("study").arg(&scene).arg("--out").arg(out);
        c
    };
    ok(&mut study(&dir.join("ref")));
    // Two shards in folders of their own, merged into a third.
    for i in 0..2 {
        let out = ok(study(&dir.join(format!("s{i}"))).args(["--shard", &format!("{i}/2")]));
        assert!(out.contains("6 of 6 points done now"), "{out}");
    }
    let merged = dir.join("merged");
    let out = ok(sheen()
        .args(["study", "merge"])
        .arg(dir.join("s0"))
        .arg(dir.join("s1"))
        .arg("--out")
        .arg(&merged));
    assert!(out.contains("merged 12 points of 2 shards"), "{out}");
    assert_eq!(
        untimed(&dir.join("ref/study.csv")),
        untimed(&merged.join("study.csv"))
    );
    let (a, b) = (files(&dir.join("ref")), files(&merged));
    assert_eq!(names(&a), names(&b));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        if name.starts_with("images/") || name.starts_with("ground_truth") {
            assert!(x == y, "{name} differs from the unsharded run's");
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("study.json")).unwrap()).unwrap();
    assert_eq!(json["points"].as_array().unwrap().len(), 12);

    // A shard of another scene is refused by its ground truth or its hash; nothing is written.
    let other = dir.join("other.toml");
    std::fs::write(
        &other,
        STUDY.replace("intensity = [6.0, 6.0, 6.0]", "intensity = [5.0, 5.0, 5.0]"),
    )
    .unwrap();
    let mut c = sheen();
    ok(c.arg("study")
        .arg(&other)
        .arg("--out")
        .arg(dir.join("o1"))
        .args(["--shard", "1/2"]));
    let refused = dir.join("refused");
    let e = fails(
        sheen()
            .args(["study", "merge"])
            .arg(dir.join("s0"))
            .arg(dir.join("o1"))
            .arg("--out")
            .arg(&refused),
    );
    assert!(e.contains("scene hash") && e.contains("o1"), "{e}");
    assert!(!refused.exists());
    // One shard alone: every missing point is named.
    let e = fails(
        sheen()
            .args(["study", "merge"])
            .arg(dir.join("s0"))
            .arg("--out")
            .arg(&refused),
    );
    assert!(e.starts_with("sheen: 6 of 12 points are missing: "), "{e}");
    assert_eq!(e.matches("(shard 1/2: no manifest)").count(), 6, "{e}");
    assert!(!refused.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn suite_shards_write_their_junit_and_merge_into_one_table() {
    let dir = scratch("suite");
    let suite = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    let whole = ok(sheen()
        .arg("test")
        .arg(&suite)
        .arg("--artifacts")
        .arg(dir.join("whole")));
    let mut arts = Vec::new();
    for i in 0..2 {
        let a = dir.join(format!("a{i}"));
        ok(sheen()
            .arg("test")
            .arg(&suite)
            .args(["--shard", &format!("{i}/2"), "--artifacts"])
            .arg(&a));
        let junit = std::fs::read_to_string(a.join(format!("junit-shard-{i}-of-2.xml"))).unwrap();
        assert!(junit.contains("<testsuite name=\"suite\""), "{junit}");
        arts.push(a);
    }
    let cases = |s: &str| -> Vec<String> {
        s.lines()
            .map(|l| l.split_whitespace().take(2).collect::<Vec<_>>().join(" "))
            .collect()
    };
    let merged = ok(sheen()
        .args(["test", "merge"])
        .args(&arts)
        .arg("--junit")
        .arg(dir.join("all.xml")));
    assert_eq!(cases(&merged), cases(&whole), "{merged}");
    assert!(merged.ends_with("4 passed, 0 failed\n"), "{merged}");
    let junit = std::fs::read_to_string(dir.join("all.xml")).unwrap();
    assert_eq!(junit.matches("<testcase ").count(), 4);
    // Every case once: the shards' JUnit files together hold the four.
    let per_shard: usize = (0..2)
        .map(|i| {
            std::fs::read_to_string(arts[i].join(format!("junit-shard-{i}-of-2.xml")))
                .unwrap()
                .matches("<testcase ")
                .count()
        })
        .sum();
    assert_eq!(per_shard, 4);
    let e = fails(sheen().args(["test", "merge"]).arg(&arts[0]));
    assert!(
        e.contains("cases are missing from the 2 shards") && e.contains("(shard 1/2: no manifest)"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_shards_fail_in_one_line_naming_the_value_or_variable_without_output() {
    let dir = scratch("bad");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, FRAMES).unwrap();
    let out = dir.join("out");
    let study_scene = dir.join("study.toml");
    std::fs::write(&study_scene, STUDY).unwrap();
    let study = || {
        let mut c = sheen();
        c.arg("study").arg(&study_scene).arg("--out").arg(&out);
        c
    };
    let e = fails(study().args(["--shard", "3/3"]));
    assert!(
        e.contains("--shard 3/3") && e.contains("below the count"),
        "{e}"
    );
    let e = fails(study().args(["--shard", "auto"]));
    assert!(
        e.contains("SLURM_ARRAY_TASK_ID")
            && e.contains("JOB_COMPLETION_INDEX")
            && e.contains("CI_NODE_INDEX"),
        "{e}"
    );
    let e = fails(
        study()
            .args(["--shard", "auto"])
            .env("JOB_COMPLETION_INDEX", "2"),
    );
    assert!(e.contains("SHEEN_SHARD_COUNT is not"), "{e}");
    let e = fails(
        study()
            .args(["--shard", "auto"])
            .env("CI_NODE_INDEX", "5")
            .env("CI_NODE_TOTAL", "4"),
    );
    assert!(e.contains("CI_NODE_TOTAL=4"), "{e}");
    assert!(!out.exists(), "nothing written");
    std::fs::create_dir(&out).unwrap();
    let e = fails(frames(&scene, "0..8", &out.join("f-#.png")).args(["--shard", "x/2"]));
    assert!(e.contains("--shard \"x/2\": expected I/N"), "{e}");
    let e = fails(sheen().arg("render").arg(&scene).args(["--shard", "0/2"]));
    assert!(
        e.contains("--shard takes one scene with --frames, or several scenes"),
        "{e}"
    );
    let e = fails(frames(&scene, "0..8", &out.join("f-#.png")).args([
        "--shard",
        "0/2",
        "--compare",
        "cpu",
    ]));
    assert!(e.contains("no --compare"), "{e}");
    // A manifest that is not one is named, and --force writes a good one over it.
    let pattern = out.join("f-#.png");
    std::fs::create_dir(out.join(".sheen")).unwrap();
    std::fs::write(out.join(".sheen/shard-0-of-2.json"), "not json").unwrap();
    let e = fails(frames(&scene, "0..8", &pattern).args(["--shard", "0/2"]));
    assert!(
        e.contains("shard-0-of-2.json: not a sheen shard manifest"),
        "{e}"
    );
    assert!(std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .all(|e| e.file_name() == ".sheen"));
    ok(frames(&scene, "0..8", &pattern).args(["--shard", "0/2", "--force"]));
    std::fs::remove_dir_all(&dir).unwrap();
}
