//! The thesis' [`Agent`] as a [`Controller`]: it allocates its own wheels (its observer
//! predicts with what they really do) and logs the thesis' own columns.

use crate::agent::{Agent, AgentInput};
use crate::base_drive::WheelDrive;
use crate::controller::{Command, Controller, LogValue, LogValues, Tick};
use crate::messages::AgentMessage;
use crate::mission::MissionState;

/// The thesis controller's own `agents.csv` columns, between the common ones: neighbours
/// heard, the mission state and formation followed, `v(t)`, the lowest task's velocity,
/// the active obstacle and collision partner (from 1; 0 for none) and the group obstacle
/// task.
pub const THESIS_COLUMNS: [&str; 10] = [
    "neighbours",
    "mission_state",
    "formation",
    "mission_vx",
    "mission_vy",
    "lowest_vx",
    "lowest_vy",
    "obstacle_active",
    "collision_with",
    "group_obstacle_active",
];

impl Controller for Agent {
    fn tick(&mut self, input: &AgentInput) -> Tick {
        let out = Agent::tick(self, input);
        let r = &out.record;
        let index = |i: Option<usize>| LogValue::Count(i.map_or(0, |i| i as u64 + 1));
        Tick {
            command: Command::Wheels(WheelDrive {
                wheel_speeds: out.wheel_speeds,
                servo_commands: out.servo_commands,
                velocity: out.velocity,
                yaw_rate: out.yaw_rate,
            }),
            message: out.message,
            estimate: r.estimate,
            avoiding: r.obstacle_active.is_some() || r.collision_with.is_some() || r.group_obstacle_active,
            status: Some(r.mission_state.name()),
            values: LogValues::of(&[
                LogValue::Count(r.neighbours_heard as u64),
                LogValue::Text(r.mission_state.name()),
                LogValue::Count(r.formation as u64 + 1),
                LogValue::Number(r.mission_velocity[0]),
                LogValue::Number(r.mission_velocity[1]),
                LogValue::Number(r.lowest_velocity[0]),
                LogValue::Number(r.lowest_velocity[1]),
                index(r.obstacle_active),
                index(r.collision_with),
                LogValue::Count(r.group_obstacle_active as u64),
            ]),
        }
    }

    fn last_message(&self) -> AgentMessage {
        Agent::last_message(self)
    }

    fn period(&self) -> f64 {
        self.config().period
    }

    fn columns(&self) -> &[&'static str] {
        &THESIS_COLUMNS
    }

    fn listens_to(&self) -> Option<&[usize]> {
        Agent::listens_to(self)
    }

    fn sensing_range(&self) -> f64 {
        Agent::sensing_range(self)
    }

    fn mission_history(&self) -> Option<&[(MissionState, f64)]> {
        self.mission().map(|m| m.machine().history())
    }
}
