//! The robot's own control software: the same code runs on a robot and in the twin.
//!
//! Nothing here knows about rapier, bevy, OpenCV or the host's clock. A [`Controller`] is
//! stepped with its inputs (optional camera pose, neighbour messages, obstacles, its own
//! time) and returns its outputs (a body velocity or wheel commands, the message it
//! broadcasts, a log row); the thesis' [`agent::Agent`] is one. The parts a control law
//! reuses are here too: the observer, the base's allocation and saturation
//! ([`base_drive`]), the servo curve, the NSB tasks, formations and missions. Units are SI (m, s, rad); the world frame is x right, y up, yaw
//! counter-clockwise from x, angles wrapped to (-pi, pi].

pub mod agent;
pub mod agent_config;
pub mod allocation;
pub mod base_drive;
pub mod controller;
pub mod controller_kind;
pub mod formation;
pub mod geometry;
pub mod leader;
pub mod messages;
pub mod mission;
pub mod nsb;
pub mod observer;
pub mod servo_curve;
pub mod thesis_controller;

pub use agent::{Agent, AgentInput, AgentOutput, AgentRecord};
pub use agent_config::AgentConfig;
pub use controller::{Command, ControlledRobot, Controller, LogValue, LogValues, RobotTick, Tick, TickRecord};
pub use geometry::{Pose2, Vec2};
pub use messages::AgentMessage;
