//! SPIR-V compiled from `shaders/` by `build.rs`, embedded in the binary.
#![allow(dead_code)]
include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
