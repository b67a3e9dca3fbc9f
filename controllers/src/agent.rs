//! One robot's tick: observer -> behaviour -> heading control -> allocation -> servo commands.
//!
//! No global state, no wall clock: everything arrives in [`AgentInput`] and leaves in
//! [`AgentOutput`]. The same `Agent` runs on a robot and in the twin.

use crate::agent_config::{AgentConfig, AgentConfigError, AvoidanceMode};
use crate::base_drive::{BaseDrive, WheelDrive};
use crate::formation::{LocalLink, formation_feedback};
use crate::geometry::{Pose2, Vec2, saturate, wrap_angle};
use crate::leader::group_extent;
use crate::messages::{AgentMessage, MissionBroadcast};
use crate::mission::{GroupView, MissionCommand, MissionRunner, MissionState};
use crate::nsb::{
    AvoidanceTask, FormationTask, KeepOut, MoveToTargetTask, PrioritisedTask, keep_out, keep_right, kept, resolve,
};
use crate::observer::PoseObserver;
use serde::{Deserialize, Serialize};

/// Most obstacles that take part in one tick's chain (the closest ones in sensing range).
pub const MAX_OBSTACLE_TASKS: usize = 8;

/// Most robots a robot keeps its distance to at once (the closest in sensing range).
pub const MAX_ROBOTS_KEPT_OUT: usize = 8;

/// Robots' ids among the circles kept out of are this plus the robot's index (obstacles'
/// are their index), so that a slide's side is kept per circle.
const ROBOT_CIRCLE: usize = 1 << 32;

/// What a robot receives for one tick.
#[derive(Clone, Copy, Debug)]
pub struct AgentInput<'a> {
    /// The robot's own clock (s).
    pub time: f64,
    /// A camera pose received since the last tick, if any.
    pub camera: Option<Pose2>,
    /// The latest message heard from each other robot (any order; own messages ignored).
    pub neighbours: &'a [AgentMessage],
    /// Obstacle centres the robot knows of (m).
    pub obstacles: &'a [Vec2],
    /// A tracked target (m), overriding the configured one.
    pub target: Option<Vec2>,
}

/// One tick's log record: what the robot received and computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentRecord {
    /// Tick time (s).
    pub time: f64,
    /// Robot (0-based).
    pub robot: usize,
    /// The camera pose used, if one arrived.
    pub camera: Option<Pose2>,
    /// Observer estimate after correction.
    pub estimate: Pose2,
    /// Number of neighbour messages used.
    pub neighbours_heard: usize,
    /// Mission state followed.
    pub mission_state: MissionState,
    /// Formation shape in use.
    pub formation: usize,
    /// `v(t)` (m/s).
    pub mission_velocity: [f64; 2],
    /// Lowest task's velocity: formation `u_i` (+ `v` if in chain) or go-to (m/s).
    pub lowest_velocity: [f64; 2],
    /// Index of the highest-priority active obstacle task's obstacle.
    pub obstacle_active: Option<usize>,
    /// The robot the active collision task avoids.
    pub collision_with: Option<usize>,
    /// The leader's group obstacle task was active (leader only).
    pub group_obstacle_active: bool,
    /// Commanded world velocity after saturation (m/s).
    pub velocity: [f64; 2],
    /// Commanded yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Shaft speeds (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Servo commands (table units).
    pub servo_commands: [f64; 3],
}

/// What a robot does after one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentOutput {
    /// Shaft speeds to realise (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Commands for the servos (table units).
    pub servo_commands: [f64; 3],
    /// The world velocity these wheel speeds give without slip (m/s).
    pub velocity: Vec2,
    /// The yaw rate they give (rad/s).
    pub yaw_rate: f64,
    /// The broadcast for the other robots.
    pub message: AgentMessage,
    /// The log record.
    pub record: AgentRecord,
}

