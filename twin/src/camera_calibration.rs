//! The camera calibration, from `omni-camera` (one type for the renderer and the tracker).

pub use omni_camera::{BUILT_IN_CAMERAS, CalibrationError, CameraCalibration};
