//! `omnitwin stress`: a scene family at growing size in each fidelity, measured in its own
//! process per point (wall time, peak memory, tick latency, physics step, frames tracked).

pub mod stress_command;
pub mod stress_point;
pub mod stress_row;

pub use stress_point::StressPoint;
pub use stress_row::StressRow;
