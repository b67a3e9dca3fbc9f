//! The robots' controllers: each ticks on its own schedule with what it has received.

use super::clock::{SimClock, SimSet};
use super::lab_network::{AgentOutbox, NeighbourInbox};
use super::neighbour_grid::{NeighbourGrid, SPARSE_ABOVE};
use super::robot::{BaseCommand, CameraInbox, Controller};
use super::tick_latency::TickLatency;
use bevy::prelude::*;
use omni_controllers::{AgentInput, AgentMessage, TickRecord, Vec2};

/// The ideal network: the latest broadcast of every robot, delivered instantly. Receivers
/// extrapolate each message to their own time with the sender's commanded velocity.
#[derive(Resource, Debug)]
pub struct Network {
    /// Latest message per robot.
    pub latest: Vec<AgentMessage>,
    /// Above this many robots each is handed only the broadcasts of its neighbourhood and
    /// of those it listens to ([`SPARSE_ABOVE`]; `usize::MAX` hands everyone everything).
    pub sparse_above: usize,
    /// The largest sensing range of the group (m), which sizes the neighbourhoods.
    pub reach: f64,
    /// Broadcasts of robots outside the twin (lockstep) for this step: heard from the
    /// next, as the twin's own robots' are.
    pub outside: Vec<AgentMessage>,
}

