//! The robots' controllers: each ticks on its own schedule with what it has received.

use super::clock::{SimClock, SimSet};
use super::lab_network::{AgentOutbox, NeighbourInbox};
use super::neighbour_grid::{NeighbourGrid, SPARSE_ABOVE};
use super::robot::{BaseCommand, CameraInbox, Controller};
use bevy::prelude::*;
use omni_controllers::{AgentInput, AgentMessage, AgentRecord, Vec2};

/// The ideal network: the latest broadcast of every robot, delivered instantly. Receivers
/// extrapolate each message to their own time with the sender's commanded velocity.
#[derive(Resource, Debug)]
pub struct Network {
    /// Latest message per robot.
    pub latest: Vec<AgentMessage>,
    /// Above this many robots each is handed only the broadcasts of its neighbourhood and
    /// of those it listens to ([`SPARSE_ABOVE`]; `usize::MAX` hands everyone everything).
    pub sparse_above: usize,
}

impl Default for Network {
    fn default() -> Self {
        Self {
            latest: Vec::new(),
            sparse_above: SPARSE_ABOVE,
        }
    }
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
    mut scratch: Local<(Vec<AgentMessage>, SparseScratch)>,
) {
    let (sent, sparse) = &mut *scratch;
    let t = clock.time();
    // Everyone ticking now hears the same messages; this step's broadcasts go out after
    // all have ticked, so the order of ticks does not matter.
    sent.clear();
    for (mut controller, mut inbox, mut command, heard) in &mut robots {
        if !controller.due(clock.tick) {
            continue;
        }
        let received = inbox.0.take();
        let neighbours: &[AgentMessage] = match heard {
            // At `full` fidelity each robot hears its own share of the lossy network.
            Some(h) => &h.0,
            None if network.latest.len() > network.sparse_above => {
                sparse.pick(&controller.agent, &network.latest, clock.tick, t)
            }
            None => &network.latest,
        };
        let input = AgentInput {
            time: t,
            camera: received.map(|r| r.pose),
            neighbours,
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
        outbox.0.append(sent);
        return;
    }
    for m in sent.drain(..) {
        if let Some(slot) = network.latest.get_mut(m.robot) {
            *slot = m;
        }
    }
}

/// The grid of the current step and the broadcasts picked for one robot.
#[derive(Default)]
struct SparseScratch {
    grid: NeighbourGrid,
    /// The tick the grid was built at.
    built: Option<u64>,
    /// Grid cell (m): the largest sensing range met, plus a tick's travel.
    cell: f64,
    near: Vec<usize>,
    picked: Vec<AgentMessage>,
}

impl SparseScratch {
    /// The broadcasts `agent` needs out of `latest` (one per robot, in robot order).
    fn pick<'a>(
        &'a mut self,
        agent: &omni_controllers::Agent,
        latest: &'a [AgentMessage],
        tick: u64,
        t: f64,
    ) -> &'a [AgentMessage] {
        let Some(ids) = agent.listens_to() else {
            return latest;
        };
        // Cells at least the sensing range (plus a tick's travel) of every robot so far.
        let need = agent.sensing_range() + 0.25;
        if self.built != Some(tick) || need > self.cell {
            self.cell = self.cell.max(need);
            self.grid.rebuild(latest, t, self.cell);
            self.built = Some(tick);
        }
        self.near.clear();
        if agent.sensing_range() > 0.0 {
            self.grid
                .near(Vec2::from(agent.last_message().position), &mut self.near);
        }
        self.near.extend(ids.iter().copied().filter(|&i| i < latest.len()));
        self.near.sort_unstable();
        self.near.dedup();
        self.picked.clear();
        self.picked.extend(self.near.iter().map(|&i| latest[i]));
        &self.picked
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
