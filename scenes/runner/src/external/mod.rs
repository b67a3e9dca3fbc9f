//! The twin as the lab's world for robots outside it: chosen robots' controllers run as
//! their own processes (`omnitwin-robot`, or any program speaking the lab protocol) and
//! the twin plays their bodies, the camera and lab PC (or takes a real lab PC's poses),
//! and the network, on the wall clock; the lab (an operator) may start, stop and reset it.

mod arrivals;
mod cpu_share;
mod lockstep;
mod world_socket;

use crate::run::{open_app, prepare};
use crate::runner::clock::SimClock;
use crate::runner::dynamic_plant::DynamicWorld;
use crate::runner::external_stats::{Ending, ExternalReport, ExternalRobotStats, ExternalStats};
use crate::runner::lab_camera::LabCamera;
use crate::runner::lab_network::{ExternalMail, Packet};
use crate::runner::robot::{BaseCommand, Controller, ExternalBody, RobotIndex};
use crate::runner::{Fidelity, RunError, RunOptions, RunReport, finish_run};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
pub use lockstep::Lockstep;
use omni_controllers::mission::MissionState;
use omni_logs::quantiles::quantiles;
use omni_protocol::agent_wire::broadcast_of;
use omni_protocol::{CameraPose, InboxLimits, Kind, LAB, LabKey, Origin, RunCommand, SourceRule, ValueRanges};
use omni_scene::Scene;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
pub use world_socket::{Arrival, ReceiveOn, WorldSocket};

/// How the twin serves robots outside it.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalOptions {
    /// Robots (from 0) whose controllers run outside; the others run inside as usual.
    pub robots: Vec<usize>,
    /// The twin's socket: the bodies' wheel commands and the robots' broadcasts arrive
    /// here (`omnitwin robot-config` points each robot's body and peers at it).
    pub listen: SocketAddr,
    /// Where each robot of the scene listens (from 0). Port 0 is a robot whose program
    /// binds a port of the OS's choice and says which ([`RunCommand::Listening`]): the
    /// world sends it nothing until then.
    pub robot_addresses: Vec<SocketAddr>,
    /// The run id.
    pub run: u32,
    /// A robot that sent wheel commands and then none for this long (s) is taken off the
    /// floor, as a `robot-removed` fault.
    pub body_timeout_s: f64,
    /// The robots' processes share this machine: the world steps on one core at a low
    /// priority, its socket's thread on the others, so that a robot's tick and a
    /// packet's arrival never wait for the world's frame (`cpu_share`).
    pub share_cpu: bool,
    /// Wait for the lab's start (run control from an operator at the twin's socket)
    /// before run time 0, instead of starting at once.
    pub hold: bool,
    /// A lab PC outside the twin (`omnitwin lab --world`) listening here: it hears the
    /// run's start and stop, tracks its own camera and sends the poses to the twin, whose
    /// camera is then off. Its poses pass the twin's network model like the twin's own.
    pub lab_pc: Option<SocketAddr>,
    /// The episode (from 1). Each reset ends one; the next is a new run of the scene,
    /// and the robots outside and the lab PC hear the reset before its start.
    pub episode: u32,
    /// Lockstep on simulated time, waiting this long (s of wall time) for each tick's
    /// answers; `None` runs on the wall clock.
    pub lockstep: Option<f64>,
    /// In lockstep, how long (s of wall time) the first tick waits for every robot
    /// outside to listen: a program on port 0 to say where, one on a known port to open
    /// it ([`DEFAULT_LISTEN_TIMEOUT_S`] unless a command says otherwise).
    pub listen_timeout_s: f64,
}

/// How long a lockstep run waits by default for the robots outside to listen (s): a
/// program starting an interpreter and its libraries takes seconds.
pub const DEFAULT_LISTEN_TIMEOUT_S: f64 = 60.0;

/// How long a lockstep tick waits for its answers by default (s).
pub const DEFAULT_TICK_TIMEOUT_S: f64 = 5.0;

/// What the world tells its caller as a run goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorldEvent {
    /// Its socket is bound and it waits for the lab's start ([`ExternalOptions::hold`]).
    Holding,
    /// Run time 0.
    Started,
}

/// The twin repeats its start this often (s of run time), so that a robot started late
/// joins the run.
const START_EVERY_S: f64 = 0.5;

/// Stop and reset are sent this many times (UDP may lose one).
const STOP_REPEATS: usize = 3;

/// How often a held world looks whether it should go on waiting.
const HOLD_POLL: Duration = Duration::from_millis(20);

