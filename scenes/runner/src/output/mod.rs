//! What a run leaves behind besides its logs: the summary and the figure.

pub mod external_stats;
pub mod lab_stats;
#[cfg(feature = "render")]
pub mod mp4;
pub mod summary;
pub mod track_point;
pub mod trajectory_plot;
#[cfg(feature = "render")]
pub mod video;
#[cfg(feature = "render")]
pub mod video_sink;

pub use summary::Summary;

/// What a rendered run wrote as it went: its files, and each video with its encoding time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WrittenVideos {
    /// `last_frame.png`, `video.gif` and (with FFmpeg) `video.mp4`.
    pub files: Vec<std::path::PathBuf>,
    /// Each video and the wall time its encoding took (s).
    pub encoded: Vec<(std::path::PathBuf, f64)>,
}
