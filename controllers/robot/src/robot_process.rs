//! One robot's process: its unchanged agent ticked on the wall clock at its rate, fed by
//! the camera poses and broadcasts that arrive, driving its body and writing `agents.csv`
//! as the twin does; a reset of the lab ends an episode and waits for the next start.

use super::drive::{Drive, DriveError};
use super::robot_config::RobotConfig;
use super::robot_report::{Ending, RobotReport, signal_name};
use omni_controllers::{AgentInput, AgentMessage, ControlledRobot, Pose2, Vec2};
use omni_logs::agent_log::{agents_header, write_tick};
use omni_logs::csv_writer::CsvWriter;
use omni_logs::quantiles::quantiles;
use omni_protocol::agent_wire::{broadcast_of, message_of};
use omni_protocol::{Header, Inbox, LAB, Outgoing, Packet, RunCommand, RunControl, WheelCommand};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Why a robot process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// Its socket or log could not be opened or written.
    #[error("{what}: {source}")]
    Io {
        /// The socket's address or the file.
        what: String,
        /// Why.
        source: std::io::Error,
    },
    /// Its body refused.
    #[error(transparent)]
    Drive(#[from] DriveError),
    /// Its controller configuration was refused.
    #[error("the controller: {0}")]
    Agent(String),
    /// The controller's code panicked: the wheels were stopped and the log closed.
    #[error("the controller panicked ({0}); the wheels were stopped and agents.csv closed")]
    Panicked(String),
}

/// How one episode ended.
enum EpisodeEnd {
    /// The run is over, so.
    Over(Ending),
    /// The lab's reset: back to the start, waiting for the next start.
    Reset,
}

/// One robot's process.
pub struct RobotProcess {
    cfg: RobotConfig,
    agent: ControlledRobot,
    drive: Box<dyn Drive>,
    socket: UdpSocket,
    inbox: Inbox,
    out: Outgoing,
    out_dir: PathBuf,
    log: Option<CsvWriter>,
    /// The newest broadcast of each robot.
    heard: Vec<Option<AgentMessage>>,
    /// The freshest camera pose since the last tick, with its exposure time and its
    /// transit (s).
    pose: Option<(Pose2, f64, f64)>,
    /// The last tick's wheel command's stamp and its pose's transit (s), until the body's
    /// wheel state tells when the command arrived.
    awaiting_body: Option<(f64, f64)>,
    /// Each such round trip (s).
    round_trip: Vec<f64>,
    /// The exposure time of the freshest pose taken so far.
    newest_exposure: Option<f64>,
    /// The socket's mode as last set (non-blocking, read timeout): set again only when it
    /// changes, not at every read (two system calls a packet in lockstep otherwise).
    socket_mode: Option<(bool, Option<Duration>)>,
    /// Run time at which the last pose arrived (s).
    last_pose_at: f64,
    obstacles: Vec<Vec2>,
    started: Option<Instant>,
    lateness: Vec<f64>,
    /// Each accepted pose's travel (s).
    pose_transit: Vec<f64>,
    /// Nonzero once a signal asked the process to stop: the signal's number.
    interrupt: Arc<AtomicUsize>,
    /// In lockstep (the run started with a step), the last step's run time (s): the
    /// robot's clock is the world's simulated one.
    lockstep: Option<f64>,
    /// How long a lockstep run waits for the next step before it takes the world as
    /// gone (s): the start wait.
    step_wait: f64,
    report: RobotReport,
}

/// The last this much of a wait for the next tick (s) is slept in exact steps, not left
/// to the socket's coarse timeout.
const FINE_WAIT_S: f64 = 0.012;

/// The step of that last stretch (s): how late a packet in it may be taken.
const FINE_STEP_S: f64 = 0.0002;

/// How often a robot on a port the OS chose tells its lab where it listens before the
/// run starts (s).
const LISTENING_EVERY_S: f64 = 0.1;

/// The longest a wait goes without looking whether a signal came (s).
const SIGNAL_POLL_S: f64 = 0.05;

