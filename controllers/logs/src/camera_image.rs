//! One camera frame as the lab PC received it, kept for the viewers (`run.mcap`).

/// One frame as the lab PC received it.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraImage {
    /// Frame number from 0 (dropped frames counted).
    pub index: u64,
    /// Centre of the exposure (s, simulated time).
    pub exposed_at: f64,
    /// Arrival at the lab PC (s).
    pub delivered_at: f64,
    /// The degraded frame as JPEG.
    pub jpeg: Vec<u8>,
}
