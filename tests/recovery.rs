//! Device loss, exhaustion and hangs, injected at the failure points: the render in flight
//! fails with one error naming the call and the result, and the next render on the same
//! `Renderer` gives the image it would have given, on a new device where the old one is
//! lost or hung and on the same one where memory ran out. Each row of the fault matrix in
//! docs/reliability.md is a case here.

mod common;

use sheen::gpu::FaultKind;
use sheen::image::{Format, Image};
use sheen::{Error, RenderOptions, Renderer, Scene};
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

fn scene() -> Scene {
    let mut s = Scene::default_scene();
    s.output.width = 80;
    s.output.height = 60;
    s
}

/// Renders `scene` with `kind` armed at the `n`-th `step` (any step where `None`); returns
/// the error and the step that failed, or `None` where the render passed every step.
fn inject(
    r: &Renderer,
    kind: FaultKind,
    step: Option<&str>,
    n: u32,
) -> Option<(Error, &'static str)> {
    // A kept scene would skip the preparation's steps: every case prepares afresh.
    r.forget_kept_scenes();
    let g = r.gpu().unwrap();
    g.arm_fault(kind, step, n);
    let result = r.render(&scene(), Format::Png);
    let hit = g.fault_hit();
    g.arm_fault(kind, Some("no such step"), 0);
    match (result, hit) {
        (Err(e), Some(step)) => Some((e, step)),
        (Ok(_), None) => None,
        (Ok(_), Some(step)) => panic!("{step} failed, yet the render succeeded"),
        (Err(e), None) => panic!("no fault was hit, yet: {e}"),
    }
}

/// After a fault: the error names the step, the device was replaced exactly when the
/// fault loses it, and the next render gives the expected bytes.
fn recovers(r: &Renderer, kind: FaultKind, step: Option<&str>, n: u32, expected: &Image) -> bool {
    let before = r.gpu().unwrap();
    let Some((e, hit)) = inject(r, kind, step, n) else {
        return false;
    };
    let message = e.to_string();
    assert!(message.contains(hit), "{kind:?} at {hit}: {message}");
    assert!(!message.contains('\n'), "one line: {message}");
    let loses = matches!(kind, FaultKind::DeviceLost | FaultKind::Timeout);
    assert_eq!(e.loses_device(), loses, "{kind:?} at {hit}: {message}");
    let again = r
        .render(&scene(), Format::Png)
        .unwrap_or_else(|e| panic!("{kind:?} at {hit}: the next render failed: {e}"));
    assert!(
        again.image == *expected,
        "{kind:?} at {hit}: the image differs"
    );
    let after = r.gpu().unwrap();
    assert_eq!(
        !Arc::ptr_eq(&before, &after),
        loses,
        "{kind:?} at {hit}: a new device exactly when the old one is lost"
    );
    assert!(!after.is_lost());
    true
}

#[test]
fn each_row_of_the_fault_matrix_fails_one_render_and_the_next_recovers() {
    let r = common::gpu_renderer();
    let expected = common::gpu(&scene(), Format::Png);
    for (kind, step) in [
        (FaultKind::DeviceLost, "vkQueueSubmit"),
        (FaultKind::DeviceLost, "vkWaitForFences"),
        (FaultKind::Timeout, "vkWaitForFences"),
        (FaultKind::OutOfDeviceMemory, "allocate buffer memory"),
        (FaultKind::OutOfDeviceMemory, "allocate image memory"),
        (FaultKind::OutOfDeviceMemory, "vkCreateDescriptorPool"),
        (FaultKind::OutOfHostMemory, "vkCreateImage"),
        (FaultKind::OutOfHostMemory, "vkAllocateCommandBuffers"),
    ] {
        assert!(
            recovers(&r, kind, Some(step), 0, &expected),
            "{kind:?}: no {step} in a render"
        );
    }
}

