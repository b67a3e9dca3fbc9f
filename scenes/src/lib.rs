//! The `omnitwin` application: the command line, sweeps, stress and soak runs, the
//! lab-log tools (compare, calibrate) and their plots, over the scene format
//! (`omni-scene`) and the bevy runner (`omni-runner`).

pub mod camera;
pub mod cli;
pub mod fidelity_arg;
pub mod lab;
pub mod lab_log;
pub mod output;
pub mod process_memory;
pub mod scene_args;
pub mod soak;
pub mod stdout_line;
pub mod stress;
pub mod sweep;

pub use omni_runner::{RunOptions, RunReport, run_scene};
pub use omni_scene::Scene;
