//! The robot's own control software: the same code runs on a robot and in the twin.
//!
//! Nothing here knows about rapier, bevy, OpenCV or the host's clock. An [`agent::Agent`]
//! is stepped with its inputs (optional camera pose, neighbour messages, obstacles, its own
//! time) and returns its outputs (wheel and servo commands, the message it broadcasts, a
//! log record). Units are SI (m, s, rad); the world frame is x right, y up, yaw
//! counter-clockwise from x, angles wrapped to (-pi, pi].

pub mod agent;
pub mod agent_config;
pub mod allocation;
pub mod formation;
pub mod geometry;
pub mod leader;
pub mod messages;
pub mod mission;
pub mod nsb;
pub mod observer;
pub mod servo_curve;

pub use agent::{Agent, AgentInput, AgentOutput, AgentRecord};
pub use agent_config::AgentConfig;
pub use geometry::{Pose2, Vec2};
pub use messages::AgentMessage;
