//! The agent on the wire: its `AgentMessage` to a protocol broadcast and back, and what a
//! robot its configuration drives can reach (the ranges an inbox accepts).

use crate::{Broadcast, MissionFields, Reach};
use omni_controllers::messages::MissionBroadcast;
use omni_controllers::mission::MissionState;
use omni_controllers::{AgentConfig, AgentMessage};

/// Mission states in the order of their wire codes (`docs/protocol.md`).
const STATES: [MissionState; 6] = [
    MissionState::Run,
    MissionState::Init,
    MissionState::Move,
    MissionState::InitSearch,
    MissionState::Search,
    MissionState::Enclose,
];

/// The wire code of `state`.
pub fn state_code(state: MissionState) -> u8 {
    STATES.iter().position(|s| *s == state).expect("every state has a code") as u8
}

/// The state of wire code `code`, if it is one.
pub fn state_of(code: u8) -> Option<MissionState> {
    STATES.get(code as usize).copied()
}

/// The broadcast of `m`, with the sender's estimated heading (rad) and commanded yaw rate
/// (rad/s), which the agent's message does not carry.
pub fn broadcast_of(m: &AgentMessage, heading: f64, yaw_rate: f64) -> Broadcast {
    Broadcast {
        stamp: m.stamp,
        position: m.position,
        heading,
        velocity: m.velocity,
        yaw_rate,
        mission: m.mission.map(|b| MissionFields {
            state: state_code(b.state),
            formation: b.formation.min(u16::MAX as usize) as u16,
            velocity: b.velocity,
        }),
    }
}

/// The agent's message of robot `robot`'s broadcast `b`, or `None` when its mission state
/// is not one the protocol defines.
pub fn message_of(robot: usize, b: &Broadcast) -> Option<AgentMessage> {
    let mission = match b.mission {
        Some(m) => Some(MissionBroadcast {
            state: state_of(m.state)?,
            formation: m.formation as usize,
            velocity: m.velocity,
        }),
        None => None,
    };
    Some(AgentMessage {
        robot,
        stamp: b.stamp,
        position: b.position,
        velocity: b.velocity,
        mission,
    })
}

/// What a robot controlled by `a` can reach.
pub fn reach(a: &AgentConfig) -> Reach {
    Reach {
        wheel_radius: a.geometry.wheel_radius,
        centre_to_wheel: a.geometry.centre_to_wheel,
        max_shaft_speed: a.max_shaft_speed,
        speed_limit: a.speed_limit,
        max_servo_command: a.servo.max_command(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leader_s_message_survives_the_wire_and_every_state_has_its_code() {
        for (code, s) in STATES.iter().enumerate() {
            assert_eq!((state_code(*s), state_of(code as u8)), (code as u8, Some(*s)));
        }
        assert_eq!(state_of(6), None);
        let m = AgentMessage {
            robot: 0,
            stamp: 2.5,
            position: [0.1, -0.2],
            velocity: [0.01, 0.02],
            mission: Some(MissionBroadcast {
                state: MissionState::Move,
                formation: 1,
                velocity: [0.05, 0.0],
            }),
        };
        let b = broadcast_of(&m, 0.3, -0.1);
        assert_eq!((b.heading, b.yaw_rate, b.mission.unwrap().state), (0.3, -0.1, 2));
        assert_eq!(message_of(0, &b), Some(m));
        let mut odd = b;
        odd.mission.as_mut().unwrap().state = 9;
        assert_eq!(message_of(0, &odd), None);
    }
}