/// One robot's controller.
#[derive(Clone, Debug)]
pub struct Agent {
    config: AgentConfig,
    base: BaseDrive,
    observer: PoseObserver,
    /// This robot's links in each formation shape.
    local_links: Vec<Vec<LocalLink>>,
    mission: Option<MissionRunner>,
    followed: MissionBroadcast,
    last_message: AgentMessage,
    /// Number of robots in the group.
    robots: usize,
    /// Scratch (leader only): every robot's position at this tick.
    known: Vec<Option<Vec2>>,
    /// Formation neighbours in every shape and the leader; `None` for a formation's
    /// leader (see [`Agent::listens_to`]).
    listens_to: Option<Vec<usize>>,
    /// Scratch: every robot's position when all are known (leader's formation check).
    everyone: Vec<Vec2>,
    /// Scratch: obstacle tasks with their obstacle index and distance.
    obstacle_tasks: Vec<(usize, f64, AvoidanceTask)>,
    /// Scratch (repel mode): the circles kept out of this tick.
    circles: Vec<KeepOut>,
    /// The side a robot slides along a circle it heads straight at, kept between ticks.
    slide_side: Option<(usize, f64)>,
}

/// What the avoidance made of the velocity asked for.
struct Avoided {
    velocity: Vec2,
    obstacle_active: Option<usize>,
    collision_with: Option<usize>,
}

