//! omnitwin's scenes and runner: scene files, the bevy app that runs them, logs, plots, CLI.
//!
//! This is the only crate that wires the robot code (`omni-controllers`) to the world
//! (`omni-twin`), and the only one that uses bevy.

pub mod camera;
pub mod cli;
pub mod files;
pub mod lab_log;
pub mod output;
#[cfg(feature = "render")]
pub mod render;
pub mod runner;
pub mod scene;
pub mod soak;
pub mod stress;
pub mod sweep;

pub use runner::{RunOptions, RunReport, run_scene};
pub use scene::Scene;
