//! What the lab's camera, tracker and network did in a full-fidelity run, for
//! `summary.json`.

use serde::Serialize;

/// Tracker error statistics, for `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TrackerStats {
    /// Frames exposed by the camera.
    pub frames_exposed: u64,
    /// Frames dropped on the way.
    pub frames_dropped: u64,
    /// Frames tracked.
    pub frames_tracked: u64,
    /// Robots found / robots in tracked frames.
    pub detection_rate: f64,
    /// Position error median and max (m) against the truth at exposure.
    pub position_error_m: [f64; 2],
    /// Heading error median and max (rad).
    pub heading_error_rad: [f64; 2],
    /// Mean time from exposure to the lab PC (s).
    pub mean_latency_s: f64,
}

/// Packet counts and delays, for `summary.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct NetworkStats {
    /// Packets sent (one per receiver).
    pub sent: u64,
    /// Packets lost.
    pub lost: u64,
    /// Packets delivered.
    pub delivered: u64,
    /// Packets delivered after a later-sent packet to the same receiver.
    pub reordered: u64,
    /// Mean delay of delivered packets (s).
    pub mean_delay_s: f64,
}