#[test]
fn the_device_lost_at_any_step_of_a_render_is_recovered_from() {
    let r = common::gpu_renderer();
    let expected = common::gpu(&scene(), Format::Png);
    let mut steps = 0;
    while recovers(&r, FaultKind::DeviceLost, None, steps, &expected) {
        steps += 1;
    }
    // Every creation, allocation, recording, submit and wait of one render.
    assert!(steps >= 20, "only {steps} failure points in a render");
    let mut waits = 0;
    while recovers(
        &r,
        FaultKind::Timeout,
        Some("vkWaitForFences"),
        waits,
        &expected,
    ) {
        waits += 1;
    }
    // The frame's wait, and on the staged memory path the upload's.
    assert!(waits >= 1, "{waits} waits");
}

#[test]
fn a_wait_longer_than_the_timeout_fails_instead_of_hanging() {
    // A frame that takes milliseconds on lavapipe, against a timeout of one nanosecond.
    let r = Renderer::new(&RenderOptions {
        gpu_timeout: Some(Duration::from_nanos(1)),
        ..common::gpu_options()
    })
    .unwrap();
    let mut heavy = Scene::default_scene();
    heavy.output.width = 1024;
    heavy.output.height = 1024;
    heavy.output.msaa = 4;
    for o in &mut heavy.objects {
        o.subdivisions = 200;
    }
    let first = r.gpu().unwrap();
    let e = r
        .render(&heavy, Format::Png)
        .err()
        .expect("the wait times out");
    assert!(matches!(e, Error::GpuTimeout { .. }), "{e}");
    let message = e.to_string();
    assert!(
        message.contains("did not finish within 0.000000001 s")
            && message.contains("--gpu-timeout"),
        "{message}"
    );
    assert!(first.is_lost());
    // The next render opens the device again (and times out again, at this limit).
    let _ = r.render(&heavy, Format::Png);
    assert!(!Arc::ptr_eq(&first, &r.gpu().unwrap()));
}

fn sheen(args: &[&str], fault: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .args(args)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .env("SHEEN_FAULT", fault)
        .output()
        .expect("the sheen binary runs")
}

fn sheen_lines(out: &std::process::Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_lost_device_in_the_command_line_is_one_line_exit_1_and_no_file_touched() {
    let dir = std::env::temp_dir().join(format!("sheen-recovery-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_png = dir.join("out.png");
    std::fs::write(&out_png, b"the user's earlier image").unwrap();
    for fault in [
        "device_lost@vkQueueSubmit",
        "timeout@vkWaitForFences",
        "out_of_device_memory@allocate image memory",
    ] {
        let out = sheen(&["render", "-o", out_png.to_str().unwrap()], fault);
        assert_eq!(out.status.code(), Some(1), "{fault}");
        let lines = sheen_lines(&out);
        assert_eq!(lines.len(), 1, "{fault}: {lines:?}");
        let step = fault.split(['@', '#']).nth(1).unwrap();
        assert!(lines[0].contains(step), "{fault}: {lines:?}");
        assert_eq!(
            std::fs::read(&out_png).unwrap(),
            b"the user's earlier image",
            "{fault}: the output was touched"
        );
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "{fault}: a temporary file was left");
    }
    let out = sheen(
        &["render", "-o", out_png.to_str().unwrap()],
        "lost@vkQueueSubmit",
    );
    assert_eq!(out.status.code(), Some(1));
    let lines = sheen_lines(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("SHEEN_FAULT=\"lost@vkQueueSubmit\""),
        "{lines:?}"
    );
    // A step that matches nothing (a typo) injects nothing: it is refused, naming the
    // steps there are, rather than let a fault test pass without its fault.
    let out = sheen(
        &["render", "-o", out_png.to_str().unwrap()],
        "device_lost@vkQueueSubmitt",
    );
    assert_eq!(out.status.code(), Some(1));
    let lines = sheen_lines(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("no step is named \"vkQueueSubmitt\"; the steps are ")
            && sheen::gpu::FAULT_STEPS.iter().all(|s| lines[0].contains(s)),
        "{lines:?}"
    );
    assert_eq!(
        std::fs::read(&out_png).unwrap(),
        b"the user's earlier image"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
