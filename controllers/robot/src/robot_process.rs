//! One robot's process: its unchanged agent ticked on the wall clock at its rate, fed by
//! the camera poses and broadcasts that arrive, driving its body and writing `agents.csv`
//! as the twin does.

use super::drive::{Drive, DriveError};
use super::robot_config::RobotConfig;
use super::wire::{broadcast_of, message_of};
use omni_controllers::{Agent, AgentInput, AgentMessage, Pose2, Vec2};
use omni_logs::agent_log::{AGENTS_HEADER, write_agent};
use omni_logs::csv_writer::CsvWriter;
use omni_logs::quantiles::quantiles;
use omni_protocol::{DropCounts, Header, Inbox, LAB, Packet, RunCommand, WheelCommand, decode, encode};
use serde::Serialize;
use std::net::UdpSocket;
use std::path::Path;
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
}

/// How a run ended for this robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ending {
    /// The lab sent stop.
    Stopped,
    /// The duration asked for passed.
    Duration,
    /// No start came within the wait asked for.
    NeverStarted,
}

/// What a robot process reports at its end (printed as JSON).
#[derive(Clone, Debug, Serialize)]
pub struct RobotReport {
    /// Robot index (from 0).
    pub robot: usize,
    /// How the run ended.
    pub ending: Ending,
    /// Controller ticks done.
    pub ticks: u64,
    /// Ticks skipped because the process was late by more than a period.
    pub missed_ticks: u64,
    /// Ticks at which the wheels were held still for want of a camera pose.
    pub pose_timeouts: u64,
    /// How late ticks came against the schedule (ms): median, p99, max.
    pub tick_lateness_ms: [f64; 3],
    /// A camera pose's travel from the lab PC to this process (ms, its `sent_at` against
    /// this robot's clock, both counted from the start packet): median, p99, p99.5, max.
    pub pose_transit_ms: [f64; 4],
    /// Each tick that took a fresh pose, the round trip camera pose -> this robot ->
    /// wheel command -> body: the pose's transit plus the command's to the body (its
    /// arrival stamp in the body's wheel state; the start's travel, which offsets the
    /// two clocks, cancels in the sum) (ms): median, p99, max. Zeros for a body that
    /// sends no wheel states (servos without feedback). The wait for the tick is the
    /// controller's period, not the link's, and is not in it.
    pub round_trip_ms: [f64; 3],
    /// Camera poses accepted for this robot.
    pub poses: u64,
    /// Broadcasts accepted from the others.
    pub broadcasts: u64,
    /// Packets by what the inbox made of them.
    pub packets: DropCounts,
    /// Packets that arrived before the run started (only start is taken then).
    pub before_start: u64,
}

/// One robot's process.
pub struct RobotProcess {
    cfg: RobotConfig,
    agent: Agent,
    drive: Box<dyn Drive>,
    socket: UdpSocket,
    inbox: Inbox,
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
    /// Run time at which the last pose arrived (s).
    last_pose_at: f64,
    obstacles: Vec<Vec2>,
    seq: u32,
    started: Option<Instant>,
    before_start: u64,
    lateness: Vec<f64>,
    /// Each accepted pose's travel (s).
    pose_transit: Vec<f64>,
    report: RobotReport,
}

/// The last this much of a wait for the next tick (s) is slept in exact steps, not left
/// to the socket's coarse timeout.
const FINE_WAIT_S: f64 = 0.012;

/// The step of that last stretch (s): how late a packet in it may be taken.
const FINE_STEP_S: f64 = 0.0002;

/// The most tick lateness samples kept (28 h at 10 Hz); later ticks are not sampled.
const MAX_LATENESS_SAMPLES: usize = 1_000_000;