impl Agent {
    /// Starts an agent at pose `initial` (its belief before the first camera pose) at time `t0`.
    pub fn new(config: AgentConfig, initial: Pose2, t0: f64) -> Result<Self, AgentConfigError> {
        config.validate()?;
        let base = BaseDrive::of(&config).map_err(AgentConfigError::Allocation)?;
        let observer = PoseObserver::new(initial, config.observer, config.period);
        let (local_links, robots, leader_offsets) = match &config.formation {
            Some(f) => (
                f.shapes
                    .iter()
                    .map(|s| LocalLink::of(&f.graph, s, config.robot))
                    .collect(),
                f.graph.robots(),
                f.shapes.iter().map(|s| s.positions()[config.leader]).collect(),
            ),
            // Without a formation the group size is unknown: every robot heard counts.
            None => (Vec::new(), usize::MAX, Vec::new()),
        };
        let initial_state = config.mission.initial_state();
        let mission = (config.robot == config.leader).then(|| MissionRunner::new(config.mission, t0, leader_offsets));
        let followed = MissionBroadcast {
            state: initial_state,
            formation: config.mission.formation_for(initial_state),
            velocity: [0.0; 2],
        };
        let last_message = AgentMessage {
            robot: config.robot,
            stamp: t0,
            position: [initial.x, initial.y],
            velocity: [0.0; 2],
            mission: mission.as_ref().map(|_| followed),
        };
        let leads_formation = config.robot == config.leader && config.formation.is_some();
        let listens_to = (!leads_formation).then(|| {
            let mut ids: Vec<usize> = local_links.iter().flatten().map(|l: &LocalLink| l.neighbour).collect();
            ids.push(config.leader);
            ids.sort_unstable();
            ids.dedup();
            ids
        });
        Ok(Self {
            base,
            observer,
            local_links,
            listens_to,
            mission,
            followed,
            last_message,
            known: if leads_formation {
                vec![None; robots]
            } else {
                Vec::new()
            },
            robots,
            everyone: Vec::new(),
            obstacle_tasks: Vec::with_capacity(MAX_OBSTACLE_TASKS),
            circles: Vec::with_capacity(MAX_OBSTACLE_TASKS + MAX_ROBOTS_KEPT_OUT),
            slide_side: None,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// The robots whose broadcasts this robot needs wherever they are: its formation
    /// neighbours in every shape and the leader. `None` for a formation's leader, which
    /// checks the whole formation and so needs everyone.
    pub fn listens_to(&self) -> Option<&[usize]> {
        self.listens_to.as_deref()
    }

    /// How far this robot looks for others to avoid (m): `d_c` times the sensing factor;
    /// 0 without collision avoidance.
    pub fn sensing_range(&self) -> f64 {
        self.config.collision.map_or(0.0, |c| c.distance * c.sensing_factor)
    }

    /// The last message this robot broadcast (its announcement before the first tick).
    pub fn last_message(&self) -> AgentMessage {
        self.last_message
    }

    /// The leader's mission runner (leader only).
    pub fn mission(&self) -> Option<&MissionRunner> {
        self.mission.as_ref()
    }

    /// Runs one tick.
    pub fn tick(&mut self, input: &AgentInput) -> AgentOutput {
        let t = input.time;
        // Corrector-predictor observer (thesis 2.4): the camera pose corrects, the last
        // command predicts.
        let estimate = self.observer.update(t, input.camera);
        let p = estimate.position();
        let heard = self.listen(input, p);
        let command = self.mission_command(t, p, input);
        let (lowest, after_chain) = self.lowest_task_velocity(p, &command, input);
        let Avoided {
            velocity,
            obstacle_active,
            collision_with,
        } = match self.config.avoidance {
            AvoidanceMode::Thesis => self.thesis_chain(p, lowest, after_chain, input),
            AvoidanceMode::Repel => self.keep_distances(p, lowest + after_chain, input),
        };
        let drive = self.drive(estimate, velocity);

        let message = AgentMessage {
            robot: self.config.robot,
            stamp: t,
            position: [p.x, p.y],
            velocity: [drive.velocity.x, drive.velocity.y],
            mission: self.mission.as_ref().map(|_| MissionBroadcast {
                state: command.state,
                formation: command.formation,
                velocity: command.velocity,
            }),
        };
        self.last_message = message;
        let record = AgentRecord {
            time: t,
            robot: self.config.robot,
            camera: input.camera,
            estimate,
            neighbours_heard: heard,
            mission_state: command.state,
            formation: command.formation,
            mission_velocity: command.velocity,
            lowest_velocity: [lowest.x, lowest.y],
            obstacle_active,
            collision_with,
            group_obstacle_active: command.group_obstacle_active,
            velocity: [drive.velocity.x, drive.velocity.y],
            yaw_rate: drive.yaw_rate,
            wheel_speeds: drive.wheel_speeds,
            servo_commands: drive.servo_commands,
        };
        AgentOutput {
            wheel_speeds: drive.wheel_speeds,
            servo_commands: drive.servo_commands,
            velocity: drive.velocity,
            yaw_rate: drive.yaw_rate,
            message,
            record,
        }
    }

    /// The others' broadcasts: counts them, takes the leader's mission broadcast and (the
    /// leader only, for the mission) notes everyone's position. Only the leader keeps
    /// everyone's position; the others look up the few they need, so memory stays O(N)
    /// per robot. Returns how many robots were heard.
    fn listen(&mut self, input: &AgentInput, p: Vec2) -> usize {
        let (me, leader, robots) = (self.config.robot, self.config.leader, self.robots);
        let mut heard = 0;
        for m in input.neighbours.iter().filter(|m| m.robot != me && m.robot < robots) {
            heard += 1;
            if m.robot == leader
                && let Some(b) = m.mission
            {
                self.followed = b;
            }
        }
        if !self.known.is_empty() {
            self.known.iter_mut().for_each(|k| *k = None);
            for m in input.neighbours.iter().filter(|m| m.robot < robots) {
                self.known[m.robot] = Some(m.position_at(input.time));
            }
            self.known[me] = Some(p);
        }
        heard
    }

    /// The other robots' broadcasts (own and out-of-group ones ignored).
    fn others<'a>(&self, input: &'a AgentInput) -> impl Iterator<Item = &'a AgentMessage> + Clone {
        let (me, robots) = (self.config.robot, self.robots);
        input
            .neighbours
            .iter()
            .filter(move |m| m.robot != me && m.robot < robots)
    }

    /// The lowest task's velocity: formation feedback (thesis 4, with the mission velocity
    /// in the chain or added after it) or the robot's own go-to-target; and what is added
    /// after the chain.
    fn lowest_task_velocity(&self, p: Vec2, command: &MissionBroadcastCommand, input: &AgentInput) -> (Vec2, Vec2) {
        let cfg = &self.config;
        let mv = Vec2::from(command.velocity);
        let (me, t) = (cfg.robot, input.time);
        // Networks usually deliver one message per robot in robot order: try that slot first.
        let position_of = |j: usize| {
            let direct = input.neighbours.get(j).filter(|m| m.robot == j && j != me);
            direct
                .or_else(|| self.others(input).find(|m| m.robot == j))
                .map(|m| m.position_at(t))
        };
        match &cfg.formation {
            Some(f) => {
                let links = self.local_links.get(command.formation).map_or(&[][..], |l| &l[..]);
                let u = if cfg.robot == cfg.leader && !f.leader_feedback {
                    Vec2::zeros()
                } else {
                    formation_feedback(p, links, position_of)
                };
                if f.mission_velocity_in_chain {
                    (u + mv, Vec2::zeros())
                } else {
                    (u, mv)
                }
            }
            None => match cfg.target {
                Some(tp) => {
                    let goal = input.target.unwrap_or(Vec2::from(tp.position));
                    (
                        MoveToTargetTask::new(p, goal, tp.gain, tp.speed_limit).velocity(),
                        Vec2::zeros(),
                    )
                }
                None => (Vec2::zeros(), Vec2::zeros()),
            },
        }
    }

    /// Null-space behavioural control (thesis 3): obstacles (closest first), then the
    /// closest robot, above the lowest task; `after_chain` added after it.
    fn thesis_chain(&mut self, p: Vec2, lowest: Vec2, after_chain: Vec2, input: &AgentInput) -> Avoided {
        let lowest_task = FormationTask::new(p, lowest);
        self.sense_obstacles(p, input.obstacles);
        let closest = self.closest_robot_task(p, input);
        let mut higher: [&dyn PrioritisedTask; MAX_OBSTACLE_TASKS + 1] = [&lowest_task; MAX_OBSTACLE_TASKS + 1];
        let mut n = 0;
        for (_, _, task) in &self.obstacle_tasks {
            higher[n] = task;
            n += 1;
        }
        if let Some((_, task)) = &closest {
            higher[n] = task;
            n += 1;
        }
        let chain = resolve(&higher[..n], &lowest_task);
        Avoided {
            velocity: chain.velocity + after_chain,
            obstacle_active: (0..self.obstacle_tasks.len())
                .find(|&i| chain.is_active(i))
                .map(|i| self.obstacle_tasks[i].0),
            collision_with: closest
                .as_ref()
                .filter(|_| chain.is_active(self.obstacle_tasks.len()))
                .map(|c| c.0),
        }
    }

    /// The velocity closest to `wanted` that keeps `d_o` from every obstacle and `d_c` from
    /// every robot in sensing range (the closest [`MAX_OBSTACLE_TASKS`] and
    /// [`MAX_ROBOTS_KEPT_OUT`]), pushing only away (`nsb::keep_out`), `wanted` first
    /// swerved right of robots it closes in on (`nsb::keep_right`).
    fn keep_distances(&mut self, p: Vec2, wanted: Vec2, input: &AgentInput) -> Avoided {
        // The speed the robot will be allowed, first: a formation far from its shape asks
        // for metres a second, and against that every circle in range would bind, so that
        // the command would jump where a robot enters the sensing range.
        let mut wanted = saturate(wanted, self.config.speed_limit);
        self.circles.clear();
        if let Some(op) = self.config.obstacle {
            let range = op.distance * op.sensing_factor;
            let start = self.circles.len();
            for (i, o) in input.obstacles.iter().enumerate() {
                let c = KeepOut::new(i, p, *o, kept(op.distance), op.gain);
                if c.distance <= range {
                    self.circles.push(c);
                }
            }
            closest_first(&mut self.circles[start..]);
            self.circles.truncate(start + MAX_OBSTACLE_TASKS);
        }
        let robots_from = self.circles.len();
        if let Some(cp) = self.config.collision {
            let range = cp.distance * cp.sensing_factor;
            let t = input.time;
            let (me, robots) = (self.config.robot, self.robots);
            let others = input.neighbours.iter().filter(|m| m.robot != me && m.robot < robots);
            for m in others {
                let c = KeepOut::new(ROBOT_CIRCLE + m.robot, p, m.position_at(t), kept(cp.distance), cp.gain);
                if c.distance <= range {
                    wanted = keep_right(wanted, c.normal, Vec2::from(m.velocity), c.distance, cp.distance, range);
                    self.circles.push(c);
                }
            }
            closest_first(&mut self.circles[robots_from..]);
            self.circles.truncate(robots_from + MAX_ROBOTS_KEPT_OUT);
        }
        let kept = keep_out(wanted, &self.circles, &mut self.slide_side);
        let binding = kept.binding.map(|k| self.circles[k].id);
        Avoided {
            velocity: kept.velocity,
            obstacle_active: binding.filter(|&id| id < ROBOT_CIRCLE),
            collision_with: binding.filter(|&id| id >= ROBOT_CIRCLE).map(|id| id - ROBOT_CIRCLE),
        }
    }

    /// An avoidance task for each obstacle within sensing range, closest first (at most
    /// [`MAX_OBSTACLE_TASKS`]).
    fn sense_obstacles(&mut self, p: Vec2, obstacles: &[Vec2]) {
        self.obstacle_tasks.clear();
        let Some(op) = self.config.obstacle else { return };
        let range = op.distance * op.sensing_factor;
        for (i, o) in obstacles.iter().enumerate() {
            let d = (p - o).norm();
            if d <= range {
                self.obstacle_tasks.push((i, d, AvoidanceTask::with_params(p, *o, &op)));
            }
        }
        self.obstacle_tasks
            .sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        self.obstacle_tasks.truncate(MAX_OBSTACLE_TASKS);
    }

    /// The collision-avoidance task against the closest other robot (by broadcast
    /// position extrapolated to now), with that robot's index.
    fn closest_robot_task(&self, p: Vec2, input: &AgentInput) -> Option<(usize, AvoidanceTask)> {
        let cp = self.config.collision?;
        self.others(input)
            .map(|m| {
                let q = m.position_at(input.time);
                (m.robot, q, (p - q).norm())
            })
            .min_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)))
            .map(|(j, q, _)| (j, AvoidanceTask::with_params(p, q, &cp)))
    }

    /// The chain's velocity saturated, the heading held, the wheels allocated and
    /// saturated (thesis 2.2, [`BaseDrive`]); the observer learns what the wheels will
    /// really do.
    fn drive(&mut self, estimate: Pose2, velocity: Vec2) -> WheelDrive {
        let yaw_rate = -self.config.heading_gain * wrap_angle(estimate.psi);
        let d = self.base.drive(estimate.psi, velocity, yaw_rate);
        self.observer.set_command(d.velocity, d.yaw_rate);
        d
    }

    /// The leader runs the mission; the others follow the leader's last broadcast.
    fn mission_command(&mut self, t: f64, p: Vec2, input: &AgentInput) -> MissionBroadcastCommand {
        let Some(runner) = self.mission.as_mut() else {
            return MissionBroadcastCommand::from(self.followed);
        };
        let cfg = &self.config;
        let state = runner.machine().state();
        let formation_error = match &cfg.formation {
            Some(f) => {
                let shape = &f.shapes[cfg.mission.formation_for(state).min(f.shapes.len() - 1)];
                if self.known.iter().all(Option::is_some) {
                    self.everyone.clear();
                    self.everyone.extend(self.known.iter().flatten());
                    shape.error(&f.graph, &self.everyone)
                } else {
                    f64::INFINITY
                }
            }
            None => 0.0,
        };
        let (barycentre, farthest) = group_extent(self.known.iter().flatten().copied());
        let view = GroupView {
            time: t,
            leader: p,
            barycentre,
            farthest,
            formation_error,
            obstacles: input.obstacles,
            target: input.target,
        };
        MissionBroadcastCommand::from_command(runner.step(&view))
    }
}

