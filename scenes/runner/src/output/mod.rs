//! What a run leaves behind besides its logs: the summary and the figure.

pub mod summary;
pub mod trajectory_plot;
#[cfg(feature = "render")]
pub mod video;

pub use summary::Summary;
