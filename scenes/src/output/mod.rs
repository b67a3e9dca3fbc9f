//! What a run leaves behind besides its logs: the summary and the trajectory figure.

pub mod fidelity_plot;
pub mod summary;
pub mod trajectory_plot;

pub use summary::Summary;
