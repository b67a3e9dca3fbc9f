//! The application's figures: kinematic against dynamic, and the tracker's error maps.

pub mod error_map;
pub mod fidelity_plot;
