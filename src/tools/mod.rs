//! The tools built on the engine: measurement, sequences, studies, golden-image testing and
//! image comparison. Each calls the engine's public API (`Renderer`, `GpuRenderer`,
//! `Scene`, `Image`) and never re-does its dispatch over the backends.
//!
//! | module | what it is |
//! |---|---|
//! | `batch` | frames of a camera path, and several scenes, written off the render thread |
//! | `bench` | `sheen bench`: where a frame's time goes, the scaling table, threads |
//! | `study` | `sheen study`: error against time over a sweep, the Pareto front, the diagram |
//! | `golden`, `suite`, `testing` | thresholds and verdicts, `sheen test` and JUnit, `assert_matches` |
//! | `html_report` | `sheen test --html`: the self-contained report page, the GitHub step summary |
//! | `compare`, `flip`, `heatmap` | error metrics, FLIP, the `--diff` heatmap |
//! | `target` | `render --target`: calibrate, fit error and time models, render at least cost |
//! | `writer` | encoding and writing on an idle-priority thread |
//! | `shard` | `--shard I/N`: units split over cluster tasks, manifests, resumption, merges |
//! | `single` | one scene to one image: render or `--target`, reference, outputs, report |
//! | `soak` | `sheen soak`: one renderer, the loops people write, what must stay flat, block by block |
//! | `soak_scenes` | the soak's patterns and their scene variants |
//! | `soak_plot` | `sheen soak --plot`: memory, live objects and kept counts against renders |
//! | `stop` | stopping a long job between units on SIGINT or SIGTERM |

#![forbid(unsafe_code)]

pub mod batch;
pub mod bench;
pub mod compare;
pub mod flip;
pub mod golden;
pub mod heatmap;
pub mod html_report;
pub mod shard;
pub mod single;
pub mod soak;
pub mod soak_plot;
mod soak_scenes;
pub mod stop;
pub mod study;
pub mod suite;
pub mod target;
pub mod testing;
pub mod writer;