impl RobotProcess {
    /// The process of `cfg` driving `drive`, its `agents.csv` in `out_dir`.
    pub fn new(cfg: RobotConfig, drive: Box<dyn Drive>, out_dir: &Path) -> Result<Self, RobotError> {
        let io = |what: String| move |source| RobotError::Io { what, source };
        let start = Pose2::new(cfg.start[0], cfg.start[1], cfg.start[2]);
        let agent = Agent::new(cfg.agent.clone(), start, 0.0).map_err(|e| RobotError::Agent(e.to_string()))?;
        let socket = UdpSocket::bind(cfg.listen).map_err(io(cfg.listen.to_string()))?;
        std::fs::create_dir_all(out_dir).map_err(io(out_dir.display().to_string()))?;
        let path = out_dir.join("agents.csv");
        let log = CsvWriter::create(&path, AGENTS_HEADER).map_err(io(path.display().to_string()))?;
        let inbox = Inbox::new(cfg.inbox_limits());
        Ok(Self {
            heard: vec![None; cfg.robots as usize],
            obstacles: cfg.obstacles.iter().map(|o| Vec2::new(o[0], o[1])).collect(),
            report: RobotReport {
                robot: cfg.agent.robot,
                ending: Ending::NeverStarted,
                ticks: 0,
                missed_ticks: 0,
                pose_timeouts: 0,
                tick_lateness_ms: [0.0; 3],
                pose_transit_ms: [0.0; 4],
                round_trip_ms: [0.0; 3],
                poses: 0,
                broadcasts: 0,
                packets: DropCounts::default(),
                before_start: 0,
            },
            cfg,
            agent,
            drive,
            socket,
            inbox,
            log: Some(log),
            pose: None,
            awaiting_body: None,
            round_trip: Vec::new(),
            newest_exposure: None,
            last_pose_at: 0.0,
            seq: 0,
            started: None,
            before_start: 0,
            lateness: Vec::new(),
            pose_transit: Vec::new(),
        })
    }

    /// The address it listens on (its configured one, the port chosen when that was 0).
    pub fn local_addr(&self) -> std::net::SocketAddr {
        self.socket.local_addr().expect("a bound socket has an address")
    }

    /// Waits up to `start_wait` (s) for the lab's start, then ticks until the lab sends
    /// stop or `duration` (s of run time) passes; the wheels are stopped and the log
    /// closed whatever happens.
    pub fn run(mut self, start_wait: f64, duration: Option<f64>) -> Result<RobotReport, RobotError> {
        let result = self.run_inner(start_wait, duration);
        let stopped = self.drive.stop();
        let closed = self.log.take().map(|l| l.finish());
        result?;
        stopped?;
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
        (self.report.packets, self.report.before_start) = (self.inbox.counts, self.before_start);
        Ok(self.report)
    }

