//! What the world does with each arrival from outside: a robot's wheel command or
//! broadcast, a real lab PC's pose, the lab's run control; and which robots fell silent.

use super::world_socket::Arrival;
use super::{Bridge, MAX_SAMPLES};
use crate::runner::clock::SimClock;
use crate::runner::dynamic_plant::DynamicWorld;
use crate::runner::external_stats::Ending;
use crate::runner::lab_network::{AgentOutbox, LabNetwork, Packet};
use crate::runner::robot::{BaseCommand, Removed};
use bevy::prelude::*;
use omni_controllers::Pose2;
use omni_protocol::agent_wire::{message_of, state_of};
use omni_protocol::{CameraPose, RunCommand, WheelState};
use std::time::Instant;

impl Bridge<'_> {
    /// Acts on what came from outside at run time `now` (s).
    pub(super) fn take(&mut self, world: &mut World, arrival: Arrival, now: f64) {
        let robot = match arrival {
            Arrival::Command { robot, .. } | Arrival::Broadcast { robot, .. } | Arrival::Refused { robot } => robot,
            Arrival::Pose { pose } => return self.take_lab_pc_pose(world, pose),
            Arrival::Run { control } => return self.take_run_control(control.command),
            // The socket takes these itself (`WorldSocket::receive_one`).
            Arrival::Listening { .. } => return,
        };
        let Some(Some(o)) = self.outside.get_mut(robot) else {
            self.ignored += 1;
            return;
        };
        if o.stats.removed_s.is_some() {
            self.ignored += 1;
            return;
        }
        match arrival {
            Arrival::Refused { .. } => {
                o.stats.refused += 1;
                if let Some(l) = self.lockstep.as_mut() {
                    l.answered(robot);
                }
            }
            Arrival::Command { command, .. }
                if self.lockstep.as_ref().is_some_and(|l| !l.asks(robot, command.stamp)) =>
            {
                o.stats.unasked += 1;
            }
            Arrival::Command { command, from, .. } => {
                if let Some(l) = self.lockstep.as_mut() {
                    l.answered(robot);
                }
                if o.newest_stamp.is_some_and(|t| command.stamp < t) {
                    o.stats.out_of_order += 1;
                    return;
                }
                o.newest_stamp = Some(command.stamp);
                o.stats.commands += 1;
                o.stats.first_command_s.get_or_insert(now);
                o.last_heard = Some(Instant::now());
                if o.transit.len() < MAX_SAMPLES {
                    o.transit.push(now - command.stamp);
                }
                if let Some(mut c) = world.get_mut::<BaseCommand>(self.entities[robot]) {
                    *c = BaseCommand {
                        velocity: [0.0; 2],
                        yaw_rate: 0.0,
                        wheel_speeds: command.wheel_speeds,
                        servo_commands: command.servo_commands,
                    };
                }
                let wheels = world.resource::<DynamicWorld>().world.wheels(robot);
                let state = WheelState {
                    stamp: now,
                    shaft_speeds: wheels.map(|w| w.actuator.shaft_speed),
                    angles: o.angles,
                };
                self.socket.send_wheel_state(from, state);
            }
            Arrival::Broadcast { broadcast, .. } => {
                let Some(message) = message_of(robot, &broadcast) else {
                    self.ignored += 1;
                    return;
                };
                o.stats.broadcasts += 1;
                self.heading[robot] = (broadcast.heading, broadcast.yaw_rate);
                if let Some(state) = broadcast.mission.and_then(|m| state_of(m.state))
                    && self.leader_states.last().is_none_or(|l| l.0 != state)
                {
                    self.leader_states.push((state, message.stamp));
                }
                match self.lockstep.as_mut() {
                    // Into the network in robot order once the tick's answers are in.
                    Some(l) => l.heard.push(message),
                    None => world.resource_mut::<AgentOutbox>().0.push(message),
                }
            }
            Arrival::Pose { .. } | Arrival::Run { .. } | Arrival::Listening { .. } => {}
        }
    }

    /// A real lab PC's pose goes into the network model as the twin's own lab PC's would.
    fn take_lab_pc_pose(&mut self, world: &mut World, pose: CameraPose) {
        if self.lab.lab_pc.is_none() {
            // The twin's own camera runs: a stray lab PC is not listened to.
            self.ignored += 1;
            return;
        }
        self.lab.lab_pc_poses += 1;
        let clock = *world.resource::<SimClock>();
        world.resource_mut::<LabNetwork>().send(
            &clock,
            Packet::Pose {
                to: pose.robot as usize,
                pose: Pose2::new(pose.x, pose.y, pose.psi),
                exposed_at: pose.exposed_at,
            },
        );
    }

    /// The lab's stop or reset ends the run after this step; a start while running is
    /// one the world already heard.
    fn take_run_control(&mut self, command: RunCommand) {
        self.lab.run_control += 1;
        self.ended_by = match command {
            RunCommand::Stop => Ending::Stop,
            RunCommand::Reset => Ending::Reset,
            // Steps are the world's own; a start while running one it already heard;
            // listening is a robot's word.
            RunCommand::Start | RunCommand::Step | RunCommand::Listening => return,
        };
    }

    /// Takes off the floor each robot outside that commanded its body and then fell
    /// silent for the body timeout (its process killed, its computer gone).
    pub(super) fn lift_the_silent(&mut self, world: &mut World, t: f64) {
        for (robot, o) in self.outside.iter_mut().enumerate() {
            let Some(o) = o else { continue };
            let silent = o.last_heard.is_some_and(|h| h.elapsed() > self.body_timeout);
            if !silent || o.stats.removed_s.is_some() {
                continue;
            }
            o.stats.removed_s = Some(t);
            eprintln!(
                "robot {}: no wheel command for {:.1} s at t = {t:.2} s: taken off the floor (robot-removed)",
                robot + 1,
                self.body_timeout.as_secs_f64()
            );
            world.entity_mut(self.entities[robot]).insert(Removed);
            world.resource_mut::<DynamicWorld>().world.lift_robot(robot);
        }
    }
}
