//! `--shard auto`: the shard a cluster engine's task is, from the variables the engine sets.
//!
//! | engine | index | count |
//! |---|---|---|
//! | Slurm job array | `SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` (÷ `SLURM_ARRAY_TASK_STEP`) | `SLURM_ARRAY_TASK_COUNT` |
//! | Slurm, a partial array (a rerun of some shards) | `SLURM_ARRAY_TASK_ID` | `SHEEN_SHARD_COUNT` |
//! | Kubernetes Indexed Job | `JOB_COMPLETION_INDEX` | `SHEEN_SHARD_COUNT` (the manifest sets it to `completions`) |
//! | GitLab `parallel:` | `CI_NODE_INDEX − 1` (GitLab's is 1-based) | `CI_NODE_TOTAL` |
//!
//! A Slurm array must be contiguous for its own variables to say the shard count: when
//! `SLURM_ARRAY_TASK_MAX` shows that the array's indices span more tasks than it has (as
//! when only the failed indices of an array are resubmitted), the count must come from
//! `SHEEN_SHARD_COUNT`, and the array's indices are then the shard numbers themselves.
//! Every error names the variable that is missing or does not fit.

use super::Shard;
use crate::{Error, Result};

/// The index variables, with the engine each belongs to.
const ENGINES: [(&str, &str); 3] = [
    ("SLURM_ARRAY_TASK_ID", "Slurm job array"),
    ("JOB_COMPLETION_INDEX", "Kubernetes Indexed Job"),
    ("CI_NODE_INDEX", "GitLab parallel job"),
];

/// The variable that gives the count where the engine does not (Kubernetes), or where a
/// Slurm array is not the whole set of shards.
pub const COUNT_VAR: &str = "SHEEN_SHARD_COUNT";

