//! The `omnitwin` binary and the bevy app end to end, one binary: the CLI, sweeps, and
//! rendering off-screen and in a window (with the features that build them), exports,
//! determinism across processes.

mod binary;
mod cli;
#[cfg(any(feature = "render", feature = "window"))]
mod common;
mod export;
mod first_scene;
mod lab_attacks;
mod lab_bad_input;
mod lab_pc;
mod lab_processes;
mod lockstep;
#[cfg(feature = "render")]
mod offscreen_render;
mod process_determinism;
mod sweep;
#[cfg(feature = "window")]
mod window_render;
mod world;
mod world_control;
