//! The application's figures (kinematic against dynamic, the tracker's error maps) and
//! the end-of-run report.

pub mod error_map;
pub mod fidelity_plot;
pub mod run_summary;