/// The most poses and broadcasts kept from before a lockstep run's first step (a pose
/// and a broadcast of each robot, with room).
const MAX_EARLY: usize = 1024;

/// The most tick lateness samples kept (28 h at 10 Hz); later ticks are not sampled.
const MAX_LATENESS_SAMPLES: usize = 1_000_000;

/// Where episode `k`'s (from 1) `agents.csv` goes: the folder itself for the first,
/// `episode-k/` for each after a reset.
pub fn episode_dir(out_dir: &Path, k: u32) -> PathBuf {
    if k <= 1 {
        out_dir.to_path_buf()
    } else {
        out_dir.join(format!("episode-{k}"))
    }
}

fn open_log(dir: &Path, header: &str) -> Result<CsvWriter, RobotError> {
    let io = |what: &Path| {
        let what = what.display().to_string();
        move |source| RobotError::Io { what, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let path = dir.join("agents.csv");
    CsvWriter::create(&path, header).map_err(io(&path))
}

impl RobotProcess {
    /// The process of `cfg` driving `drive`, its `agents.csv` in `out_dir`.
    pub fn new(cfg: RobotConfig, drive: Box<dyn Drive>, out_dir: &Path) -> Result<Self, RobotError> {
        let agent = Self::fresh_agent(&cfg)?;
        let socket = UdpSocket::bind(cfg.listen).map_err(|source| RobotError::Io {
            what: cfg.listen.to_string(),
            source,
        })?;
        let log = open_log(out_dir, &agents_header(agent.controller().columns()))?;
        let inbox = Inbox::new(cfg.inbox_limits(), cfg.key.clone()).with_sources(cfg.sources());
        Ok(Self {
            heard: vec![None; cfg.robots as usize],
            obstacles: cfg.obstacles.iter().map(|o| Vec2::new(o[0], o[1])).collect(),
            report: RobotReport::new(cfg.agent.robot),
            out: Outgoing::new(cfg.run, cfg.agent.robot as u16, cfg.key.clone()),
            cfg,
            agent,
            drive,
            socket,
            inbox,
            out_dir: out_dir.to_path_buf(),
            log: Some(log),
            pose: None,
            awaiting_body: None,
            round_trip: Vec::new(),
            newest_exposure: None,
            socket_mode: None,
            last_pose_at: 0.0,
            started: None,
            lateness: Vec::new(),
            pose_transit: Vec::new(),
            interrupt: Arc::new(AtomicUsize::new(0)),
            lockstep: None,
            step_wait: 60.0,
        })
    }

    fn fresh_agent(cfg: &RobotConfig) -> Result<ControlledRobot, RobotError> {
        let start = Pose2::new(cfg.start[0], cfg.start[1], cfg.start[2]);
        let controller = cfg.controller.build(&cfg.agent, start).map_err(RobotError::Agent)?;
        let base =
            omni_controllers::base_drive::BaseDrive::of(&cfg.agent).map_err(|e| RobotError::Agent(e.to_string()))?;
        Ok(ControlledRobot::new(cfg.agent.robot, controller, base))
    }

    /// The address it listens on (its configured one, the port chosen when that was 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.socket.local_addr().expect("a bound socket has an address")
    }

    /// The flag a signal handler sets to the signal's number to stop the run (the run
    /// looks at it at least every 50 ms, then stops the wheels and closes the log).
    pub fn interrupt(&self) -> Arc<AtomicUsize> {
        self.interrupt.clone()
    }

    /// Waits up to `start_wait` (s) for the lab's start, then ticks until the lab sends
    /// stop, `duration` (s of run time) passes or a signal comes; a reset ends the
    /// episode and waits for the next start. However it ends (an error, a panic of the
    /// controller), the body is released (servos neutral, channels disabled) and the log
    /// closed whole.
    pub fn run(mut self, start_wait: f64, duration: Option<f64>) -> Result<RobotReport, RobotError> {
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.run_inner(start_wait, duration)));
        let released = self.drive.release();
        let closed = self.log.take().map(|l| l.finish());
        match result {
            Ok(r) => r?,
            Err(panic) => {
                let why = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".into());
                return Err(RobotError::Panicked(why));
            }
        }
        released?;
        if let Some(Err(e)) = closed {
            return Err(RobotError::Io {
                what: "agents.csv".into(),
                source: e,
            });
        }
        self.report.tick_lateness_ms = quantiles(&mut self.lateness, [0.5, 0.99, 1.0], 0.0).map(|s| s * 1000.0);
        self.report.pose_transit_ms =
            quantiles(&mut self.pose_transit, [0.5, 0.99, 0.995, 1.0], 0.0).map(|s| s * 1000.0);
        self.report.round_trip_ms = quantiles(&mut self.round_trip, [0.5, 0.99, 1.0], 0.0).map(|s| s * 1000.0);
        self.report.packets = self.inbox.counts;
        Ok(self.report)
    }

    fn run_inner(&mut self, start_wait: f64, duration: Option<f64>) -> Result<(), RobotError> {
        self.step_wait = start_wait;
        loop {
            if !self.wait_for_start(start_wait)? {
                return Ok(());
            }
            self.report.episodes += 1;
            match self.episode(duration)? {
                EpisodeEnd::Over(ending) => {
                    self.report.ending = ending;
                    return Ok(());
                }
                EpisodeEnd::Reset => self.reset()?,
            }
        }
    }

    /// Ticks one episode from run time 0 until it ends.
    fn episode(&mut self, duration: Option<f64>) -> Result<EpisodeEnd, RobotError> {
        if self.lockstep.is_some() {
            return self.lockstep_episode(duration);
        }
        let period = self.cfg.agent.period;
        let mut k: u64 = 0;
        loop {
            let due = k as f64 * period;
            if duration.is_some_and(|d| due > d + 1e-9) {
                return Ok(EpisodeEnd::Over(Ending::Duration));
            }
            if let Some(end) = self.receive_until(due)? {
                return Ok(end);
            }
            let now = self.now();
            if self.lateness.len() < MAX_LATENESS_SAMPLES {
                self.lateness.push(now - due);
            }
            self.tick(now)?;
            // A process late by more than a period skips the ticks it missed.
            let next = ((now / period).floor() as u64 + 1).max(k + 1);
            self.report.missed_ticks += next - k - 1;
            k = next;
        }
    }

    /// Run time now (s): the wall clock's since the start, or in lockstep the last step's.
    fn now(&self) -> f64 {
        if let Some(at) = self.lockstep {
            return at;
        }
        self.started.map_or(0.0, |s| s.elapsed().as_secs_f64())
    }

    /// One episode in lockstep: a tick at each step's run time, as soon as it comes, until
    /// the lab's stop or reset, `duration`, a signal, or a world silent for the start wait.
    fn lockstep_episode(&mut self, duration: Option<f64>) -> Result<EpisodeEnd, RobotError> {
        let mut at = self.lockstep.unwrap_or(0.0);
        loop {
            if duration.is_some_and(|d| at > d + 1e-9) {
                return Ok(EpisodeEnd::Over(Ending::Duration));
            }
            self.lockstep = Some(at);
            self.tick(at)?;
            at = match self.receive_step()? {
                Ok(next) => next,
                Err(end) => return Ok(end),
            };
        }
    }

    /// Takes packets until the world's next step (its run time), or the episode's end.
    fn receive_step(&mut self) -> Result<Result<f64, EpisodeEnd>, RobotError> {
        let mut buf = [0u8; 2048];
        let waiting = Instant::now();
        // What the world sends before a step is stamped up to that step's time: the inbox
        // reads it against the tick to come.
        let inbox_time = self.now() + self.cfg.agent.period;
        loop {
            if self.interrupted() {
                return Ok(Err(EpisodeEnd::Over(Ending::Signal)));
            }
            if waiting.elapsed().as_secs_f64() > self.step_wait {
                eprintln!(
                    "robot {}: no step from the world for {:.0} s after t = {:.2} s: it is gone",
                    self.cfg.agent.robot + 1,
                    self.step_wait,
                    self.now()
                );
                return Ok(Err(EpisodeEnd::Over(Ending::WorldSilent)));
            }
            let Some((n, from)) = self.recv_within(&mut buf, SIGNAL_POLL_S)? else {
                continue;
            };
            match self.inbox.accept(&buf[..n], from, inbox_time) {
                // A step repeated, or one older than the tick done, asks nothing new.
                Some(Packet::RunControl(h, r)) if h.sender == LAB && r.command == RunCommand::Step => {
                    if r.at > self.now() {
                        return Ok(Ok(r.at));
                    }
                    continue;
                }
                Some(packet) => {
                    if let Some(end) = self.take(packet, inbox_time) {
                        return Ok(Err(end));
                    }
                }
                None => {}
            }
        }
    }

    /// The signal that asked the process to stop, if one did: noted in the report.
    fn interrupted(&mut self) -> bool {
        let sig = self.interrupt.load(Ordering::Relaxed);
        if sig != 0 {
            self.report.ending = Ending::Signal;
            self.report.signal = Some(signal_name(sig as i32));
        }
        sig != 0
    }

    /// Takes packets until the lab's start (true) or `wait` s pass or a signal comes
    /// (false). A start is the lab's, authenticated, and joins within the run's longest
    /// time (the inbox refuses a later `at`).
    fn wait_for_start(&mut self, wait: f64) -> Result<bool, RobotError> {
        let begun = Instant::now();
        let mut early = Vec::new();
        let mut buf = [0u8; 2048];
        let mut said: Option<Instant> = None;
        while begun.elapsed().as_secs_f64() < wait {
            if self.interrupted() {
                return Ok(false);
            }
            if said.is_none_or(|at| at.elapsed().as_secs_f64() >= LISTENING_EVERY_S) {
                self.say_listening();
                said = Some(Instant::now());
            }
            let left = (wait - begun.elapsed().as_secs_f64()).clamp(1e-3, SIGNAL_POLL_S);
            // Before the start nothing is lost by a failed read: it is tried again.
            let Ok(Some((n, from))) = self.recv_within(&mut buf, left) else {
                continue;
            };
            match self.inbox.accept(&buf[..n], from, 0.0) {
                Some(Packet::RunControl(h, r)) if h.sender == LAB && r.command == RunCommand::Start => {
                    // Run time starts when the lab's did: a robot started late joins at `at`.
                    self.started = Some(r.run_time_zero(Instant::now()));
                    self.last_pose_at = self.now();
                    self.report.before_start += early.len() as u64;
                    return Ok(true);
                }
                // A world in lockstep starts the run with its first step, after what is
                // for that first tick (its pose, the others' broadcasts).
                Some(Packet::RunControl(h, r)) if h.sender == LAB && r.command == RunCommand::Step => {
                    self.started = Some(Instant::now());
                    self.lockstep = Some(r.at);
                    self.last_pose_at = r.at;
                    for p in std::mem::take(&mut early) {
                        self.take(p, r.at);
                    }
                    return Ok(true);
                }
                Some(p @ (Packet::CameraPose(..) | Packet::Broadcast(..))) if early.len() < MAX_EARLY => early.push(p),
                _ => self.report.before_start += 1,
            }
        }
        self.report.before_start += early.len() as u64;
        Ok(false)
    }

    /// Tells the lab where this process listens, when its configured port is 0: the
    /// port the OS chose is known to nobody else (a world that started it waits for this).
    fn say_listening(&mut self) {
        let Some(lab) = self.cfg.lab.filter(|_| self.cfg.listen.port() == 0) else {
            return;
        };
        let control = RunControl {
            command: RunCommand::Listening,
            at: 0.0,
        };
        let bytes = self.out.frame(Packet::RunControl(Header::default(), control));
        // Not there yet is no failure: it is said again.
        let _ = self.socket.send_to(&bytes, lab);
    }

    /// One datagram within `timeout` (s) into `buf`, with its sender; `None` when none came
    /// (or a send of ours was refused, which Linux reports on the next read).
    fn recv_within(&mut self, buf: &mut [u8], timeout: f64) -> Result<Option<(usize, SocketAddr)>, RobotError> {
        self.set_socket_mode(false, Some(Duration::from_secs_f64(timeout)))?;
        match self.socket.recv_from(buf) {
            Ok(r) => Ok(Some(r)),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::ConnectionRefused
                ) =>
            {
                Ok(None)
            }
            Err(e) => Err(self.socket_error(e)),
        }
    }

    /// The socket non-blocking or not, with read timeout `timeout`.
    fn set_socket_mode(&mut self, nonblocking: bool, timeout: Option<Duration>) -> Result<(), RobotError> {
        if self.socket_mode == Some((nonblocking, timeout)) {
            return Ok(());
        }
        self.socket
            .set_nonblocking(nonblocking)
            .and_then(|()| self.socket.set_read_timeout(timeout))
            .map_err(|e| self.socket_error(e))?;
        self.socket_mode = Some((nonblocking, timeout));
        Ok(())
    }

    fn socket_error(&self, source: std::io::Error) -> RobotError {
        RobotError::Io {
            what: self.cfg.listen.to_string(),
            source,
        }
    }

    /// Takes packets until run time `due` (s); the episode's end if the lab sent stop or
    /// reset, or a signal came.
    fn receive_until(&mut self, due: f64) -> Result<Option<EpisodeEnd>, RobotError> {
        let mut buf = [0u8; 2048];
        loop {
            if self.interrupted() {
                return Ok(Some(EpisodeEnd::Over(Ending::Signal)));
            }
            let now = self.now();
            if now >= due {
                return Ok(None);
            }
            // A socket's timeout counts in kernel ticks (4 ms at 250 Hz), so it only waits
            // out the bulk of the period; the last stretch is slept in short, exact steps
            // with the socket drained between them.
            let left = due - now;
            let coarse = left > FINE_WAIT_S;
            let timeout = coarse.then(|| Duration::from_secs_f64((left - FINE_WAIT_S).min(SIGNAL_POLL_S)));
            self.set_socket_mode(!coarse, timeout)?;
            let received = self.socket.recv_from(&mut buf);
            if !coarse
                && received
                    .as_ref()
                    .is_err_and(|e| e.kind() == std::io::ErrorKind::WouldBlock)
            {
                std::thread::sleep(Duration::from_secs_f64(left.min(FINE_STEP_S)));
                continue;
            }
            let (n, from) = match received {
                Ok(r) => r,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => continue,
                // A refused send of ours (no peer listening yet) surfaces here on Linux.
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(self.socket_error(e)),
            };
            let now = self.now();
            let Some(packet) = self.inbox.accept(&buf[..n], from, now) else {
                continue;
            };
            if let Some(end) = self.take(packet, now) {
                return Ok(Some(end));
            }
        }
    }

    /// Acts on an accepted packet; the episode's end for stop or reset.
    fn take(&mut self, packet: Packet, now: f64) -> Option<EpisodeEnd> {
        let me = self.cfg.agent.robot;
        match packet {
            // The freshest frame wins: a pose that an earlier-exposed one overtook is old.
            Packet::CameraPose(h, p)
                if h.sender == LAB
                    && p.robot as usize == me
                    && self.newest_exposure.is_none_or(|e| p.exposed_at > e) =>
            {
                self.newest_exposure = Some(p.exposed_at);
                self.pose = Some((Pose2::new(p.x, p.y, p.psi), p.exposed_at, now - p.sent_at));
                self.last_pose_at = now;
                self.report.poses += 1;
                if self.pose_transit.len() < MAX_LATENESS_SAMPLES {
                    self.pose_transit.push(now - p.sent_at);
                }
            }
            Packet::Broadcast(h, b) if (h.sender as usize) < self.heard.len() && h.sender as usize != me => {
                if let Some(m) = message_of(h.sender as usize, &b) {
                    let slot = &mut self.heard[h.sender as usize];
                    if slot.is_none_or(|old| m.stamp >= old.stamp) {
                        *slot = Some(m);
                        self.report.broadcasts += 1;
                    }
                }
            }
            Packet::RunControl(h, r) if h.sender == LAB => match r.command {
                RunCommand::Stop => return Some(EpisodeEnd::Over(Ending::Stopped)),
                RunCommand::Reset => return Some(EpisodeEnd::Reset),
                // The lab repeats its start while the run goes; the clock is already set.
                // A step outside lockstep is no one's: a wall-clock run keeps its time.
                // Listening is a robot's word, not the lab's.
                RunCommand::Start | RunCommand::Step | RunCommand::Listening => {}
            },
            _ => {}
        }
        None
    }

    /// Back to the start pose and the start of the mission, the wheels stopped and the
    /// episode's log closed; the next episode's log opened, its clock not yet started.
    fn reset(&mut self) -> Result<(), RobotError> {
        self.drive.stop()?;
        // What it sends from now on is numbered in a new epoch, told from the last episode's.
        self.drive.new_episode();
        self.out.next_epoch();
        if let Some(log) = self.log.take() {
            log.finish().map_err(|source| RobotError::Io {
                what: "agents.csv".into(),
                source,
            })?;
        }
        let header = agents_header(self.agent.controller().columns());
        self.log = Some(open_log(
            &episode_dir(&self.out_dir, self.report.episodes + 1),
            &header,
        )?);
        self.agent = Self::fresh_agent(&self.cfg)?;
        self.started = None;
        self.lockstep = None;
        self.heard.iter_mut().for_each(|h| *h = None);
        (self.pose, self.newest_exposure, self.last_pose_at) = (None, None, 0.0);
        self.awaiting_body = None;
        Ok(())
    }

    /// The last tick's round trip, once the body's wheel state says when its command
    /// arrived: a state stamped before the command (answering an earlier one, the
    /// command lost) or a period after it (a later one's) is no answer.
    fn note_round_trip(&mut self) {
        let Some((stamp, pose_transit)) = self.awaiting_body.take() else {
            return;
        };
        let Some(state) = self.drive.state() else { return };
        let command_transit = state.stamp - stamp;
        if (0.0..self.cfg.agent.period).contains(&command_transit) && self.round_trip.len() < MAX_LATENESS_SAMPLES {
            self.round_trip.push(pose_transit + command_transit);
        }
    }

    /// One controller tick at run time `now` (s).
    fn tick(&mut self, now: f64) -> Result<(), RobotError> {
        self.drive.set_run_time(now);
        if now - self.last_pose_at > self.cfg.pose_timeout_s {
            // Blind for too long: stand still until poses return (the twin or the lab PC
            // may be gone); the others keep their distance to where it stands.
            if self.report.pose_timeouts == 0 {
                eprintln!(
                    "robot {}: no camera pose for {:.2} s at t = {now:.2} s: wheels stopped",
                    self.cfg.agent.robot + 1,
                    now - self.last_pose_at
                );
            }
            self.report.pose_timeouts += 1;
            self.drive.stop()?;
            return Ok(());
        }
        self.note_round_trip();
        let camera = self.pose.take();
        let neighbours: Vec<AgentMessage> = self.heard.iter().flatten().copied().collect();
        let out = self.agent.tick(&AgentInput {
            time: now,
            camera: camera.map(|c| c.0),
            neighbours: &neighbours,
            obstacles: &self.obstacles,
            target: None,
        });
        self.report.ticks += 1;
        let bytes = self.out.frame(Packet::Broadcast(
            Header::default(),
            broadcast_of(&out.message, out.record.estimate.psi, out.drive.yaw_rate),
        ));
        for peer in &self.cfg.peers {
            // A peer not up yet is no reason to stop: the broadcast is simply lost.
            let _ = self.socket.send_to(&bytes, peer);
        }
        self.drive.command(&WheelCommand {
            stamp: now,
            wheel_speeds: out.drive.wheel_speeds,
            servo_commands: out.drive.servo_commands,
        })?;
        self.awaiting_body = camera.map(|c| (now, c.2));
        if let Some(log) = self.log.as_mut() {
            write_tick(log, &out.record, camera.map(|c| c.1)).map_err(|source| RobotError::Io {
                what: "agents.csv".into(),
                source,
            })?;
        }
        Ok(())
    }
}
