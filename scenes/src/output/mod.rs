//! What a run leaves behind besides its logs: the summary and the figures.

pub mod error_map;
pub mod fidelity_plot;
pub mod summary;
pub mod trajectory_plot;

pub use summary::Summary;
