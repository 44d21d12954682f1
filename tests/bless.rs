//! `sheen test --bless=MODE`: which goldens each mode writes, and the line that names them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sheen(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen"))
        .current_dir(dir)
        .args(args)
        .env_remove("SHEEN_BLESS")
        .env_remove("GITHUB_STEP_SUMMARY")
        .output()
        .expect("sheen runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn bless_modes_write_only_what_they_cover() {
    let d = std::env::temp_dir().join(format!("sheen-bless-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    std::fs::copy(root.join("spheres.toml"), suite.join("spheres.toml")).unwrap();
    let golden = suite.join("spheres.png");
    let cpu = ["test", "suite", "--cpu"];
    let with = |extra: &[&str]| sheen(&d, &[&cpu[..], extra].concat());

    // `changed` never creates a golden.
    let o = with(&["--bless=changed"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        !golden.exists() && text(&o).contains("is missing"),
        "{}",
        text(&o)
    );
    // `missing` writes it and names it.
    let o = with(&["--bless=missing"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        stdout.contains("sheen: wrote 1 golden: suite/spheres.png"),
        "{stdout}"
    );
    // A passing golden: only `all` rewrites it; the bare flag writes nothing.
    let o = with(&["--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!text(&o).contains("sheen: wrote"), "{}", text(&o));
    // The bare flag before the folder, as it was written before modes existed.
    let o = sheen(&d, &["test", "--bless", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = with(&["--bless=all"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains("blessed: rewrote suite/spheres.png"),
        "{}",
        text(&o)
    );
    // The mode after a space, as most command lines take a value: after the folder or
    // before it; a word that is neither a mode nor wanted as the folder is refused.
    std::fs::remove_file(&golden).unwrap();
    let o = with(&["--bless", "missing"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("sheen: wrote 1 golden: suite/spheres.png"),
        "{}",
        text(&o)
    );
    let o = sheen(&d, &["test", "--bless", "changed", "suite", "--cpu"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!text(&o).contains("sheen: wrote"), "{}", text(&o));
    let o = with(&["--bless", "sometimes"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let lines: Vec<String> = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("sheen: "))
        .map(str::to_string)
        .collect();
    assert_eq!(
        lines,
        ["sheen: --bless \"sometimes\": MODE is one of missing, changed, all"]
    );
    // SHEEN_BLESS takes the same words.
    std::fs::remove_file(&golden).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sheen"))
        .current_dir(&d)
        .args(cpu)
        .env("SHEEN_BLESS", "missing")
        .env_remove("GITHUB_STEP_SUMMARY")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(golden.exists());
    std::fs::remove_dir_all(&d).unwrap();
}