/// Median, p99, p99.5 and max: the p99.5s of the two halves bound the round trip's p99.
const TRANSIT_QUANTILES: [f64; 4] = [0.5, 0.99, 0.995, 1.0];

/// The most timing samples kept per figure (about 28 hours of steps at 100 Hz).
const MAX_SAMPLES: usize = 10_000_000;

/// The longest body timeout taken (s): an hour.
pub const MAX_BODY_TIMEOUT_S: f64 = 3600.0;

/// Times in packets this long after the scene's end (s) are still taken (the lab PC's and
/// the robots' clocks run a little apart).
pub const RUN_TIME_SLACK_S: f64 = 60.0;

/// The values a robot of `scene` can take: its arena (0.5 m beyond its walls), its
/// robots' speeds, its duration and [`RUN_TIME_SLACK_S`].
pub fn scene_value_ranges(scene: &Scene) -> ValueRanges {
    let reach: Vec<_> = scene.agents.iter().map(omni_protocol::agent_wire::reach).collect();
    ValueRanges::of(scene.arena, &reach, scene.duration + RUN_TIME_SLACK_S)
}

/// The world's socket for `scene`'s lab, keyed by `key`: each robot's packets from its
/// host only, a lab PC's poses from its socket only.
pub fn bind_world(scene: &Scene, ext: &ExternalOptions, key: LabKey) -> Result<WorldSocket, RunError> {
    let limits = InboxLimits {
        run: ext.run,
        robots: scene.robots.len() as u16,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
        ranges: scene_value_ranges(scene),
    };
    let mut sources: Vec<SourceRule> = ext
        .robot_addresses
        .iter()
        .enumerate()
        .map(|(k, a)| SourceRule {
            sender: k as u16,
            kinds: Vec::new(),
            from: vec![Origin::Host(a.ip())],
        })
        .collect();
    if let Some(pc) = ext.lab_pc {
        sources.push(SourceRule {
            sender: LAB,
            kinds: vec![Kind::CameraPose],
            from: vec![Origin::Socket(pc)],
        });
    }
    WorldSocket::bind(
        ext.listen,
        ext.robot_addresses.clone(),
        (limits, key, sources),
        Instant::now(),
        match ext.lockstep {
            Some(_) => ReceiveOn::Caller,
            None => ReceiveOn::Thread {
                spare_first_core: ext.share_cpu,
            },
        },
    )
    .map_err(|source| RunError::Io {
        path: ext.listen.to_string().into(),
        source,
    })
}

/// Runs `scene` at full fidelity on the wall clock with `ext.robots` outside the twin, on
/// `socket` ([`bind_world`]; one for every episode), and writes the same files as
/// [`crate::run_scene`] (the external robots' agents write their own `agents.csv`);
/// `summary.json` gains an `external` section, whose `ended_by` says whether the lab
/// stopped or reset it. `on_event` hears when the world holds for the lab's start and
/// when run time 0 comes, once the world is built.
pub fn run_external(
    scene: &Scene,
    opts: &RunOptions,
    ext: &ExternalOptions,
    socket: &mut WorldSocket,
    on_event: impl FnMut(WorldEvent),
) -> Result<RunReport, RunError> {
    run_external_watched(scene, opts, ext, socket, on_event, &mut || None)
}

/// [`run_external`] with `watch` saying why a robot's program is gone, if it is (the
/// world started them): in lockstep that ends the run as failed, its logs written up to
/// then, and the error names it.
pub fn run_external_watched(
    scene: &Scene,
    opts: &RunOptions,
    ext: &ExternalOptions,
    socket: &mut WorldSocket,
    mut on_event: impl FnMut(WorldEvent),
    watch: &mut dyn FnMut() -> Option<String>,
) -> Result<RunReport, RunError> {
    check(scene, opts, ext)?;
    let scene = prepare(scene, opts)?;
    let scene = scene.as_ref();
    let mut app = open_app(scene, opts)?;
    let io = |source| RunError::Io {
        path: ext.listen.to_string().into(),
        source,
    };
    let mut started = Instant::now();
    if ext.episode > 1 {
        socket.new_episode(started);
    } else {
        socket.restart_clock(started);
    }
    if ext.lab_pc.is_some()
        && let Some(mut camera) = app.world_mut().get_resource_mut::<LabCamera>()
    {
        camera.outside = true;
    }
    let mut bridge = Bridge::new(&mut app, scene, ext, socket);
    if ext.share_cpu {
        cpu_share::step_on_the_first_core();
    }
    if ext.hold {
        on_event(WorldEvent::Holding);
        started = bridge.hold().map_err(io)?;
    }
    if ext.episode > 1 {
        bridge.tell_all(RunCommand::Reset, 0.0);
    }
    on_event(WorldEvent::Started);
    let result = match ext.lockstep {
        Some(_) => bridge.run_lockstep(&mut app, watch),
        None => bridge.run(&mut app, started),
    };
    // Counted before the robots hear the end (what they send as they stop is not the
    // run's, and would make two lockstep runs differ).
    let report = bridge.report();
    let end_at = match ext.lockstep {
        Some(_) => app.world().resource::<crate::runner::clock::SimClock>().time(),
        None => started.elapsed().as_secs_f64(),
    };
    // Whatever ended the run (but a reset, after which the next episode starts), the
    // robots outside and the lab PC hear that it is over.
    if bridge.ended_by != Ending::Reset {
        bridge.tell_all(RunCommand::Stop, end_at);
    }
    let failure = bridge.failure.take();
    result.map_err(io)?;
    let wall = started.elapsed().as_secs_f64();
    app.insert_resource(report);
    let report = finish_run(app.world_mut(), scene, opts, wall, None)?;
    match failure {
        Some(why) => Err(RunError::External(format!(
            "{why}; the logs up to then are in {}",
            opts.out_dir.display()
        ))),
        None => Ok(report),
    }
}

