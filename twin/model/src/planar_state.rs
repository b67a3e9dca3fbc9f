//! The true planar state of a rigid body in the world frame.

use serde::{Deserialize, Serialize};

/// Pose and velocity of a robot in the world frame (x right, y up, yaw CCW).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanarState {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Yaw (rad, wrapped to (-pi, pi]).
    pub psi: f64,
    /// World velocity x (m/s).
    pub vx: f64,
    /// World velocity y (m/s).
    pub vy: f64,
    /// Yaw rate (rad/s).
    pub r: f64,
}
