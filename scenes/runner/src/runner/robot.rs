//! Components every simulated robot carries, whatever the fidelity.

use bevy::prelude::*;
use omni_controllers::{ControlledRobot, Pose2, TickRecord};
use omni_twin::PlanarState;

/// The robot's index (0-based; logs count from 1).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct RobotIndex(pub usize);

/// A robot taken off the floor by a `robot-removed` fault: its controller stops, its body
/// leaves the physics and the camera's view, and the safety metrics no longer count it;
/// its log rows stay at the pose where it was lifted.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Removed;

/// A robot whose controller runs outside the twin (an `omnitwin-robot` process, or any
/// program speaking the lab protocol): its agent here never ticks, its wheel commands
/// arrive over the network, and the twin plays its body, its camera and its network.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct ExternalBody;

/// Ground truth, for logs and ideal sensing only: the controllers never read it.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct TrueState(pub PlanarState);

/// A camera pose as a robot receives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReceivedPose {
    /// The tracked pose (m, rad).
    pub pose: Pose2,
    /// When the frame it came from was exposed (s of simulated time).
    pub exposed_at: f64,
}

/// The measurement waiting for the robot's next tick.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct CameraInbox(pub Option<ReceivedPose>);

/// The latest command from the robot's controller to its base.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct BaseCommand {
    /// World velocity (m/s).
    pub velocity: [f64; 2],
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Shaft speeds (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Servo commands (table units).
    pub servo_commands: [f64; 3],
}

/// The robot's own controller and when it ticks.
#[derive(Component, Debug)]
pub struct Controller {
    /// The unchanged robot code with the base it drives.
    pub robot: ControlledRobot,
    /// Ticks every this many world steps.
    pub every: u64,
    /// Offset of its first tick (steps).
    pub phase: u64,
    /// Its latest log record.
    pub last: Option<TickRecord>,
}

impl Controller {
    /// Whether the controller ticks at world tick `tick`.
    pub fn due(&self, tick: u64) -> bool {
        ticks_at(self.every, self.phase, tick)
    }
}

/// Whether a controller ticking every `every` steps from step `phase` ticks at `tick`.
pub(crate) fn ticks_at(every: u64, phase: u64, tick: u64) -> bool {
    tick >= phase && (tick - phase).is_multiple_of(every)
}

/// Every distinct (period, phase) of the robots' controllers, so that the steps in which
/// no controller ticks (nine in ten in the thesis scenes) skip visiting every robot.
#[derive(Resource, Clone, Debug, Default)]
pub struct ControlSchedule(Vec<(u64, u64)>);

impl ControlSchedule {
    /// Notes a controller ticking every `every` steps from step `phase`.
    pub fn add(&mut self, every: u64, phase: u64) {
        if !self.0.contains(&(every, phase)) {
            self.0.push((every, phase));
        }
    }

    /// Whether some controller may tick at `tick` (always, when none was noted).
    pub fn any_due(&self, tick: u64) -> bool {
        self.0.is_empty() || self.0.iter().any(|&(every, phase)| ticks_at(every, phase, tick))
    }

    /// Whether every controller ticks at `tick`, so that none needs asking (never, when
    /// none was noted).
    pub fn all_due(&self, tick: u64) -> bool {
        !self.0.is_empty() && self.0.iter().all(|&(every, phase)| ticks_at(every, phase, tick))
    }
}