fn check(scene: &Scene, opts: &RunOptions, ext: &ExternalOptions) -> Result<(), RunError> {
    let refuse = |why: String| Err(RunError::External(why));
    if let Err(why) = check_clock(opts.fidelity, ext.lockstep) {
        return refuse(why);
    }
    if ext.lockstep.is_some() && ext.lab_pc.is_some() {
        return refuse("a lab PC outside runs on the wall clock: no --lockstep with --camera outside".into());
    }
    if opts.video.is_some() || opts.window {
        return refuse("robots outside the twin run with the world's own pacing: no --render".into());
    }
    let n = scene.robots.len();
    if let Some(r) = ext.robots.iter().find(|&&r| r >= n) {
        return refuse(format!("robot {} is not in the scene, which has {n}", r + 1));
    }
    if ext.robot_addresses.len() != n {
        return refuse(format!("{} robot addresses for {n} robots", ext.robot_addresses.len()));
    }
    check_seconds("--body-timeout", ext.body_timeout_s)
        .and_then(|()| check_seconds("--listen-timeout", ext.listen_timeout_s))
        .or_else(refuse)
}

/// A wait of `s` seconds that command-line flag `flag` gives, or why it cannot be one:
/// it must lie in (0, [`MAX_BODY_TIMEOUT_S`]].
pub fn check_seconds(flag: &str, s: f64) -> Result<(), String> {
    match s.is_finite() && s > 0.0 && s <= MAX_BODY_TIMEOUT_S {
        true => Ok(()),
        false => Err(format!(
            "{flag} {}: give seconds in (0, {MAX_BODY_TIMEOUT_S}]",
            omni_logs::number_text::short(s)
        )),
    }
}

/// Whether robots outside can run at `fidelity` on this clock (`lockstep`: its tick
/// timeout, s; `None` the wall clock), or why not.
pub fn check_clock(fidelity: Fidelity, lockstep: Option<f64>) -> Result<(), String> {
    match lockstep {
        None if fidelity != Fidelity::Full => Err(format!(
            "--fidelity {}: on the wall clock the world runs full fidelity (the camera, the lab PC and the network); add --lockstep for dynamic",
            fidelity.name()
        )),
        None => Ok(()),
        Some(_) if fidelity == Fidelity::Kinematic => {
            Err("robots outside the twin drive wheels: give --fidelity dynamic or full, not kinematic".into())
        }
        Some(t) => check_seconds("--tick-timeout", t),
    }
}

/// One robot outside, as the twin sees it.
#[derive(Clone, Debug, Default)]
struct Outside {
    stats: ExternalRobotStats,
    /// Wall time of its last wheel command.
    last_heard: Option<Instant>,
    /// Its newest wheel command's stamp (s of its run time).
    newest_stamp: Option<f64>,
    /// Wheel angles since the start (rad), for its wheel states.
    angles: [f64; 3],
    /// Each wheel command's travel (s).
    transit: Vec<f64>,
}

/// What the lab (an operator, a lab PC) did to the run, for the summary.
#[derive(Clone, Copy, Debug, Default)]
struct LabSide {
    lab_pc: Option<SocketAddr>,
    held_s: f64,
    run_control: u64,
    lab_pc_poses: u64,
    episode: u32,
}

