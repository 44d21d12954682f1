//! The soak's short forms: every pattern of the loops people write ([`Pattern`]), each long
//! enough after its warm-up that the growth a driver quirk once caused fails its judgement
//! ([`sheen::soak::SoakReport::check`]: probes identical, every live count flat, no
//! pipeline built again where every scene stays kept, memory within 2 MiB), with the
//! validation layer on; the evicting patterns' memory is judged in a run without it, whose
//! own state grows with every object made. Each short form fails on the build before the
//! shaders hid their uniform branches from lavapipe. The long form is one command
//! (docs/reliability.md).

mod common;

use sheen::soak::{run, Pattern, SoakOptions, SoakReport};
use sheen::{RenderOptions, Renderer};
use std::process::Command;
use std::sync::Mutex;

/// One soak at a time: memory is the process's, which the test harness shares between its
/// test threads, so a soak running beside another would be judged on both.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// `pattern` for `renders` renders in blocks of `block`, judged; the report, or the
/// judgement's failure with every block's figures.
fn soak(pattern: Pattern, renders: u64, block: u64) -> SoakReport {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let r = common::gpu_renderer();
    let o = SoakOptions {
        pattern,
        renders,
        threads: None,
        block,
        warmup: None,
    };
    let report = run(&r, &o, |_| {}).unwrap();
    assert_eq!(report.blocks.len() as u64, renders.div_ceil(block));
    if let Err(e) = report.check() {
        let blocks: Vec<String> = report
            .blocks
            .iter()
            .map(|b| format!("{}: {:?}", b.renders, b.stats))
            .collect();
        panic!("{}: {e}\n{}", pattern.name(), blocks.join("\n"));
    }
    report
}

#[test]
fn one_scene_from_one_thread() {
    // A flat sphere: the stage lavapipe once compiled anew every frame, 160 KiB a render.
    let report = soak(Pattern::One, 2_000, 250);
    let last = &report.blocks.last().unwrap().stats;
    assert_eq!((last.kept_scenes, last.pipelines_built), (1, Some(1)));
    assert_eq!(last.hides_uniform_branches, Some(true), "lavapipe");
}

#[test]
fn sixty_variants_all_kept() {
    let report = soak(Pattern::Kept, 2_400, 300);
    let last = &report.blocks.last().unwrap().stats;
    assert_eq!(last.kept_scenes, 60, "every variant kept, none evicted");
    assert!(last.kept_pipelines < Some(sheen::gpu::KEPT_PIPELINES));
}

#[test]
fn more_variants_than_are_kept() {
    let report = soak(Pattern::Evicted, 1_200, 150);
    let last = &report.blocks.last().unwrap().stats;
    assert_eq!(last.kept_scenes, sheen::KEPT_SCENES, "the bound, reached");
    assert_eq!(last.kept_pipelines, Some(sheen::gpu::KEPT_PIPELINES));
    assert!(
        last.pipelines_built > Some(1_000),
        "evicted pipelines are built again: {:?}",
        last.pipelines_built
    );
}

#[test]
fn textured_and_layered_variants() {
    let report = soak(Pattern::Textured, 1_600, 200);
    let last = &report.blocks.last().unwrap().stats;
    assert_eq!(
        last.kept_scenes, 24,
        "the OBJ's scenes kept by its files' stamps too"
    );
    assert!(last.live.unwrap().samplers > 0 && last.live.unwrap().images > 0);
}

#[test]
fn four_threads_mixing_every_pattern() {
    let report = soak(Pattern::Mixed, 3_200, 400);
    assert_eq!(report.threads, 4);
}

#[test]
fn the_evicting_patterns_hold_the_heap_flat_without_the_validation_layer() {
    // The validation layer's own state grows with every object made (the evicting
    // patterns make and destroy scenes and pipelines by design), so their memory is judged
    // in a run without it: `sheen soak` in a process of its own, exit status 0 only if its
    // judgement passed. The runs above judge the same patterns' counts under validation.
    // The build before the shaders hid their uniform branches grew the heap here by 2.6
    // KiB a render of `evicted` (a shader state lavapipe never freed, one per pipeline),
    // 6 MiB over these renders.
    for (pattern, renders, block) in [("evicted", "2400", "300"), ("mixed", "3200", "400")] {
        let out = Command::new(env!("CARGO_BIN_EXE_sheen"))
            .args([
                "soak",
                "--pattern",
                pattern,
                "--renders",
                renders,
                "--block",
                block,
            ])
            .env_remove("SHEEN_VALIDATE")
            .env("NODEVICE_SELECT", "1")
            .output()
            .expect("the sheen binary runs");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains(&format!("{pattern}: passed")),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn without_kept_scenes_every_render_frees_what_it_made() {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let r = Renderer::new(&RenderOptions {
        keep_scenes: Some(0),
        ..common::gpu_options()
    })
    .unwrap();
    let o = SoakOptions {
        pattern: Pattern::Kept,
        renders: 240,
        threads: Some(3),
        block: 80,
        warmup: None,
    };
    let mut seen = 0;
    let report = run(&r, &o, |_| seen += 1).unwrap();
    assert_eq!((seen, report.blocks.len()), (3, 3));
    report.check().unwrap();
    let last = &report.blocks.last().unwrap().stats;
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
    assert_eq!((last.kept_scenes, last.kept_scene_bytes), (0, 0));
    assert!(last.resident_kib.is_some() && last.heap_kib.is_some());
}

fn sheen_soak(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .arg("soak")
        .args(args)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the sheen binary runs")
}

#[test]
fn the_command_prints_every_block_and_writes_its_report_and_plot() {
    let dir = std::env::temp_dir().join(format!("sheen-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let report = dir.join("soak.json");
    let plot = dir.join("soak.png");
    let out = sheen_soak(&[
        "--pattern",
        "one",
        "--renders",
        "30",
        "--block",
        "10",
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
    assert!(
        stdout.contains("1 scenes kept") && stdout.contains("one: passed"),
        "{stdout}"
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(json[0]["pattern"], "one");
    assert_eq!(json[0]["blocks"].as_array().unwrap().len(), 3);
    assert_eq!(json[0]["blocks"][2]["renders"], 30);
    assert_eq!(json[0]["blocks"][2]["stats"]["kept_scenes"], 1);
    let png = image::open(&plot).expect("the plot is a PNG").to_rgb8();
    assert_eq!(png.dimensions(), sheen::tools::soak_plot::SIZE);
    // Drawn on: not one colour.
    assert!(png.pixels().any(|p| p != png.get_pixel(0, 0)));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_renders_is_one_line_and_exit_1() {
    let out = sheen_soak(&["--renders", "0"]);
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

#[test]
fn a_soak_ends_at_the_first_sigterm() {
    // A soak's loop does not look at the stop flag that `--frames` and `test` honour, so
    // it must leave SIGTERM to its default: one `kill` ends it, not a second.
    let mut child = Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(["soak", "--pattern", "one", "--renders", "100000000"])
        .env("NODEVICE_SELECT", "1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the sheen binary runs");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the soak was still rendering when the signal went"
    );
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > std::time::Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("still running 20 s after SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    // Ended by the signal itself, not by an exit of its own.
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(status.signal(), Some(15), "{status:?}");
}