impl Default for Network {
    fn default() -> Self {
        Self {
            latest: Vec::new(),
            sparse_above: SPARSE_ABOVE,
            reach: 0.0,
            outside: Vec::new(),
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
pub struct AgentRecords(pub Vec<(TickRecord, Option<f64>)>);

/// Present when something (the recorder) takes this step's [`AgentRecords`]; without it
/// the controllers keep no records.
#[derive(Resource, Debug, Default)]
pub struct RecordAgents;

/// Above this many robots due in one step, controllers tick on rayon's threads. Each tick
/// reads only its own robot and this step's shared messages, and the results are gathered
/// in query order, so the run does not depend on the thread count (tested).
pub const PARALLEL_TICKS: usize = 4096;

/// The robots whose controllers tick in the twin: on the floor, and not run by a process
/// outside.
type TickedHere = (Without<super::robot::Removed>, Without<super::robot::ExternalBody>);

type DueRobot<'w> = (
    Mut<'w, Controller>,
    Mut<'w, CameraInbox>,
    Mut<'w, BaseCommand>,
    Option<&'w NeighbourInbox>,
);

/// What one tick hands back to be gathered in order (its record stays in the
/// controller's `last`).
struct TickResult {
    exposed_at: Option<f64>,
    message: AgentMessage,
    /// Wall time of `Agent::tick` (ns), when a probe is listening.
    nanos: Option<u64>,
}

#[allow(clippy::too_many_arguments)]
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
        TickedHere,
    >,
    outbox: Option<ResMut<AgentOutbox>>,
    probe: Option<ResMut<TickLatency>>,
    schedule: Option<Res<super::robot::ControlSchedule>>,
    recorder: Option<Res<RecordAgents>>,
    mut scratch: Local<(Vec<AgentMessage>, NeighbourHandout, Vec<TickResult>)>,
) {
    let (sent, handout, results) = &mut *scratch;
    let t = clock.time();
    // The recorder drains this step's records after Control; without one they are not
    // kept at all (they would pile up for the whole run).
    records.0.clear();
    let keep_records = recorder.is_some();
    let timed = probe.is_some();
    if schedule.as_ref().is_some_and(|s| !s.any_due(clock.tick)) {
        return;
    }
    // One period and phase for all (kinematic and dynamic scenes): no controller is asked.
    let all = schedule.as_ref().is_some_and(|s| s.all_due(clock.tick));
    let mut due: Vec<DueRobot> = robots.iter_mut().filter(|r| all || r.0.due(clock.tick)).collect();
    let sparse = network.latest.len() > network.sparse_above;
    if sparse && !due.is_empty() {
        // Cells of the sensing range plus a tick's travel, so the 3x3 block around a
        // robot holds everyone it can sense.
        handout.grid.rebuild(&network.latest, t, network.reach + 0.25);
    }
    let (latest, handout) = (&network.latest, &*handout);
    // Everyone ticking now hears the same messages; this step's broadcasts go out after
    // all have ticked, so the order of ticks does not matter.
    let tick_one = |buffers: &mut (Vec<usize>, Vec<AgentMessage>), r: &mut DueRobot| {
        let (controller, inbox, command, heard) = r;
        let received = inbox.0.take();
        let neighbours: &[AgentMessage] = match heard {
            // At `full` fidelity each robot hears its own share of the lossy network.
            Some(h) => &h.0,
            None if sparse => handout.pick(controller.robot.controller(), latest, buffers),
            None => latest,
        };
        let input = AgentInput {
            time: t,
            camera: received.map(|r| r.pose),
            neighbours,
            obstacles: &knowledge.obstacles,
            target: knowledge.target,
        };
        let started = timed.then(std::time::Instant::now);
        let out = controller.robot.tick(&input);
        let nanos = started.map(|s| s.elapsed().as_nanos() as u64);
        let d = out.drive;
        **command = BaseCommand {
            velocity: [d.velocity.x, d.velocity.y],
            yaw_rate: d.yaw_rate,
            wheel_speeds: d.wheel_speeds,
            servo_commands: d.servo_commands,
        };
        controller.last = Some(out.record);
        TickResult {
            exposed_at: received.map(|r| r.exposed_at),
            message: out.message,
            nanos,
        }
    };
    if due.len() > PARALLEL_TICKS {
        use rayon::prelude::*;
        due.par_iter_mut()
            .with_min_len(16)
            .map_init(Default::default, tick_one)
            .collect_into_vec(results);
    } else {
        let mut buffers = Default::default();
        results.clear();
        results.extend(due.iter_mut().map(|r| tick_one(&mut buffers, r)));
    }
    let mut probe = probe;
    sent.clear();
    for (r, robot) in results.drain(..).zip(&due) {
        if keep_records && let Some(record) = robot.0.last {
            records.0.push((record, r.exposed_at));
        }
        sent.push(r.message);
        if let (Some(p), Some(n)) = (probe.as_mut(), r.nanos) {
            p.record(n);
        }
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

/// The broadcasts of robots outside the twin, after this step's ticks.
fn hear_outside(mut network: ResMut<Network>) {
    if network.outside.is_empty() {
        return;
    }
    let Network { latest, outside, .. } = &mut *network;
    for m in outside.drain(..) {
        if let Some(slot) = latest.get_mut(m.robot) {
            *slot = m;
        }
    }
}

/// This step's grid over the broadcasts, shared by every robot that ticks in it.
#[derive(Default)]
struct NeighbourHandout {
    grid: NeighbourGrid,
}

impl NeighbourHandout {
    /// The broadcasts `agent` needs out of `latest` (one per robot, in robot order), built
    /// in `buffers` (indices, messages).
    fn pick<'a>(
        &self,
        agent: &dyn omni_controllers::Controller,
        latest: &'a [AgentMessage],
        buffers: &'a mut (Vec<usize>, Vec<AgentMessage>),
    ) -> &'a [AgentMessage] {
        let Some(ids) = agent.listens_to() else {
            return latest;
        };
        let (near, picked) = buffers;
        near.clear();
        if agent.sensing_range() > 0.0 {
            self.grid.near(Vec2::from(agent.last_message().position), near);
        }
        near.extend(ids.iter().copied().filter(|&i| i < latest.len()));
        near.sort_unstable();
        near.dedup();
        picked.clear();
        picked.extend(near.iter().map(|&i| latest[i]));
        picked
    }
}

/// Runs every robot's unchanged controller.
pub struct AgentsPlugin;

impl Plugin for AgentsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Network>()
            .init_resource::<WorldKnowledge>()
            .init_resource::<AgentRecords>()
            .add_systems(FixedUpdate, (tick_agents, hear_outside).chain().in_set(SimSet::Control));
    }
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, spawn_robot, steps, thesis_scene};
    use super::super::robot::{ReceivedPose, TrueState};
    use super::*;
    use omni_controllers::{Agent, Pose2};

    /// The scene's robots at their start poses, each ticking every step, with the camera
    /// pose in their inbox and the network holding their first broadcasts.
    fn ring_square(record: bool) -> (App, Vec<Entity>, Vec<Agent>) {
        let scene = thesis_scene("4.6.1-ring-square", &[]);
        let mut app = app_for(&scene);
        app.add_plugins(AgentsPlugin);
        if record {
            app.init_resource::<RecordAgents>();
        }
        let mut twins = Vec::new();
        let robots: Vec<Entity> = scene
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let p = r.pose;
                let e = spawn_robot(&mut app, &scene, i, at(p.x, p.y, p.psi), 1);
                app.world_mut().get_mut::<CameraInbox>(e).unwrap().0 = Some(ReceivedPose {
                    pose: p,
                    exposed_at: 0.0,
                });
                twins.push(Agent::new(scene.agents[i].clone(), p, 0.0).unwrap());
                e
            })
            .collect();
        app.world_mut().resource_mut::<Network>().latest = twins.iter().map(|a| a.last_message()).collect();
        (app, robots, twins)
    }

    #[test]
    fn each_controller_ticks_as_it_would_alone_and_its_broadcast_reaches_the_network() {
        let (mut app, robots, mut twins) = ring_square(false);
        let heard: Vec<AgentMessage> = twins.iter().map(|a| a.last_message()).collect();
        steps(&mut app, 1);
        for (i, (&e, twin)) in robots.iter().zip(&mut twins).enumerate() {
            // The same agent code, the same input: the same command, bit for bit.
            let start = app.world().get::<TrueState>(e).unwrap().0;
            let out = twin.tick(&AgentInput {
                time: 0.0,
                camera: Some(Pose2::new(start.x, start.y, start.psi)),
                neighbours: &heard,
                obstacles: &[],
                target: None,
            });
            let command = app.world().get::<BaseCommand>(e).unwrap();
            assert_eq!(command.velocity, [out.velocity.x, out.velocity.y], "robot {i}");
            assert_eq!(command.wheel_speeds, out.wheel_speeds, "robot {i}");
            assert_ne!(command.velocity, [0.0, 0.0], "robot {i} is out of formation and moves");
            assert_eq!(app.world().resource::<Network>().latest[i], out.message, "robot {i}");
            assert!(
                app.world().get::<CameraInbox>(e).unwrap().0.is_none(),
                "the pose was used"
            );
        }
        assert!(
            app.world().resource::<AgentRecords>().0.is_empty(),
            "no recorder, no records kept"
        );
    }

    #[test]
    fn records_are_kept_with_their_exposure_time_only_for_a_recorder() {
        let (mut app, robots, _) = ring_square(true);
        steps(&mut app, 1);
        let records = &app.world().resource::<AgentRecords>().0;
        assert_eq!(records.len(), robots.len());
        assert!(
            records
                .iter()
                .all(|(r, exposed)| r.time == 0.0 && *exposed == Some(0.0))
        );
    }
}