/// The twin's side of the link: the socket, the robots outside and what it measured.
struct Bridge<'a> {
    socket: &'a mut WorldSocket,
    listen: String,
    /// Entity of each robot (from 0).
    entities: Vec<Entity>,
    /// The robots outside, by robot index (`None` for those inside).
    outside: Vec<Option<Outside>>,
    /// Every robot's estimated heading and commanded yaw rate, for the broadcasts relayed.
    heading: Vec<(f64, f64)>,
    /// Mission states an external leader broadcast, with when (s).
    leader_states: Vec<(MissionState, f64)>,
    step_s: f64,
    camera_rate: f64,
    body_timeout: Duration,
    ignored: u64,
    lateness: Vec<f64>,
    lab: LabSide,
    ended_by: Ending,
    /// In lockstep, its state.
    lockstep: Option<Lockstep>,
    /// The lab network model runs (`full`); at `dynamic` the ideal one.
    networked: bool,
    /// Why a lockstep run failed.
    failure: Option<String>,
}

impl<'a> Bridge<'a> {
    fn new(app: &mut App, scene: &Scene, ext: &ExternalOptions, socket: &'a mut WorldSocket) -> Self {
        let n = scene.robots.len();
        let mut entities = vec![Entity::PLACEHOLDER; n];
        let mut q = app.world_mut().query::<(Entity, &RobotIndex)>();
        for (e, i) in q.iter(app.world()) {
            entities[i.0] = e;
        }
        let mut outside = vec![None; n];
        for &r in &ext.robots {
            app.world_mut().entity_mut(entities[r]).insert(ExternalBody);
            outside[r] = Some(Outside {
                stats: ExternalRobotStats {
                    robot: r + 1,
                    ..Default::default()
                },
                ..Default::default()
            });
        }
        app.insert_resource(ExternalMail {
            external: outside.iter().map(Option::is_some).collect(),
            packets: Vec::new(),
        });
        Self {
            listen: match ext.lockstep {
                Some(_) => ext.listen.to_string(),
                None => socket
                    .local_addr()
                    .map_or_else(|_| ext.listen.to_string(), |a| a.to_string()),
            },
            socket,
            entities,
            outside,
            heading: vec![(0.0, 0.0); n],
            leader_states: Vec::new(),
            step_s: scene.step,
            camera_rate: scene.camera.rate,
            body_timeout: Duration::from_secs_f64(ext.body_timeout_s),
            ignored: 0,
            lateness: Vec::new(),
            lab: LabSide {
                lab_pc: ext.lab_pc,
                episode: ext.episode,
                ..Default::default()
            },
            ended_by: Ending::End,
            lockstep: ext.lockstep.map(|t| Lockstep::new(n, t, ext.listen_timeout_s)),
            networked: app
                .world()
                .contains_resource::<crate::runner::lab_network::LabNetwork>(),
            failure: None,
        }
    }

    /// Waits for the lab's start; returns the run's epoch (its run time 0), from the
    /// start's own run time. What else arrives meanwhile is ignored: nothing runs yet.
    fn hold(&mut self) -> std::io::Result<Instant> {
        let began = Instant::now();
        loop {
            let mut start = None;
            let mut ignored = 0;
            self.socket.receive_until(Instant::now() + HOLD_POLL, |a, _| match a {
                Arrival::Run { control } if control.command == RunCommand::Start && start.is_none() => {
                    start = Some(control.run_time_zero(Instant::now()));
                }
                _ => ignored += 1,
            })?;
            self.ignored += ignored;
            if let Some(epoch) = start {
                self.lab.run_control += 1;
                self.lab.held_s = began.elapsed().as_secs_f64();
                self.socket.restart_clock(epoch);
                return Ok(epoch);
            }
        }
    }

    /// Sends `command` (at run time `at`) to every robot outside and to the lab PC,
    /// [`STOP_REPEATS`] times.
    fn tell_all(&mut self, command: RunCommand, at: f64) {
        let to = self.everyone_outside();
        self.socket.send_run_to(&to, command, at, STOP_REPEATS);
    }

    /// The addresses of the robots outside and of the lab PC.
    fn everyone_outside(&self) -> Vec<SocketAddr> {
        let robots = self
            .outside_robots()
            .into_iter()
            .filter_map(|r| self.socket.robot_address(r));
        robots.chain(self.lab.lab_pc).collect()
    }

