//! The bevy runner: a validated scene as a bevy app, one plugin per subsystem (clock,
//! agents, plants, camera, tracker, network, faults, metrics, recorder), the files a run
//! writes, its summary and figure, and off-screen or window rendering.
//!
//! It is the only crate that wires the robot code (`omni-controllers`) to the world
//! (`omni-twin`), and the only one that uses bevy.

pub mod external;
pub mod frame_writer;
pub mod output;
#[cfg(feature = "render")]
pub mod render;
pub mod run;
pub mod runner;

pub use run::run_scene;
pub use runner::{RunOptions, RunReport};
