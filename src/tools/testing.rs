//! Golden-image assertions for your own `cargo test`.
//!
//! ```no_run
//! use sheen::image::Format;
//! use sheen::testing::{assert_matches, Thresholds};
//! let scene = sheen::Scene::default_scene();
//! let renderer = sheen::Renderer::new(&sheen::RenderOptions::default()).unwrap();
//! let image = renderer.render(&scene, Format::Png).unwrap().image;
//! assert_matches(&image, "goldens/default.png", &Thresholds { max_abs: Some(2.0 / 255.0), ..Thresholds::default() });
//! ```
//!
//! With `SHEEN_BLESS=1` a missing or differing golden is written instead of failing. On
//! failure `NAME-actual.png`, `NAME-expected.png` and `NAME-diff.png` are written to
//! `$SHEEN_ARTIFACTS` (default `target/sheen-artifacts`) for CI to upload.

#![forbid(unsafe_code)]

pub use crate::golden::Thresholds;
use crate::golden::{check_golden, BlessMode, Outcome};
use crate::image::Image;
use std::path::{Path, PathBuf};

/// Where failure artifacts go.
pub fn artifacts_dir() -> PathBuf {
    std::env::var_os("SHEEN_ARTIFACTS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/sheen-artifacts"))
}

/// Panics (with the failed thresholds and the artifact paths) unless `image` matches the
/// golden at `golden` within `thresholds`. Blesses with `SHEEN_BLESS=1`.
#[track_caller]
pub fn assert_matches(image: &Image, golden: impl AsRef<Path>, thresholds: &Thresholds) {
    let golden = golden.as_ref();
    let bless = BlessMode::from_env();
    if let Some(dir) = golden.parent().filter(|d| !d.as_os_str().is_empty()) {
        if bless.is_on() {
            let _ = std::fs::create_dir_all(dir);
        }
    }
    match check_golden(image, golden, thresholds, bless, &artifacts_dir()) {
        Ok(Outcome::Pass(_)) | Ok(Outcome::Blessed(_)) => {}
        Ok(Outcome::Missing) => panic!(
            "{}: golden image is missing; run with SHEEN_BLESS=1 to write it",
            golden.display()
        ),
        Ok(Outcome::Fail(v, files)) => {
            let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
            panic!(
                "{}: {} (artifacts: {})",
                golden.display(),
                v.line(),
                names.join(", ")
            )
        }
        Err(e) => panic!("{}: {e}", golden.display()),
    }
}