/// The shard of this task, from the variables `get` returns (the process environment in
/// [`Shard::parse`]; a table in tests). Empty values count as unset.
pub fn from_env(get: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
    let var = |name: &str| get(name).filter(|v| !v.trim().is_empty());
    let set: Vec<&str> = ENGINES
        .iter()
        .map(|(v, _)| *v)
        .filter(|v| var(v).is_some())
        .collect();
    let int = |name: &str| -> Result<Option<u64>> {
        match var(name) {
            None => Ok(None),
            Some(v) => v.trim().parse().map(Some).map_err(|_| {
                Error::Usage(format!("--shard auto: {name}={v:?} is not a whole number"))
            }),
        }
    };
    let need = |name: &str, because: &str| -> Result<u64> {
        int(name)?.ok_or_else(|| {
            Error::Usage(format!(
                "--shard auto: {because} is set but {name} is not{}",
                if name == COUNT_VAR {
                    " (set it to the number of shards: the Job's completions)"
                } else {
                    ""
                }
            ))
        })
    };
    let shard = |index: u64, count: u64, index_var: &str, count_var: &str| -> Result<Shard> {
        if count == 0 {
            return Err(Error::Usage(format!(
                "--shard auto: {count_var}=0: there must be at least one shard"
            )));
        }
        if index >= count {
            return Err(Error::Usage(format!(
                "--shard auto: {index_var} gives shard {index}, not below {count_var}={count}"
            )));
        }
        Shard::new(index as u32, count as u32)
    };
    match set.as_slice() {
        [] => Err(Error::Usage(format!(
            "--shard auto: none of {} is set; run as an array task or pass --shard I/N",
            ENGINES
                .iter()
                .map(|(v, e)| format!("{v} ({e})"))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
        [one] => match *one {
            "SLURM_ARRAY_TASK_ID" => slurm(&int, &need, &shard),
            "JOB_COMPLETION_INDEX" => {
                let index = need("JOB_COMPLETION_INDEX", "")?;
                let count = need(COUNT_VAR, "JOB_COMPLETION_INDEX")?;
                shard(index, count, "JOB_COMPLETION_INDEX", COUNT_VAR)
            }
            _ => {
                let index = need("CI_NODE_INDEX", "")?;
                let total = need("CI_NODE_TOTAL", "CI_NODE_INDEX")?;
                if index == 0 {
                    return Err(Error::Usage(
                        "--shard auto: CI_NODE_INDEX=0, but GitLab counts its parallel jobs from 1"
                            .into(),
                    ));
                }
                shard(index - 1, total, "CI_NODE_INDEX", "CI_NODE_TOTAL")
            }
        },
        several => Err(Error::Usage(format!(
            "--shard auto: {} are all set, so the engine is ambiguous; pass --shard I/N",
            several.join(" and ")
        ))),
    }
}

type Int<'a> = dyn Fn(&str) -> Result<Option<u64>> + 'a;
type Need<'a> = dyn Fn(&str, &str) -> Result<u64> + 'a;
type MakeShard<'a> = dyn Fn(u64, u64, &str, &str) -> Result<Shard> + 'a;

/// Slurm: the array's own variables, or `SHEEN_SHARD_COUNT` with the array index as is.
fn slurm(int: &Int, need: &Need, shard: &MakeShard) -> Result<Shard> {
    let id = need("SLURM_ARRAY_TASK_ID", "")?;
    if let Some(count) = int(COUNT_VAR)? {
        return shard(id, count, "SLURM_ARRAY_TASK_ID", COUNT_VAR);
    }
    let min = need("SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_ID")?;
    let count = need("SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_ID")?;
    let step = int("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
    if id < min || (id - min) % step != 0 {
        return Err(Error::Usage(format!(
            "--shard auto: SLURM_ARRAY_TASK_ID={id} is not an index of an array from \
             SLURM_ARRAY_TASK_MIN={min} in steps of {step}"
        )));
    }
    if let Some(max) = int("SLURM_ARRAY_TASK_MAX")? {
        let span = max.saturating_sub(min) / step + 1;
        if span != count {
            return Err(Error::Usage(format!(
                "--shard auto: SLURM_ARRAY_TASK_COUNT={count}, but SLURM_ARRAY_TASK_MIN={min} to \
                 SLURM_ARRAY_TASK_MAX={max} spans {span} tasks: the array is not the whole set of \
                 shards (a rerun of some of them?); set {COUNT_VAR} to the number of shards"
            )));
        }
    }
    shard(
        (id - min) / step,
        count,
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard_of(vars: &[(&str, &str)]) -> Result<Shard> {
        let table: Vec<(String, String)> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        from_env(&move |name: &str| {
            table
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.clone())
        })
    }

    fn ok(vars: &[(&str, &str)]) -> (u32, u32) {
        let s = shard_of(vars).unwrap_or_else(|e| panic!("{vars:?}: {e}"));
        (s.index, s.count)
    }

    fn err(vars: &[(&str, &str)]) -> String {
        match shard_of(vars) {
            Ok(s) => panic!("{vars:?} gave {s:?}, expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn slurm_arrays() {
        let array = |id, min, max, count| {
            [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", min),
                ("SLURM_ARRAY_TASK_MAX", max),
                ("SLURM_ARRAY_TASK_COUNT", count),
            ]
        };
        assert_eq!(ok(&array("0", "0", "3", "4")), (0, 4));
        assert_eq!(ok(&array("3", "0", "3", "4")), (3, 4));
        // --array=1-4: the index is relative to the array's first task.
        assert_eq!(ok(&array("1", "1", "4", "4")), (0, 4));
        assert_eq!(ok(&array("4", "1", "4", "4")), (3, 4));
        // --array=0-6:2 is 0, 2, 4, 6.
        let mut stepped = array("4", "0", "6", "4").to_vec();
        stepped.push(("SLURM_ARRAY_TASK_STEP", "2"));
        assert_eq!(ok(&stepped), (2, 4));
        // Without SLURM_ARRAY_TASK_MAX (older Slurm), the count and minimum suffice.
        assert_eq!(
            ok(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "3")
            ]),
            (2, 3)
        );
        // A rerun of shards 1 and 3 of 4 (--array=1,3): the array alone would say 2 shards.
        let e = err(&array("3", "1", "3", "2"));
        assert!(
            e.contains("SLURM_ARRAY_TASK_COUNT=2") && e.contains("SHEEN_SHARD_COUNT"),
            "{e}"
        );
        let mut rerun = array("3", "1", "3", "2").to_vec();
        rerun.push(("SHEEN_SHARD_COUNT", "4"));
        assert_eq!(ok(&rerun), (3, 4));
        // A rerun of one shard, --array=2, with the count given.
        assert_eq!(
            ok(&[("SLURM_ARRAY_TASK_ID", "2"), ("SHEEN_SHARD_COUNT", "4")]),
            (2, 4)
        );
    }

    #[test]
    fn slurm_missing_and_inconsistent_variables_are_named() {
        let e = err(&[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0")]);
        assert!(e.contains("SLURM_ARRAY_TASK_COUNT is not"), "{e}");
        let e = err(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(e.contains("SLURM_ARRAY_TASK_MIN is not"), "{e}");
        let e = err(&[
            ("SLURM_ARRAY_TASK_ID", "x1"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID=\"x1\" is not a whole number"),
            "{e}"
        );
        let e = err(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(e.contains("not below SLURM_ARRAY_TASK_COUNT=4"), "{e}");
        let e = err(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(e.contains("SLURM_ARRAY_TASK_MIN=1"), "{e}");
        let e = err(&[("SLURM_ARRAY_TASK_ID", "4"), ("SHEEN_SHARD_COUNT", "4")]);
        assert!(e.contains("not below SHEEN_SHARD_COUNT=4"), "{e}");
        let e = err(&[("SLURM_ARRAY_TASK_ID", "0"), ("SHEEN_SHARD_COUNT", "0")]);
        assert!(e.contains("SHEEN_SHARD_COUNT=0"), "{e}");
    }

    #[test]
    fn kubernetes_indexed_jobs() {
        assert_eq!(
            ok(&[("JOB_COMPLETION_INDEX", "0"), ("SHEEN_SHARD_COUNT", "8")]),
            (0, 8)
        );
        assert_eq!(
            ok(&[("JOB_COMPLETION_INDEX", "7"), ("SHEEN_SHARD_COUNT", "8")]),
            (7, 8)
        );
        let e = err(&[("JOB_COMPLETION_INDEX", "3")]);
        assert!(
            e.contains("JOB_COMPLETION_INDEX is set but SHEEN_SHARD_COUNT is not")
                && e.contains("completions"),
            "{e}"
        );
        let e = err(&[("JOB_COMPLETION_INDEX", "8"), ("SHEEN_SHARD_COUNT", "8")]);
        assert!(
            e.contains("JOB_COMPLETION_INDEX") && e.contains("SHEEN_SHARD_COUNT=8"),
            "{e}"
        );
        let e = err(&[("JOB_COMPLETION_INDEX", "1"), ("SHEEN_SHARD_COUNT", "four")]);
        assert!(e.contains("SHEEN_SHARD_COUNT=\"four\""), "{e}");
    }

    #[test]
    fn gitlab_parallel_jobs_count_from_one() {
        assert_eq!(
            ok(&[("CI_NODE_INDEX", "1"), ("CI_NODE_TOTAL", "3")]),
            (0, 3)
        );
        assert_eq!(
            ok(&[("CI_NODE_INDEX", "3"), ("CI_NODE_TOTAL", "3")]),
            (2, 3)
        );
        let e = err(&[("CI_NODE_INDEX", "0"), ("CI_NODE_TOTAL", "3")]);
        assert!(e.contains("CI_NODE_INDEX=0") && e.contains("from 1"), "{e}");
        let e = err(&[("CI_NODE_INDEX", "4"), ("CI_NODE_TOTAL", "3")]);
        assert!(e.contains("not below CI_NODE_TOTAL=3"), "{e}");
        let e = err(&[("CI_NODE_INDEX", "2")]);
        assert!(e.contains("CI_NODE_TOTAL is not"), "{e}");
    }

    #[test]
    fn no_engine_or_several_are_errors_that_name_the_variables() {
        let e = err(&[]);
        for v in [
            "SLURM_ARRAY_TASK_ID",
            "JOB_COMPLETION_INDEX",
            "CI_NODE_INDEX",
        ] {
            assert!(e.contains(v), "{e}");
        }
        // Empty values are unset (a shell's `VAR=` export).
        let e = err(&[("SLURM_ARRAY_TASK_ID", "")]);
        assert!(e.contains("none of"), "{e}");
        let e = err(&[
            ("JOB_COMPLETION_INDEX", "1"),
            ("SHEEN_SHARD_COUNT", "2"),
            ("CI_NODE_INDEX", "1"),
            ("CI_NODE_TOTAL", "2"),
        ]);
        assert!(
            e.contains("JOB_COMPLETION_INDEX and CI_NODE_INDEX") && e.contains("ambiguous"),
            "{e}"
        );
    }
}
