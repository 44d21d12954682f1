//! Times `Renderer::render` called again and again on one scene: the Rust library's cost
//! per call, against which the Python package's overhead is measured
//! (`comparators/python/bench.py`).
//!
//! `cargo run --release --example render_calls -- SCENE.toml [CALLS]` prints one JSON line:
//! `{"device": ..., "calls": N, "median_ms": ...}`.

use sheen::image::Format;
use sheen::{RenderOptions, Renderer, Scene};
use std::time::Instant;

fn main() -> Result<(), sheen::Error> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or_else(|| sheen::Error::Usage("usage: render_calls SCENE.toml [CALLS]".into()))?;
    let calls: usize = args.next().and_then(|n| n.parse().ok()).unwrap_or(50);
    let scene = Scene::load(path.as_ref())?;
    let renderer = Renderer::new(&RenderOptions::default())?;
    for _ in 0..3 {
        renderer.render(&scene, Format::Png)?;
    }
    let mut ms: Vec<f64> = (0..calls.max(1))
        .map(|_| {
            let t = Instant::now();
            renderer
                .render(&scene, Format::Png)
                .map(|_| t.elapsed().as_secs_f64() * 1e3)
        })
        .collect::<Result<_, _>>()?;
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    let median = if n % 2 == 1 {
        ms[n / 2]
    } else {
        0.5 * (ms[n / 2 - 1] + ms[n / 2])
    };
    println!(
        "{{\"device\": {:?}, \"calls\": {n}, \"median_ms\": {median}}}",
        renderer.device_name()
    );
    Ok(())
}