/// Sorts `circles` closest first (ties by id).
fn closest_first(circles: &mut [KeepOut]) {
    circles.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.id.cmp(&b.id)));
}

/// The mission command as carried in a broadcast.
#[derive(Clone, Copy, Debug)]
struct MissionBroadcastCommand {
    state: MissionState,
    formation: usize,
    velocity: [f64; 2],
    group_obstacle_active: bool,
}

impl MissionBroadcastCommand {
    fn from_command(c: MissionCommand) -> Self {
        Self {
            state: c.state,
            formation: c.formation,
            velocity: [c.velocity.x, c.velocity.y],
            group_obstacle_active: c.group_obstacle_active,
        }
    }
}

impl From<MissionBroadcast> for MissionBroadcastCommand {
    fn from(b: MissionBroadcast) -> Self {
        Self {
            state: b.state,
            formation: b.formation,
            velocity: b.velocity,
            group_obstacle_active: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent_config::{FormationConfig, TargetParams};
    use crate::allocation::OmniGeometry;
    use crate::formation::{FormationGraph, FormationShape};
    use crate::mission::{InitMovePlan, MissionPlan};
    use crate::nsb::AvoidanceParams;
    use crate::observer::ObserverGains;
    use crate::servo_curve::ServoCurve;

    fn config(robot: usize) -> AgentConfig {
        AgentConfig {
            robot,
            period: 0.1,
            geometry: OmniGeometry {
                wheel_angles: [0.0, 240f64.to_radians(), 120f64.to_radians()],
                centre_to_wheel: 0.1,
                wheel_radius: 0.0177,
            },
            servo: ServoCurve::new(vec![[0.0, 0.0], [4.0, 0.0], [10.0, 2.75], [20.0, 4.8]]).unwrap(),
            max_shaft_speed: 4.8,
            speed_limit: 0.085,
            heading_gain: 5.0,
            observer: ObserverGains {
                k_pos: 10.0,
                k_heading: 10.0,
            },
            obstacle: Some(AvoidanceParams {
                distance: 0.3,
                gain: 1.0,
                sensing_factor: 1.5,
            }),
            collision: None,
            avoidance: crate::agent_config::AvoidanceMode::Thesis,
            target: Some(TargetParams {
                position: [0.9, 0.0],
                gain: 0.5,
                speed_limit: 0.085,
            }),
            formation: None,
            mission: MissionPlan::Hold,
            leader: 0,
        }
    }

    /// Closes the loop with a perfect `x' = u` base, inside the test: the agent does not know.
    fn simulate(agent: &mut Agent, mut pose: Pose2, obstacles: &[Vec2], seconds: f64, camera: bool) -> (Pose2, f64) {
        let mut closest = f64::INFINITY;
        for k in 0..(seconds * 10.0) as usize {
            let t = k as f64 * 0.1;
            let out = agent.tick(&AgentInput {
                time: t,
                camera: camera.then_some(pose),
                neighbours: &[],
                obstacles,
                target: None,
            });
            pose = Pose2::new(
                pose.x + out.velocity.x * 0.1,
                pose.y + out.velocity.y * 0.1,
                pose.psi + out.yaw_rate * 0.1,
            );
            for o in obstacles {
                closest = closest.min((pose.position() - o).norm());
            }
        }
        (pose, closest)
    }

    #[test]
    fn single_robot_reaches_target_round_obstacle() {
        let start = Pose2::new(-0.9, 0.0, 0.0);
        let mut agent = Agent::new(config(0), start, 0.0).unwrap();
        let obstacle = [Vec2::new(0.0, -0.05)];
        let (end, closest) = simulate(&mut agent, start, &obstacle, 40.0, true);
        assert!((end.position() - Vec2::new(0.9, 0.0)).norm() < 0.01, "{end:?}");
        assert!(closest > 0.29, "kept d_o: {closest}");
    }

    #[test]
    fn heading_is_regulated_to_zero() {
        let start = Pose2::new(0.0, 0.0, 0.6);
        let mut agent = Agent::new(config(0), start, 0.0).unwrap();
        let (end, _) = simulate(&mut agent, start, &[], 5.0, true);
        assert!(end.psi.abs() < 1e-3, "{}", end.psi);
    }

    #[test]
    fn dead_reckons_without_camera() {
        let start = Pose2::new(-0.9, 0.0, 0.0);
        let mut agent = Agent::new(config(0), start, 0.0).unwrap();
        let (end, _) = simulate(&mut agent, start, &[], 40.0, false);
        // A perfect base: dead reckoning alone is exact, so the robot still arrives.
        assert!((end.position() - Vec2::new(0.9, 0.0)).norm() < 0.01, "{end:?}");
        let out = agent.tick(&AgentInput {
            time: 40.0,
            camera: None,
            neighbours: &[],
            obstacles: &[],
            target: None,
        });
        assert!(
            (out.record.estimate.position() - end.position()).norm() < 1e-9,
            "{:?} vs {end:?}",
            out.record.estimate
        );
    }

    #[test]
    fn wheel_commands_respect_the_servo_table_and_limits() {
        let mut agent = Agent::new(config(0), Pose2::new(-0.9, 0.0, 0.0), 0.0).unwrap();
        let out = agent.tick(&AgentInput {
            time: 0.0,
            camera: None,
            neighbours: &[],
            obstacles: &[],
            target: None,
        });
        for (w, c) in out.wheel_speeds.iter().zip(out.servo_commands) {
            assert!(w.abs() <= 4.8 + 1e-12);
            assert!((agent.config().servo.shaft_speed(c) - w).abs() < 1e-9);
        }
        assert!(
            (out.velocity.norm() - 0.085).abs() < 1e-9,
            "saturated travel speed: {}",
            out.velocity.norm()
        );
    }

    #[test]
    fn follower_takes_the_leaders_mission_velocity() {
        let graph = FormationGraph::complete(2).unwrap();
        let shape = FormationShape::from_positions(&graph, &[Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.4)]).unwrap();
        let plan = MissionPlan::InitMove(InitMovePlan {
            target: [1.0, 0.0],
            gain: 0.5,
            speed_limit: 0.085,
            formation_tolerance: 0.02,
        });
        let mk = |robot| AgentConfig {
            target: None,
            obstacle: None,
            formation: Some(std::sync::Arc::new(FormationConfig {
                graph: graph.clone(),
                shapes: vec![shape.clone()],
                mission_velocity_in_chain: true,
                leader_feedback: true,
            })),
            mission: plan,
            ..config(robot)
        };
        let (p1, p2) = (Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 0.4, 0.0));
        let mut leader = Agent::new(mk(0), p1, 0.0).unwrap();
        let mut follower = Agent::new(mk(1), p2, 0.0).unwrap();
        let msgs = [leader.last_message(), follower.last_message()];
        let lo = leader.tick(&AgentInput {
            time: 0.0,
            camera: Some(p1),
            neighbours: &msgs,
            obstacles: &[],
            target: None,
        });
        // Already in formation: the leader moves on at once and says so.
        let b = lo.message.mission.expect("the leader broadcasts its mission");
        assert_eq!(b.state, MissionState::Move);
        let msgs = [lo.message, follower.last_message()];
        let fo = follower.tick(&AgentInput {
            time: 0.1,
            camera: Some(p2),
            neighbours: &msgs,
            obstacles: &[],
            target: None,
        });
        assert_eq!(fo.record.mission_state, MissionState::Move);
        assert!(fo.message.mission.is_none(), "only the leader broadcasts the mission");
        assert!(
            (fo.velocity - lo.velocity).norm() < 0.02,
            "moves with the leader: {} vs {}",
            fo.velocity,
            lo.velocity
        );
    }

