//! The HTML report of `sheen test` in a real browser: a small suite (two passing scenes from
//! `examples/suite`, one with depth and object-id layers, and a failing case whose golden is
//! another scene's image) is run through the library with every render kept, the report is
//! written, and headless Chromium (Debian's `chromium`) opens it twice: with `?selftest`,
//! whose result the page writes into `<pre id="selftest">` of the dumped DOM (every image
//! decoded, every slider moves its overlay's clip, the filter leaves only failing cards),
//! and for a screenshot, which must exist and not be blank. A missing `chromium` is a
//! failure saying how to install it, never a skip.

use sheen::image::Image;
use sheen::suite::run_keeping;
use sheen::tools::html_report::{step_summary, write_html};
use sheen::{Backend, RenderOptions, Renderer};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM_MISSING: &str = "headless Chromium is needed for the HTML report test: \
     install Debian's chromium (apt-get install --no-install-recommends chromium; \
     scripts/setup installs it), or set SHEEN_CHROMIUM to a Chromium binary";

/// Runs Chromium headless with `args` and returns its standard output; fails the test when
/// it is missing, fails or runs past a minute.
fn chromium(profile: &Path, args: &[String]) -> String {
    let bin = std::env::var("SHEEN_CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let out = profile.join("stdout.txt");
    let mut child = Command::new(&bin)
        .args([
            "--headless=new",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            "--virtual-time-budget=5000",
        ])
        .arg(format!(
            "--user-data-dir={}",
            profile.join("profile").display()
        ))
        .args(args)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{CHROMIUM_MISSING} ({bin}: {e})"));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{bin} ran past 60 s with {args:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "{bin} {args:?} failed: {status}");
    std::fs::read_to_string(&out).unwrap()
}

fn url(index: &Path, query: &str) -> String {
    format!("file://{}{query}", index.display())
}

#[test]
fn the_report_loads_its_images_and_its_sliders_move_in_headless_chromium() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("html-report");
    let _ = std::fs::remove_dir_all(&root);
    let (suite, artifacts, report) = (
        root.join("suite"),
        root.join("artifacts"),
        root.join("report"),
    );
    std::fs::create_dir_all(&suite).unwrap();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    for f in [
        "spheres.toml",
        "spheres.png",
        "layers.toml",
        "layers.png",
        "layers.depth.exr",
        "layers.object_id.exr",
    ] {
        std::fs::copy(examples.join(f), suite.join(f)).unwrap();
    }
    // A failing case: the torus scene checked against the layers scene's image (one size).
    std::fs::copy(examples.join("torus_rect.toml"), suite.join("wrong.toml")).unwrap();
    std::fs::copy(examples.join("layers.png"), suite.join("wrong.png")).unwrap();

    let renderer = Renderer::new(&RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        no_cache: true,
        ..RenderOptions::default()
    })
    .expect("a Vulkan device (install mesa-vulkan-drivers and vulkan-validationlayers)");
    let cases = run_keeping(&suite, &renderer, false, &artifacts, true, |_| {}).unwrap();
    let status: Vec<(&str, &str)> = cases
        .iter()
        .map(|c| (c.name.as_str(), c.status()))
        .collect();
    assert_eq!(
        status,
        [("layers", "pass"), ("spheres", "pass"), ("wrong", "FAIL")],
        "{}",
        sheen::suite::table(&cases)
    );
    assert_eq!(
        cases[0].renders.len(),
        3,
        "colour, depth and object_id are kept"
    );

    let index = write_html(&cases, &report, &artifacts).unwrap();
    assert_eq!(index, report.join("index.html"));
    let html = std::fs::read_to_string(&index).unwrap();
    for banned in ["http://", "https://", "<link", "<script src"] {
        assert!(
            !html.contains(banned),
            "the page is not self-contained: {banned}"
        );
    }
    for layer in ["color", "depth", "object_id"] {
        assert!(
            html.contains(&format!("<h3>{layer} ")),
            "{layer} is missing"
        );
    }
    assert!(html.contains("worst pixels") && html.contains("≤ 0.00784313725490196"));
    let images = html.matches("<img ").count();
    let sliders = html.matches("class=\"slider\"").count();
    // Five pictures per layer (three panels, two in the overlay): colour of three cases and
    // the two layers of one.
    assert_eq!((images, sliders), (25, 5));
    for src in html.split("src=\"").skip(1) {
        let name = &src[..src.find('"').unwrap()];
        assert!(
            report.join(name).exists(),
            "{name} is not beside index.html"
        );
    }

    let dom = chromium(&root, &["--dump-dom".into(), url(&index, "?selftest")]);
    let selftest = dom
        .split("<pre id=\"selftest\">")
        .nth(1)
        .and_then(|s| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("no selftest result in the DOM:\n{dom}"));
    assert_eq!(
        selftest,
        format!("images {images}/{images} ok; sliders {sliders}/{sliders} ok; filter 1/3 ok")
    );

    let shot = root.join("screenshot.png");
    chromium(
        &root,
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1280,1600".into(),
            url(&index, ""),
        ],
    );
    let png = Image::load(&shot).expect("Chromium wrote the screenshot");
    assert_eq!((png.width, png.height), (1280, 1600));
    let mut colours: Vec<[u8; 4]> = png
        .rgba8()
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 100,
        "the screenshot is blank: {} colours",
        colours.len()
    );

    let md = step_summary(&cases);
    std::fs::write(root.join("step-summary.md"), &md).unwrap();
    assert!(
        md.starts_with("### ❌ sheen test: 3 cases: 2 passed, 1 failed"),
        "{md}"
    );
    assert!(md.contains("| wrong | **FAIL** | max_abs "), "{md}");
}

/// `sheen test DIR --html REPORT_DIR` writes the report and says where, and in GitHub
/// Actions appends the Markdown table to the step summary.
#[test]
fn the_test_command_writes_the_report_and_the_step_summary() {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/tmp/html-report-cli");
    let _ = std::fs::remove_dir_all(&d);
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    for f in ["spheres.toml", "spheres.png"] {
        std::fs::copy(root.join(f), suite.join(f)).unwrap();
    }
    let summary = d.join("summary.md");
    let o = Command::new(env!("CARGO_BIN_EXE_sheen"))
        .current_dir(&d)
        .args([
            "test",
            "suite",
            "--cpu",
            "--html",
            "report",
            "--artifacts",
            "arts",
        ])
        .env("GITHUB_STEP_SUMMARY", &summary)
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("report/index.html"), "{text}");
    let html = std::fs::read_to_string(d.join("report/index.html")).unwrap();
    assert!(html.contains("spheres"), "the page names the case");
    let md = std::fs::read_to_string(&summary).unwrap();
    assert!(md.contains("| spheres |") || md.contains("spheres"), "{md}");
    assert!(md.contains("1 passed"), "{md}");
    std::fs::remove_dir_all(&d).unwrap();
}
