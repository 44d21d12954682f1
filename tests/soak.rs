//! The soak run's short form: one renderer, varied scenes (more kinds of pipeline than are
//! kept) from several threads; every probe identical and the device's live objects and
//! allocator bytes the same after every block. Resident memory is printed by `sheen soak`,
//! not asserted here: lavapipe keeps a few KiB a render of its own
//! (docs/performance.md#kept-pipelines).

mod common;

use sheen::soak::{run, SoakOptions};
use std::process::Command;

#[test]
fn blocks_of_varied_renders_from_three_threads_leave_nothing_behind() {
    let r = common::gpu_renderer();
    let o = SoakOptions {
        renders: 240,
        threads: 3,
        block: 80,
    };
    let mut seen = 0;
    let report = run(&r, &o, |_| seen += 1).unwrap();
    assert_eq!((seen, report.blocks.len()), (3, 3));
    report.check().unwrap();
    let last = report.blocks.last().unwrap();
    let live = last.live.expect("the GPU backend counts its objects");
    assert_eq!(
        (
            live.buffers,
            live.images,
            live.fences,
            live.descriptor_pools
        ),
        (0, 0, 0, 0)
    );
    // The cycle needs more pipelines than are kept: the bound holds, and is reached.
    assert_eq!(last.kept_pipelines, Some(sheen::gpu::KEPT_PIPELINES));
    assert!(last.median_ms > 0.0 && last.resident_kib.is_some());
}

fn soak(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .arg("soak")
        .args(args)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the sheen binary runs")
}

#[test]
fn the_command_prints_every_block_and_writes_its_report() {
    let dir = std::env::temp_dir().join(format!("sheen-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let report = dir.join("soak.json");
    let out = soak(&[
        "--renders",
        "30",
        "--block",
        "10",
        "--threads",
        "2",
        "--report",
        report.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.matches("probe identical").count(), 3, "{stdout}");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(json["blocks"].as_array().unwrap().len(), 3);
    assert_eq!(json["blocks"][2]["renders"], 30);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_renders_is_one_line_and_exit_1() {
    let out = soak(&["--renders", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .collect();
    assert_eq!(
        lines,
        ["sheen: soak: --renders, --block and --threads must all be at least 1"]
    );
}