    /// `agents` moved by their own commands, kinematically, at 10 Hz for `seconds`: their
    /// final poses and the closest any two came.
    fn simulate_group(agents: &mut [Agent], mut poses: Vec<Pose2>, seconds: f64) -> (Vec<Pose2>, f64) {
        let mut closest = f64::INFINITY;
        for k in 0..(seconds * 10.0) as usize {
            let t = k as f64 * 0.1;
            let msgs: Vec<AgentMessage> = agents.iter().map(|a| a.last_message()).collect();
            let outs: Vec<AgentOutput> = agents
                .iter_mut()
                .zip(&poses)
                .map(|(a, p)| {
                    a.tick(&AgentInput {
                        time: t,
                        camera: Some(*p),
                        neighbours: &msgs,
                        obstacles: &[],
                        target: None,
                    })
                })
                .collect();
            for (p, o) in poses.iter_mut().zip(&outs) {
                *p = Pose2::new(
                    p.x + o.velocity.x * 0.1,
                    p.y + o.velocity.y * 0.1,
                    p.psi + o.yaw_rate * 0.1,
                );
            }
            for i in 0..poses.len() {
                for j in i + 1..poses.len() {
                    closest = closest.min((poses[i].position() - poses[j].position()).norm());
                }
            }
        }
        (poses, closest)
    }

