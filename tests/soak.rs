//! The soak run's short form: one renderer, varied scenes (more kinds of pipeline than are
//! kept) from several threads. With scenes kept (the default), 10,000 renders: every probe
//! identical, the device's live objects, allocator bytes and kept scenes the same after
//! every block, and resident memory over the second half of the run grown by less than
//! 1 MiB. Without them, every render prepares its scene afresh and frees it: nothing is
//! left on the device after a block but the kept pipelines. (lavapipe keeps a few KiB a
//! prepared scene of its own, so resident memory is judged only where scenes are kept:
//! docs/reliability.md.)

mod common;

use sheen::soak::{run, SoakOptions, CYCLE};
use sheen::{RenderOptions, Renderer};
use std::process::Command;

#[test]
fn ten_thousand_renders_from_four_threads_keep_memory_and_objects_flat() {
    let r = common::gpu_renderer();
    let o = SoakOptions {
        renders: 10_000,
        threads: 4,
        block: 1_000,
    };
    let report = run(&r, &o, |_| {}).unwrap();
    assert_eq!(report.blocks.len(), 10);
    report.check().unwrap();
    let (half, last) = (&report.blocks[4], report.blocks.last().unwrap());
    // Every kind of the cycle is kept (the probe is one of them), within the bounds.
    let (scenes, bytes) = last.kept_scenes.unwrap();
    assert_eq!(scenes as u64, CYCLE);
    assert!(scenes <= sheen::KEPT_SCENES && bytes <= sheen::KEPT_SCENE_BYTES);
    let grown = last.resident_kib.unwrap() as i64 - half.resident_kib.unwrap() as i64;
    assert!(
        grown < 1024,
        "resident memory grew by {grown} KiB from {} to {} renders",
        half.renders,
        last.renders
    );
}

#[test]
fn without_kept_scenes_every_render_frees_what_it_made() {
    let r = Renderer::new(&RenderOptions {
        keep_scenes: Some(0),
        ..common::gpu_options()
    })
    .unwrap();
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
            live.fences - live.idle_commands,
            live.descriptor_pools
        ),
        (0, 0, 0, 0)
    );
    assert_eq!(last.kept_scenes, Some((0, 0)));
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
    let plot = dir.join("soak.png");
    let out = soak(&[
        "--renders",
        "30",
        "--block",
        "10",
        "--threads",
        "2",
        "--report",
        report.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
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
    let png = image::open(&plot).expect("the plot is a PNG").to_rgb8();
    assert_eq!(png.dimensions(), (900, 640));
    // Drawn on: not one colour.
    assert!(png.pixels().any(|p| p != png.get_pixel(0, 0)));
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
