//! One sample of a robot's path, as the recorder keeps it for the trajectory plot.

/// One sample of a robot's path for the plot.
#[derive(Clone, Copy, Debug)]
pub struct TrackPoint {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// An avoidance task shaped the robot's last command.
    pub avoiding: bool,
}
