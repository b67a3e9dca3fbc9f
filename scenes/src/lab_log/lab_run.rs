//! One lab run as the comparison needs it, whatever format it came in.

use omni_controllers::Pose2;
use std::path::PathBuf;

/// One sample of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabSample {
    /// Time since the run's first sample (s).
    pub t: f64,
    /// Wheel shaft speeds commanded (rad/s), held until the next sample.
    pub shaft_commands: [f64; 3],
    /// Servo commands (table units) where the robot has servos.
    pub servo_commands: Option<[f64; 3]>,
    /// Commanded body velocity, robot frame: vx, vy (m/s), yaw rate (rad/s).
    pub body_command: [f64; 3],
    /// The camera's pose (m, m, rad; x right, y up, yaw CCW), only where it is new.
    pub camera: Option<Pose2>,
    /// Wheel shaft angles from the encoders (rad), where logged.
    pub wheel_angles: Option<[f64; 3]>,
    /// Measured wheel shaft speeds (rad/s), where logged.
    pub shaft_speeds: Option<[f64; 3]>,
    /// Motor currents (A), where logged.
    pub motor_currents: Option<[f64; 3]>,
}

/// A run read from a lab log.
#[derive(Clone, Debug)]
pub struct LabRun {
    /// Where it came from.
    pub file: PathBuf,
    /// Samples in time order.
    pub samples: Vec<LabSample>,
}

impl LabRun {
    /// The first camera pose and its sample index.
    pub fn first_pose(&self) -> Option<(usize, Pose2)> {
        self.samples
            .iter()
            .enumerate()
            .find_map(|(i, s)| s.camera.map(|c| (i, c)))
    }

    /// Direction of the commanded body velocity in the robot frame (deg, 0..360), from the
    /// first sample that moves.
    pub fn direction_deg(&self) -> f64 {
        self.samples
            .iter()
            .find(|s| s.body_command[0].hypot(s.body_command[1]) > 1e-6)
            .map_or(0.0, |s| {
                s.body_command[1]
                    .atan2(s.body_command[0])
                    .to_degrees()
                    .rem_euclid(360.0)
            })
    }

    /// The commanded speed (m/s) of the first sample that moves.
    pub fn speed(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.body_command[0].hypot(s.body_command[1]))
            .find(|&v| v > 1e-6)
            .unwrap_or(0.0)
    }

    /// The run's length (s).
    pub fn duration(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t)
    }
}