    fn run_inner(&mut self, start_wait: f64, duration: Option<f64>) -> Result<(), RobotError> {
        if !self.wait_for_start(start_wait)? {
            return Ok(());
        }
        let period = self.cfg.agent.period;
        let mut k: u64 = 0;
        loop {
            let due = k as f64 * period;
            if duration.is_some_and(|d| due > d + 1e-9) {
                self.report.ending = Ending::Duration;
                return Ok(());
            }
            if self.receive_until(due)? {
                self.report.ending = Ending::Stopped;
                return Ok(());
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

    /// Run time now (s).
    fn now(&self) -> f64 {
        self.started.map_or(0.0, |s| s.elapsed().as_secs_f64())
    }

    /// Takes packets until the lab's start (true) or `wait` s pass (false).
    fn wait_for_start(&mut self, wait: f64) -> Result<bool, RobotError> {
        let begun = Instant::now();
        let mut buf = [0u8; 2048];
        while begun.elapsed().as_secs_f64() < wait {
            let left = Duration::from_secs_f64((wait - begun.elapsed().as_secs_f64()).clamp(1e-3, 0.1));
            self.socket
                .set_read_timeout(Some(left))
                .map_err(|e| self.socket_error(e))?;
            let Ok(n) = self.socket.recv(&mut buf) else { continue };
            match decode(&buf[..n]) {
                Ok(Packet::RunControl(h, r))
                    if h.run == self.cfg.run && h.sender == LAB && r.command == RunCommand::Start =>
                {
                    // Run time starts when the lab's did: a robot started late joins at `at`.
                    self.started = Some(r.epoch(Instant::now()));
                    self.last_pose_at = self.now();
                    return Ok(true);
                }
                _ => self.before_start += 1,
            }
        }
        Ok(false)
    }

    fn socket_error(&self, source: std::io::Error) -> RobotError {
        RobotError::Io {
            what: self.cfg.listen.to_string(),
            source,
        }
    }

    /// Takes packets until run time `due` (s); true when the lab sent stop.
    fn receive_until(&mut self, due: f64) -> Result<bool, RobotError> {
        let mut buf = [0u8; 2048];
        loop {
            let now = self.now();
            if now >= due {
                return Ok(false);
            }
            // A socket's timeout counts in kernel ticks (4 ms at 250 Hz), so it only waits
            // out the bulk of the period; the last stretch is slept in short, exact steps
            // with the socket drained between them.
            let left = due - now;
            let coarse = left > FINE_WAIT_S;
            let timeout = coarse.then(|| Duration::from_secs_f64(left - FINE_WAIT_S));
            self.socket
                .set_nonblocking(!coarse)
                .and_then(|()| self.socket.set_read_timeout(timeout))
                .map_err(|e| self.socket_error(e))?;
            let received = self.socket.recv(&mut buf);
            if !coarse
                && received
                    .as_ref()
                    .is_err_and(|e| e.kind() == std::io::ErrorKind::WouldBlock)
            {
                std::thread::sleep(Duration::from_secs_f64(left.min(FINE_STEP_S)));
                continue;
            }
            let n = match received {
                Ok(n) => n,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => continue,
                // A refused send of ours (no peer listening yet) surfaces here on Linux.
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(self.socket_error(e)),
            };
            let now = self.now();
            let Some(packet) = self.inbox.accept(&buf[..n], now) else {
                continue;
            };
            if self.take(packet, now) {
                return Ok(true);
            }
        }
    }

    /// Acts on an accepted packet; true for stop.
    fn take(&mut self, packet: Packet, now: f64) -> bool {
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
                RunCommand::Stop => return true,
                RunCommand::Reset => self.reset(),
                RunCommand::Start => {}
            },
            _ => {}
        }
        false
    }

    /// Back to the start pose and the start of the mission, run time from zero.
    fn reset(&mut self) {
        let start = Pose2::new(self.cfg.start[0], self.cfg.start[1], self.cfg.start[2]);
        if let Ok(agent) = Agent::new(self.cfg.agent.clone(), start, 0.0) {
            self.agent = agent;
        }
        self.started = Some(Instant::now());
        self.heard.iter_mut().for_each(|h| *h = None);
        (self.pose, self.newest_exposure, self.last_pose_at) = (None, None, 0.0);
        self.awaiting_body = None;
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
        self.seq = self.seq.wrapping_add(1);
        let header = Header {
            run: self.cfg.run,
            sender: self.cfg.agent.robot as u16,
            seq: self.seq,
        };
        let bytes = encode(&Packet::Broadcast(
            header,
            broadcast_of(&out.message, out.record.estimate.psi, out.yaw_rate),
        ));
        for peer in &self.cfg.peers {
            // A peer not up yet is no reason to stop: the broadcast is simply lost.
            let _ = self.socket.send_to(&bytes, peer);
        }
        self.drive.command(&WheelCommand {
            stamp: now,
            wheel_speeds: out.wheel_speeds,
            servo_commands: out.servo_commands,
        })?;
        self.awaiting_body = camera.map(|c| (now, c.2));
        if let Some(log) = self.log.as_mut() {
            write_agent(log, &out.record, camera.map(|c| c.1)).map_err(|source| RobotError::Io {
                what: "agents.csv".into(),
                source,
            })?;
        }
        Ok(())
    }
}
