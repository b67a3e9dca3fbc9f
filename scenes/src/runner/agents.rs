//! The robots' controllers: each ticks on its own schedule with what it has received.

use super::clock::{SimClock, SimSet};
use super::lab_network::{AgentOutbox, NeighbourInbox};
use super::robot::{BaseCommand, CameraInbox, Controller};
use bevy::prelude::*;
use omni_controllers::{AgentInput, AgentMessage, AgentRecord, Vec2};

/// The ideal network: the latest broadcast of every robot, delivered instantly. Receivers
/// extrapolate each message to their own time with the sender's commanded velocity.
#[derive(Resource, Debug, Default)]
pub struct Network {
    /// Latest message per robot.
    pub latest: Vec<AgentMessage>,
}

/// What the robots know of the world: obstacle centres and a target (ideal here).
#[derive(Resource, Debug, Default)]
pub struct WorldKnowledge {
    /// Obstacle centres (m).
    pub obstacles: Vec<Vec2>,
    /// Tracked target (m), if the robots see one.
    pub target: Option<Vec2>,
}

/// Agent records of the current step with the exposure time (s) of the camera pose each
/// tick used, for the recorder.
#[derive(Resource, Debug, Default)]
pub struct AgentRecords(pub Vec<(AgentRecord, Option<f64>)>);

fn tick_agents(
    clock: Res<SimClock>,
    knowledge: Res<WorldKnowledge>,
    mut network: ResMut<Network>,
    mut records: ResMut<AgentRecords>,
    mut robots: Query<
        (
            &mut Controller,
            &mut CameraInbox,
            &mut BaseCommand,
            Option<&NeighbourInbox>,
        ),
        Without<super::robot::Removed>,
    >,
    outbox: Option<ResMut<AgentOutbox>>,
    mut sent: Local<Vec<AgentMessage>>,
) {
    let t = clock.time();
    // Everyone ticking now hears the same messages; this step's broadcasts go out after
    // all have ticked, so the order of ticks does not matter.
    sent.clear();
    for (mut controller, mut inbox, mut command, heard) in &mut robots {
        if !controller.due(clock.tick) {
            continue;
        }
        let received = inbox.0.take();
        let input = AgentInput {
            time: t,
            camera: received.map(|r| r.pose),
            // At `full` fidelity each robot hears its own share of the lossy network.
            neighbours: heard.map_or(&network.latest, |h| &h.0),
            obstacles: &knowledge.obstacles,
            target: knowledge.target,
        };
        let out = controller.agent.tick(&input);
        *command = BaseCommand {
            velocity: [out.velocity.x, out.velocity.y],
            yaw_rate: out.yaw_rate,
            wheel_speeds: out.wheel_speeds,
            servo_commands: out.servo_commands,
        };
        controller.last = Some(out.record);
        records.0.push((out.record, received.map(|r| r.exposed_at)));
        sent.push(out.message);
    }
    if let Some(mut outbox) = outbox {
        outbox.0.append(&mut sent);
        return;
    }
    for m in sent.drain(..) {
        if let Some(slot) = network.latest.get_mut(m.robot) {
            *slot = m;
        }
    }
}

/// Runs every robot's unchanged controller.
pub struct AgentsPlugin;

impl Plugin for AgentsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Network>()
            .init_resource::<WorldKnowledge>()
            .init_resource::<AgentRecords>()
            .add_systems(FixedUpdate, tick_agents.in_set(SimSet::Control));
    }
}
