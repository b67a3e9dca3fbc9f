//! The lab PC's tracker: the thesis' OpenCV pipeline (2.3) from an overhead colour frame to
//! robot poses and object positions. It knows nothing of the twin: it takes an image buffer
//! and a calibration, so it runs on real camera frames as well as rendered ones. Also a
//! frame as JPEG for the viewers.

pub mod calibration;
pub mod colour_lut;
pub mod colour_range;
pub mod detections;
pub mod fast_tracker;
pub mod jpeg;
pub mod tracker;
pub mod tracker_config;

pub use calibration::{Calibration, PlaneMapping};
pub use detections::{Detections, ObjectDetection, RobotDetection};
pub use fast_tracker::FastTracker;
pub use omni_camera::{PatternLayout, marker_pattern};
pub use tracker::{PixelFormat, TrackError, Tracker, set_opencv_threads};
pub use tracker_config::TrackerConfig;
