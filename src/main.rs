//! The `sheen` command line: parse, dispatch to the subcommand's `exec` in `cli/`, print
//! the error and exit with its status. Each subcommand's arguments and output live in its
//! own file; what it does lives in the library.

mod cli;

use clap::{Parser, Subcommand};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "sheen",
    version,
    about = "Offscreen Vulkan renderer of the classic illumination model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in default scene without SCENE) to PNG or EXR.
    Render(cli::render::RenderArgs),
    /// Measure where a frame's time goes: specialized vs generic pipelines, one frame at a
    /// time vs two in flight, cold vs cached pipelines.
    Bench(cli::bench::BenchArgs),
    /// Compare image A with the reference B: max abs error, RMSE, PSNR and FLIP over all
    /// pixels and over B's interior, and the pixels covered in one image only.
    Compare(cli::compare::CompareArgs),
    /// Render every DIR/*.toml and compare it with its golden image (DIR/NAME.png or .exr).
    Test(cli::test::TestArgs),
    /// Sweep techniques and settings against the analytic ground truth: error vs GPU time.
    Study(cli::study::StudyArgs),
    /// List the Vulkan devices the loader sees.
    Devices(cli::devices::DevicesArgs),
    /// Render many varied scenes with one renderer from several threads and report, block by
    /// block, memory, live device objects, kept pipelines, time and a probe's bytes.
    Soak(cli::soak::SoakArgs),
}

/// SIGINT and SIGTERM ask long jobs to stop after the unit being written
/// ([`sheen::stop`]); a second one ends the process at once, as the shell's default would.
fn stop_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let again = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registration fails only for a signal that cannot be caught; these two can.
        let _ =
            signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, again.clone());
        let _ = signal_hook::flag::register(signal, again.clone());
        let _ = signal_hook::flag::register_usize(signal, sheen::stop::flag(), signal as usize);
    }
}

fn main() {
    let start = Instant::now();
    // Before any thread or driver allocates: lavapipe's per-frame storage comes from our heap.
    sheen::gpu::host::adopt_heap_policy();
    let cli = Cli::parse();
    // Only the commands whose loops look at the stop flag (frames and scene batches, golden
    // suites) take the signals over; elsewhere (a study, a soak, a bench) a caught signal
    // would be a kill that does nothing, so the default ends the process.
    if matches!(cli.command, Command::Render(_) | Command::Test(_)) {
        stop_on_signals();
    }
    // `compare` and `test` are checks: a usage or I/O error exits with 2, a failed check 1.
    let checks = matches!(cli.command, Command::Compare(_) | Command::Test(_));
    let result = match cli.command {
        Command::Render(a) => cli::render::exec(a, start),
        Command::Bench(a) => cli::bench::exec(a, start),
        Command::Compare(a) => cli::compare::exec(a),
        Command::Test(a) => cli::test::exec(a),
        Command::Study(a) => cli::study::exec(a),
        Command::Devices(a) => cli::devices::exec(a, start),
        Command::Soak(a) => cli::soak::exec(a),
    };
    if let Err(e) = result {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("sheen: {msg}");
        if let Some(sheen::Error::Interrupted { signal, .. }) = e.downcast_ref::<sheen::Error>() {
            // The shell's convention: 128 + the signal (130 for SIGINT, 143 for SIGTERM).
            std::process::exit(128 + signal);
        }
        let code = if e.downcast_ref::<cli::Failed>().is_some() || !checks {
            1
        } else {
            2
        };
        std::process::exit(code);
    }
}
