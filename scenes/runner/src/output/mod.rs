//! What a run leaves behind besides its logs: the summary and the figure.

#[cfg(feature = "render")]
pub mod mp4;
pub mod summary;
pub mod trajectory_plot;
#[cfg(feature = "render")]
pub mod video;

pub use summary::Summary;
