//! SIGINT and SIGTERM during a long job: the frame (or case) being written finishes, no
//! temporary file is left, the exit status is 128 + the signal, and a rerun goes on where
//! the job stopped: the range the message names for `render --frames`, the same command for
//! a sharded one (its manifest knows what is done). The frames on disk are the bytes an
//! uninterrupted render gives.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const FRAMES: u32 = 3000;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheen-interrupt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("out")).unwrap();
    std::fs::write(
        d.join("anim.toml"),
        format!(
            "[output]\nwidth = 48\nheight = 40\n[[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
             [[object]]\nmesh = \"sphere\"\nsubdivisions = 24\nshading = \"phong\"\n\
             [animation]\nframes = {FRAMES}\n[[animation.key]]\nframe = 0\nposition = [0.0, 1.0, 5.0]\n\
             [[animation.key]]\nframe = {}\nposition = [4.0, 1.0, 3.0]\n",
            FRAMES - 1
        ),
    )
    .unwrap();
    d
}

fn sheen(d: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sheen"));
    c.current_dir(d)
        .env("SHEEN_VALIDATE", "1")
        .env("NODEVICE_SELECT", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn pngs(d: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    names
}

/// Every file in `out` besides the PNGs and the manifests' folder: temporary files.
fn strays(d: &Path) -> Vec<String> {
    std::fs::read_dir(d.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".png") && n != ".sheen")
        .collect()
}

/// Sends `signal` once the job has written a few frames; its exit status and stderr.
fn interrupt(d: &Path, child: Child, signal: &str) -> (Option<i32>, String) {
    let t = Instant::now();
    while pngs(d).len() < 5 {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no frame was written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Frame `k` rendered alone, uninterrupted.
fn alone(d: &Path, k: u32) -> Vec<u8> {
    let out = sheen(d)
        .args(["render", "anim.toml", "--frames"])
        .arg(format!("{k}..{}", k + 1))
        .args(["-o", "alone-####.png"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(d.join(format!("alone-{k:04}.png"))).unwrap()
}

fn frame(d: &Path, k: u32) -> Vec<u8> {
    std::fs::read(d.join(format!("out/f-{k:04}.png"))).unwrap()
}

#[test]
fn sigint_during_frames_finishes_the_frame_and_names_the_rest() {
    let d = dir("frames");
    let child = sheen(&d)
        .args(["render", "anim.toml", "--frames"])
        .arg(format!("0..{FRAMES}"))
        .args(["-o", "out/f-####.png"])
        .spawn()
        .unwrap();
    let (code, stderr) = interrupt(&d, child, "-INT");
    assert_eq!(code, Some(130), "{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("sheen: interrupted by SIGINT"))
        .unwrap_or_else(|| panic!("{stderr}"));
    let done: usize = line
        .split(": ")
        .nth(2)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(done < FRAMES as usize, "{line}");
    assert!(
        line.ends_with(&format!("--frames {done}..{FRAMES} renders the rest")),
        "{line}"
    );
    // The frames done are 0..done, each whole; nothing else is there.
    let names = pngs(&d);
    assert_eq!(names.len(), done, "{line}");
    assert_eq!(names.last().unwrap(), &format!("f-{:04}.png", done - 1));
    assert!(strays(&d).is_empty(), "{:?}", strays(&d));
    assert_eq!(frame(&d, done as u32 - 1), alone(&d, done as u32 - 1));
    // The range it named renders the rest.
    let rest = sheen(&d)
        .args(["render", "anim.toml", "--frames"])
        .arg(format!("{done}..{FRAMES}"))
        .args(["-o", "out/f-####.png"])
        .output()
        .unwrap();
    assert!(
        rest.status.success(),
        "{}",
        String::from_utf8_lossy(&rest.stderr)
    );
    assert_eq!(pngs(&d).len(), FRAMES as usize);
    assert_eq!(frame(&d, done as u32), alone(&d, done as u32));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sigterm_during_a_sharded_job_exits_143_and_the_same_command_resumes() {
    let d = dir("shard");
    let args = |c: &mut Command| {
        c.args(["render", "anim.toml", "--frames"])
            .arg(format!("0..{FRAMES}"))
            .args(["-o", "out/f-####.png", "--shard", "0/1"]);
    };
    let mut first = sheen(&d);
    args(&mut first);
    let (code, stderr) = interrupt(&d, first.spawn().unwrap(), "-TERM");
    assert_eq!(code, Some(143), "{stderr}");
    assert!(
        stderr.contains("the same command renders the rest") && stderr.contains("SIGTERM"),
        "{stderr}"
    );
    let done = pngs(&d).len();
    assert!(done >= 5 && done < FRAMES as usize, "{done}");
    assert!(strays(&d).is_empty(), "{:?}", strays(&d));
    let before: Vec<Vec<u8>> = (0..done as u32).map(|k| frame(&d, k)).collect();
    let mut again = sheen(&d);
    args(&mut again);
    let out = again.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&format!("{done} already done")), "{stdout}");
    assert_eq!(pngs(&d).len(), FRAMES as usize);
    // The frames written before the stop were not written again, and the first of the
    // rest is an uninterrupted render's.
    for (k, bytes) in before.iter().enumerate() {
        assert_eq!(&frame(&d, k as u32), bytes);
    }
    assert_eq!(frame(&d, done as u32), alone(&d, done as u32));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sigterm_during_a_golden_suite_stops_between_cases() {
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    let d = dir("suite");
    let mut child = sheen(&d)
        .arg("test")
        .arg(&suite)
        .args(["--junit", "junit.xml"])
        .spawn()
        .unwrap();
    // The first case's line, then the signal.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    while !seen
        .lines()
        .any(|l| l.starts_with("sheen: ") && l.contains("pass"))
    {
        let mut line = String::new();
        assert!(
            stderr.read_line(&mut line).unwrap() > 0,
            "no case ran: {seen}"
        );
        seen += &line;
    }
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{seen}{rest}");
    assert!(
        rest.lines()
            .any(|l| l.starts_with("sheen: interrupted by SIGTERM:") && l.contains("cases done")),
        "{rest}"
    );
    assert!(
        !d.join("junit.xml").exists(),
        "a report of a partial run was written"
    );
    let _ = std::fs::remove_dir_all(&d);
}