    /// Steps `app` on the wall clock from `started` to its end: between steps the
    /// packets from outside are taken, after each what is due outside is sent.
    fn run(&mut self, app: &mut App, started: Instant) -> std::io::Result<()> {
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
        let start_every = ((START_EVERY_S / self.step_s).round() as u64).max(1);
        loop {
            let clock = *app.world().resource::<SimClock>();
            if clock.tick > clock.end || self.ended_by != Ending::End {
                return Ok(());
            }
            let due = started + Duration::from_secs_f64(clock.time());
            let run_time = || started.elapsed().as_secs_f64();
            let mut arrivals = Vec::new();
            self.socket.receive_until(due, |a, now| arrivals.push((a, now)))?;
            for (a, now) in arrivals {
                self.take(app.world_mut(), a, now);
            }
            if self.lateness.len() < MAX_SAMPLES {
                self.lateness.push(run_time() - clock.time());
            }
            self.lift_the_silent(app.world_mut(), clock.time());
            if clock.tick.is_multiple_of(start_every) {
                let to = self.everyone_outside();
                self.socket.send_run_to(&to, RunCommand::Start, run_time(), 1);
            }
            self.note_inside_headings(app.world_mut());
            app.update();
            self.send_mail(app.world_mut(), run_time(), 1);
        }
    }

    fn outside_robots(&self) -> Vec<usize> {
        (0..self.outside.len()).filter(|&r| self.outside[r].is_some()).collect()
    }

    /// The estimated heading and commanded yaw rate of every robot inside, which their
    /// broadcasts carry on the wire (the agents' own messages do not).
    fn note_inside_headings(&mut self, world: &mut World) {
        let mut q = world.query::<(&RobotIndex, &Controller, &BaseCommand)>();
        for (i, c, b) in q.iter(world) {
            if self.outside[i.0].is_none()
                && let Some(r) = c.last
            {
                self.heading[i.0] = (r.estimate.psi, b.yaw_rate);
            }
        }
    }

    /// Sends on what the network model delivered to robots outside in the last `steps`
    /// steps, and advances their wheel angles by them (at the last step's shaft speeds).
    fn send_mail(&mut self, world: &mut World, now: f64, steps: u64) {
        let mail = std::mem::take(&mut world.resource_mut::<ExternalMail>().packets);
        for p in mail {
            match p {
                Packet::Pose { to, pose, exposed_at } => {
                    if let Some(Some(o)) = self.outside.get_mut(to) {
                        o.stats.poses_sent += 1;
                    }
                    self.socket.send_pose(CameraPose {
                        robot: to as u16,
                        frame: (exposed_at * self.camera_rate).round().clamp(0.0, u32::MAX as f64) as u32,
                        exposed_at,
                        x: pose.x,
                        y: pose.y,
                        psi: pose.psi,
                        sent_at: now,
                    });
                }
                Packet::Message { to, message } => {
                    let (heading, yaw) = self.heading[message.robot];
                    self.socket
                        .send_broadcast(to, message.robot, broadcast_of(&message, heading, yaw));
                }
            }
        }
        let dynamic = world.resource::<DynamicWorld>();
        for (robot, o) in self.outside.iter_mut().enumerate() {
            if let Some(o) = o {
                for (angle, w) in o.angles.iter_mut().zip(dynamic.world.wheels(robot)) {
                    *angle += w.actuator.shaft_speed * self.step_s * steps as f64;
                }
            }
        }
    }

    fn report(&mut self) -> ExternalReport {
        let to_ms = |s: f64| s * 1000.0;
        // The run's figure from every robot's samples, each kept once.
        let mut all: Vec<f64> = self
            .outside
            .iter()
            .flatten()
            .flat_map(|o| o.transit.iter().copied())
            .collect();
        ExternalReport(
            ExternalStats {
                listen: self.listen.clone(),
                lockstep: self.lockstep.is_some(),
                episode: self.lab.episode,
                ended_by: self.ended_by,
                held_s: self.lab.held_s,
                run_control: self.lab.run_control,
                lab_pc_poses: self.lab.lab_pc_poses,
                robots: self
                    .outside
                    .iter_mut()
                    .flatten()
                    .map(|o| ExternalRobotStats {
                        command_transit_ms: quantiles(&mut o.transit, TRANSIT_QUANTILES, 0.0).map(to_ms),
                        ..o.stats.clone()
                    })
                    .collect(),
                packets: self.socket.counts(),
                ignored: self.ignored,
                step_lateness_ms: quantiles(&mut self.lateness, [0.5, 0.99, 1.0], 0.0).map(to_ms),
                command_transit_ms: quantiles(&mut all, TRANSIT_QUANTILES, 0.0).map(to_ms),
            },
            std::mem::take(&mut self.leader_states),
        )
    }
}