    #[test]
    fn in_repel_mode_the_robot_reaches_its_target_round_the_obstacle() {
        let start = Pose2::new(-0.9, 0.0, 0.0);
        let cfg = AgentConfig {
            avoidance: AvoidanceMode::Repel,
            ..config(0)
        };
        let mut agent = Agent::new(cfg, start, 0.0).unwrap();
        let (end, closest) = simulate(&mut agent, start, &[Vec2::new(0.0, -0.05)], 40.0, true);
        assert!((end.position() - Vec2::new(0.9, 0.0)).norm() < 0.01, "{end:?}");
        assert!(closest > 0.3 - 1e-3, "kept d_o: {closest}");
    }

    /// Three robots crossing through each other's paths at once: each keeps d_c to both
    /// the others (one partner at a time let a robot wedged between two drive into one).
    #[test]
    fn in_repel_mode_three_robots_crossing_keep_d_c_to_every_partner() {
        let d_c = 0.3;
        let starts = [
            Pose2::new(-0.8, 0.0, 0.0),
            Pose2::new(0.4, 0.7, 0.0),
            Pose2::new(0.4, -0.7, 0.0),
        ];
        let goals = [[0.8, 0.0], [-0.4, -0.7], [-0.4, 0.7]];
        let mut agents: Vec<Agent> = (0..3)
            .map(|i| {
                let cfg = AgentConfig {
                    obstacle: None,
                    collision: Some(AvoidanceParams {
                        distance: d_c,
                        gain: 1.0,
                        sensing_factor: 1.5,
                    }),
                    target: Some(TargetParams {
                        position: goals[i],
                        gain: 0.5,
                        speed_limit: 0.085,
                    }),
                    avoidance: AvoidanceMode::Repel,
                    ..config(i)
                };
                Agent::new(cfg, starts[i], 0.0).unwrap()
            })
            .collect();
        let (ends, closest) = simulate_group(&mut agents, starts.to_vec(), 60.0);
        assert!(closest > d_c - 1e-3, "closest {closest} against d_c {d_c}");
        for (e, g) in ends.iter().zip(goals) {
            assert!((e.position() - Vec2::from(g)).norm() < 0.02, "{e:?} short of {g:?}");
        }
    }
}
