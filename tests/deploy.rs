//! The cluster recipes of `deploy/`: the Kubernetes Indexed Jobs and the CI matrices are
//! parsed as YAML and checked field by field against what `--shard auto` and the merges
//! need (the schema itself is checked by `scripts/deploy-check`; the Slurm recipes run on
//! a real cluster in `scripts/slurm-test`).

use serde_yaml::Value;
use std::path::PathBuf;

fn load(rel: &str) -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn str_of<'a>(v: &'a Value, what: &str) -> &'a str {
    v.as_str()
        .unwrap_or_else(|| panic!("{what} is not a string: {v:?}"))
}

/// The container's environment as pairs.
fn env(container: &Value) -> Vec<(String, String)> {
    container["env"]
        .as_sequence()
        .map(|s| {
            s.iter()
                .map(|e| {
                    (
                        str_of(&e["name"], "env name").to_string(),
                        str_of(&e["value"], "env value").to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

fn args(container: &Value) -> Vec<String> {
    container["args"]
        .as_sequence()
        .expect("args")
        .iter()
        .map(|a| str_of(a, "arg").to_string())
        .collect()
}

fn flag<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

#[test]
fn indexed_jobs_give_every_pod_its_shard_and_the_count() {
    let merge = load("deploy/kubernetes/merge-job.yaml");
    let merge_args = args(&merge["spec"]["template"]["spec"]["containers"][0]);
    for (file, gpu) in [
        ("deploy/kubernetes/study-gpu.yaml", true),
        ("deploy/kubernetes/study-lavapipe.yaml", false),
    ] {
        let job = load(file);
        assert_eq!(job["apiVersion"], "batch/v1", "{file}");
        assert_eq!(job["kind"], "Job", "{file}");
        let spec = &job["spec"];
        // JOB_COMPLETION_INDEX is set only in Indexed mode.
        assert_eq!(spec["completionMode"], "Indexed", "{file}");
        let completions = spec["completions"].as_u64().expect("completions");
        let parallelism = spec["parallelism"].as_u64().expect("parallelism");
        assert!(
            (1..=completions).contains(&parallelism),
            "{file}: parallelism {parallelism} of {completions}"
        );
        // Per-index retries need restartPolicy Never.
        assert!(spec["backoffLimitPerIndex"].as_u64().is_some(), "{file}");
        let pod = &spec["template"]["spec"];
        assert_eq!(pod["restartPolicy"], "Never", "{file}");
        let c = &pod["containers"][0];
        let e = env(c);
        let count = e
            .iter()
            .find(|(k, _)| k == "SHEEN_SHARD_COUNT")
            .map(|(_, v)| v.parse::<u64>().expect("a number"))
            .unwrap_or_else(|| panic!("{file}: SHEEN_SHARD_COUNT is not set"));
        assert_eq!(
            count, completions,
            "{file}: SHEEN_SHARD_COUNT != completions"
        );
        let a = args(c);
        assert_eq!(a[0], "study", "{file}");
        assert_eq!(flag(&a, "--shard"), Some("auto"), "{file}");
        // The merge reads the folder the shards write.
        let out = flag(&a, "--out").expect("--out");
        assert_eq!(merge_args, ["study", "merge", out], "{file}");
        let mount = str_of(&c["volumeMounts"][0]["mountPath"], "mountPath");
        assert!(out.starts_with(mount), "{file}: {out} is not on the volume");
        let limits = &c["resources"]["limits"];
        let icd = e.iter().find(|(k, _)| k == "VK_DRIVER_FILES");
        if gpu {
            assert_eq!(limits["nvidia.com/gpu"].as_u64(), Some(1), "{file}");
            let caps = e
                .iter()
                .find(|(k, _)| k == "NVIDIA_DRIVER_CAPABILITIES")
                .map(|(_, v)| v.as_str())
                .unwrap_or("");
            // Without `graphics` the toolkit mounts no Vulkan ICD.
            assert!(caps.split(',').any(|c| c == "graphics"), "{file}: {caps:?}");
            assert!(
                icd.is_none(),
                "{file}: a GPU pod must not be pinned to lavapipe"
            );
        } else {
            assert!(limits["nvidia.com/gpu"].is_null(), "{file}");
            assert_eq!(
                icd.map(|(_, v)| v.as_str()),
                Some("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"),
                "{file}"
            );
            let threads = e
                .iter()
                .find(|(k, _)| k == "LP_NUM_THREADS")
                .expect("LP_NUM_THREADS");
            assert_eq!(limits["cpu"].as_str(), Some(threads.1.as_str()), "{file}");
        }
    }
}

#[test]
fn ci_matrices_shard_the_suite_and_merge_it() {
    let gitlab = load("deploy/ci/gitlab-ci.yml");
    let job = &gitlab["golden"];
    assert!(job["parallel"].as_u64().is_some_and(|n| n >= 2));
    let script = str_of(&job["script"][0], "script");
    assert!(script.contains("--shard auto"), "{script}");
    assert!(
        script.contains("sheen-artifacts/$CI_NODE_INDEX"),
        "{script}"
    );
    let summary = &gitlab["golden-summary"];
    assert_eq!(summary["needs"][0]["job"], "golden");
    assert_eq!(summary["when"], "always");
    assert!(
        str_of(&summary["script"][0], "script").starts_with("sheen test merge sheen-artifacts/*")
    );

    let github = load("deploy/ci/github-actions.yml");
    let job = &github["jobs"]["golden"];
    let shards: Vec<u64> = job["strategy"]["matrix"]["shard"]
        .as_sequence()
        .expect("matrix.shard")
        .iter()
        .map(|v| v.as_u64().expect("a shard number"))
        .collect();
    let n = shards.len() as u64;
    assert_eq!(
        shards,
        (0..n).collect::<Vec<_>>(),
        "shards 0..N-1, each once"
    );
    assert_eq!(job["strategy"]["fail-fast"], false);
    let steps = job["steps"].as_sequence().expect("steps");
    let run = steps
        .iter()
        .filter_map(|s| s["run"].as_str())
        .find(|r| r.starts_with("sheen test"))
        .expect("a sheen test step");
    assert!(
        run.contains(&format!("--shard ${{{{ matrix.shard }}}}/{n}")),
        "{run}"
    );
    let upload = steps
        .iter()
        .find(|s| {
            s["uses"]
                .as_str()
                .is_some_and(|u| u.starts_with("actions/upload-artifact"))
        })
        .expect("an upload step");
    // The manifest is in a dot-folder, which upload-artifact leaves out by default.
    assert_eq!(upload["with"]["include-hidden-files"], true);
    let summary = &github["jobs"]["summary"];
    assert_eq!(summary["needs"], "golden");
    assert!(summary["steps"]
        .as_sequence()
        .expect("steps")
        .iter()
        .any(|s| s["run"]
            .as_str()
            .is_some_and(|r| r.starts_with("sheen test merge shards/*"))));
}
