//! The `omnitwin` binary and the bevy app end to end, one binary: the CLI, sweeps, and
//! rendering off-screen and in a window (with the features that build them), exports,
//! determinism across processes. libtest starts tests in the order of their names: the
//! lab's tests (`lab_*`), which wait on robot processes and the wall clock, come early so
//! that the CPU-bound ones run beside them.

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
mod lab_world;
mod lab_world_control;
mod lockstep;
#[cfg(feature = "render")]
mod offscreen_render;
mod process_determinism;
mod sweep;
#[cfg(feature = "window")]
mod window_render;
