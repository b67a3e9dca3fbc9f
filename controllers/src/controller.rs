//! The robot's code contract: whatever control law a robot runs, each tick it takes what
//! [`AgentInput`] carries (its clock, a camera pose, the others' broadcasts, the
//! obstacles, a target) and returns a [`Tick`]: what the body is to do (a body velocity
//! the library allocates to the wheels, or wheel speeds), its broadcast, and its log row.
//! The thesis' [`Agent`](crate::Agent) is one such controller; the twin and
//! `omnitwin-robot` run any of them the same way ([`ControlledRobot`]).

use crate::agent::AgentInput;
use crate::base_drive::{BaseDrive, WheelDrive};
use crate::geometry::{Pose2, Vec2};
use crate::messages::AgentMessage;
use crate::mission::MissionState;

/// A robot's control law.
pub trait Controller: Send + Sync {
    /// One tick at `input.time`.
    fn tick(&mut self, input: &AgentInput) -> Tick;

    /// Its latest broadcast; before its first tick, what the others hear of it (its
    /// start pose).
    fn last_message(&self) -> AgentMessage;

    /// Its tick period (s).
    fn period(&self) -> f64;

    /// The names of its own `agents.csv` columns, in the order of [`Tick::values`]
    /// (letters, digits and `_`).
    fn columns(&self) -> &[&'static str] {
        &[]
    }

    /// The robots whose broadcasts it needs wherever they are (`None`: everyone's).
    fn listens_to(&self) -> Option<&[usize]> {
        None
    }

    /// How far it looks at others (m): robots within it are handed their broadcasts in a
    /// large group.
    fn sensing_range(&self) -> f64 {
        0.0
    }

    /// The mission states it went through, with when (s), for a leader running one.
    fn mission_history(&self) -> Option<&[(MissionState, f64)]> {
        None
    }
}

/// What the body is to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// A world-frame velocity (m/s) and yaw rate (rad/s), allocated to the wheels through
    /// the robot's geometry and servo curve and saturated at its limits ([`BaseDrive`]).
    Body {
        /// Velocity (m/s, world frame).
        velocity: Vec2,
        /// Yaw rate (rad/s).
        yaw_rate: f64,
    },
    /// Wheels a controller allocated itself: shaft speeds (rad/s) and, when it computed
    /// them, the servo commands with the velocity they give.
    Wheels(WheelDrive),
}

/// The most own columns a controller logs.
pub const MAX_COLUMNS: usize = 16;

/// One cell of a controller's own columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LogValue {
    /// A number (written with six decimals).
    Number(f64),
    /// A count or an index.
    Count(u64),
    /// A word (a state's name).
    Text(&'static str),
}

/// A controller's own cells of one tick, in the order of its columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogValues {
    len: usize,
    cells: [LogValue; MAX_COLUMNS],
}

impl Default for LogValues {
    fn default() -> Self {
        Self {
            len: 0,
            cells: [LogValue::Count(0); MAX_COLUMNS],
        }
    }
}

impl LogValues {
    /// The cells of `values` (at most [`MAX_COLUMNS`]; more are dropped).
    pub fn of(values: &[LogValue]) -> Self {
        let mut v = Self::default();
        for &x in values.iter().take(MAX_COLUMNS) {
            v.cells[v.len] = x;
            v.len += 1;
        }
        v
    }

    /// The cells, in column order.
    pub fn cells(&self) -> &[LogValue] {
        &self.cells[..self.len]
    }
}

/// One tick of a controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// What the body is to do.
    pub command: Command,
    /// Its broadcast.
    pub message: AgentMessage,
    /// Where it believes it is (its observer's estimate).
    pub estimate: Pose2,
    /// Whether an avoidance acted this tick (figures draw the path solid then).
    pub avoiding: bool,
    /// A short status for views (a mission state), if it has one.
    pub status: Option<&'static str>,
    /// Its own log cells.
    pub values: LogValues,
}

/// One row of `agents.csv`: the columns every controller has and its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Tick time (s).
    pub time: f64,
    /// Robot (from 0).
    pub robot: usize,
    /// The camera pose it was given, if one arrived.
    pub camera: Option<Pose2>,
    /// Its estimate.
    pub estimate: Pose2,
    /// Commanded world velocity after saturation (m/s).
    pub velocity: [f64; 2],
    /// Commanded yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Shaft speeds (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Servo commands (table units).
    pub servo_commands: [f64; 3],
    /// Whether an avoidance acted.
    pub avoiding: bool,
    /// Its status, if any.
    pub status: Option<&'static str>,
    /// Its own cells.
    pub values: LogValues,
}

/// What one tick of a [`ControlledRobot`] gives the body and the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotTick {
    /// The wheels' command.
    pub drive: WheelDrive,
    /// The broadcast.
    pub message: AgentMessage,
    /// The log row.
    pub record: TickRecord,
}

/// A robot's controller with the base it drives: the one way the twin and a robot's own
/// program tick any control law.
pub struct ControlledRobot {
    controller: Box<dyn Controller>,
    base: BaseDrive,
    robot: usize,
}

impl std::fmt::Debug for ControlledRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlledRobot").field("robot", &self.robot).finish()
    }
}

impl ControlledRobot {
    /// Robot `robot` (from 0) run by `controller` on `base`.
    pub fn new(robot: usize, controller: Box<dyn Controller>, base: BaseDrive) -> Self {
        Self {
            controller,
            base,
            robot,
        }
    }

    /// The controller.
    pub fn controller(&self) -> &dyn Controller {
        &*self.controller
    }

    /// One tick: the controller's command allocated to the wheels.
    pub fn tick(&mut self, input: &AgentInput) -> RobotTick {
        let tick = self.controller.tick(input);
        let drive = match tick.command {
            Command::Body { velocity, yaw_rate } => self.base.drive(tick.estimate.psi, velocity, yaw_rate),
            Command::Wheels(d) => d,
        };
        RobotTick {
            drive,
            message: tick.message,
            record: TickRecord {
                time: input.time,
                robot: self.robot,
                camera: input.camera,
                estimate: tick.estimate,
                velocity: [drive.velocity.x, drive.velocity.y],
                yaw_rate: drive.yaw_rate,
                wheel_speeds: drive.wheel_speeds,
                servo_commands: drive.servo_commands,
                avoiding: tick.avoiding,
                status: tick.status,
                values: tick.values,
            },
        }
    }
}
