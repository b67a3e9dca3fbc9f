//! Lockstep: the world on simulated time with the robots outside it. At each tick where
//! robots outside are due, each is sent what it would have received by then (at
//! `dynamic` its true pose and the others' latest broadcasts; at `full` what the network
//! model delivered, sent after every step) and then a step at the tick's run time; the
//! world steps past the tick once every due robot answered with its wheel command stamped
//! so. A run goes as fast as the controllers answer, and two runs of deterministic
//! controllers are alike byte for byte (delay and loss still come from the seeded model).

use super::Bridge;
use crate::runner::agents::Network;
use crate::runner::clock::SimClock;
use crate::runner::external_stats::Ending;
use crate::runner::lab_network::AgentOutbox;
use crate::runner::robot::{Controller, Removed, RobotIndex, TrueState, ticks_at};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use omni_controllers::AgentMessage;
use omni_protocol::agent_wire::broadcast_of;
use omni_protocol::{CameraPose, RunCommand};
use std::time::{Duration, Instant};

/// The longest a tick's answers are waited for at once before the robots' programs are
/// looked at again (whether one exited).
const WATCH_EVERY: Duration = Duration::from_millis(20);

/// How often a robot not yet listening is probed again.
const PROBE_EVERY: Duration = Duration::from_millis(2);

/// What came from outside before the first tick, with its run time (s).
type Early = Vec<(super::Arrival, f64)>;

/// A socket connected to `addr` that hears within [`PROBE_EVERY`] whether it was refused.
fn probe_socket(addr: std::net::SocketAddr) -> std::io::Result<std::net::UdpSocket> {
    let local = if addr.is_ipv4() { "0.0.0.0:0" } else { "[::]:0" };
    let s = std::net::UdpSocket::bind(local)?;
    s.connect(addr)?;
    s.set_read_timeout(Some(PROBE_EVERY))?;
    Ok(s)
}

/// Probes robot `r` at `addr` until its port is open, at most `wait` from `began`: an
/// empty datagram to a port nobody holds is refused at once on this machine (ICMP port
/// unreachable), one that somebody holds is not (it counts it as malformed).
fn probe_until_open(
    r: usize,
    addr: std::net::SocketAddr,
    began: Instant,
    wait: Duration,
    watch: &mut dyn FnMut() -> Option<String>,
) -> Result<(), String> {
    let probe = probe_socket(addr).map_err(|e| format!("probing robot {} at {addr}: {e}", r + 1))?;
    loop {
        let _ = probe.send(&[]);
        let mut buf = [0u8; 1];
        match probe.recv(&mut buf) {
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            _ => return Ok(()),
        }
        if let Some(why) = watch() {
            return Err(why);
        }
        if began.elapsed() > wait {
            return Err(format!(
                "robot {} is not listening at {addr} after {} s (--listen-timeout): start its controller",
                r + 1,
                omni_logs::number_text::short(wait.as_secs_f64())
            ));
        }
        std::thread::sleep(PROBE_EVERY);
    }
}

/// The lockstep's state: the tick asked, who has yet to answer, what they broadcast.
#[derive(Debug)]
pub struct Lockstep {
    /// Run time of the tick asked (s).
    at: f64,
    /// Per robot (from 0): asked and not yet answered.
    awaiting: Vec<bool>,
    /// The broadcasts of this tick's answers, taken into the network once all answered.
    pub(super) heard: Vec<AgentMessage>,
    /// How long one tick's answers are waited for.
    timeout: Duration,
    /// The last tick asked: an update that did not step (bevy's first) asks it not again.
    asked_tick: Option<u64>,
    /// How long the first tick waits for every robot outside to listen.
    listen_wait: Duration,
}

impl Lockstep {
    /// For `robots` robots, waiting `timeout_s` (s) for each tick's answers and
    /// `listen_timeout_s` (s) for the robots to listen before the first.
    pub fn new(robots: usize, timeout_s: f64, listen_timeout_s: f64) -> Self {
        Self {
            at: f64::NAN,
            awaiting: vec![false; robots],
            heard: Vec::new(),
            timeout: Duration::from_secs_f64(timeout_s),
            asked_tick: None,
            listen_wait: Duration::from_secs_f64(listen_timeout_s),
        }
    }

    /// Whether a wheel command of `robot` stamped `stamp` answers the step asked.
    pub(super) fn asks(&self, robot: usize, stamp: f64) -> bool {
        self.awaiting.get(robot) == Some(&true) && stamp == self.at
    }

    /// `robot` answered (or its answer was refused).
    pub(super) fn answered(&mut self, robot: usize) {
        if let Some(a) = self.awaiting.get_mut(robot) {
            *a = false;
        }
    }

    fn waiting_for(&self) -> Option<usize> {
        self.awaiting.iter().position(|&a| a)
    }
}

impl Bridge<'_> {
    /// Steps `app` on simulated time to its end, each tick of a robot outside waiting for
    /// its answer; `watch` says why a robot's program is gone, if it is. A robot that
    /// gives no answer in time or whose program exits ends the run as failed, its logs
    /// kept up to then.
    pub(super) fn run_lockstep(
        &mut self,
        app: &mut App,
        watch: &mut dyn FnMut() -> Option<String>,
    ) -> std::io::Result<()> {
        match self.await_listening(watch)? {
            Ok(early) => early
                .into_iter()
                .for_each(|(a, now)| self.take(app.world_mut(), a, now)),
            Err(why) => {
                eprintln!("error: {why}");
                self.failure = Some(why);
                self.ended_by = Ending::Failed;
                return Ok(());
            }
        }
        loop {
            let clock = *app.world().resource::<SimClock>();
            if clock.tick > clock.end || self.ended_by != Ending::End {
                return Ok(());
            }
            let t = clock.time();
            self.socket.set_simulated_time(t);
            // What came meanwhile: the lab's run control, late packets.
            while let Some((a, now)) = self.socket.receive_one(Instant::now())? {
                self.take(app.world_mut(), a, now);
            }
            if self.ended_by != Ending::End {
                return Ok(());
            }
            let asked = self.lockstep.as_ref().and_then(|l| l.asked_tick) == Some(clock.tick);
            let due = match asked {
                true => Vec::new(),
                false => self.due_outside(app.world_mut(), clock.tick),
            };
            if let Some(l) = self.lockstep.as_mut() {
                l.asked_tick = Some(clock.tick);
            }
            if !due.is_empty() {
                if !self.networked {
                    self.send_ideal_sensing(app.world_mut(), &due, clock.tick, t);
                }
                self.ask(&due, t);
                if let Err(why) = self.await_answers(app.world_mut(), t, watch) {
                    eprintln!("error: {why}");
                    self.failure = Some(why);
                    self.ended_by = Ending::Failed;
                    return Ok(());
                }
            }
            self.note_inside_headings(app.world_mut());
            let mut heard = self
                .lockstep
                .as_mut()
                .map(|l| std::mem::take(&mut l.heard))
                .unwrap_or_default();
            // Up to the next tick of a robot outside in one update (bevy's cost per update
            // is most of a step's); at `dynamic` this tick's broadcasts are heard from the
            // next step, as the twin's own robots' are.
            let next = self.next_due_outside(app.world_mut(), clock.tick).min(clock.end + 1);
            let steps = next.saturating_sub(clock.tick).max(1);
            // Into the network in robot order, whichever answered first.
            heard.sort_by_key(|m| m.robot);
            match self.networked {
                true => app.world_mut().resource_mut::<AgentOutbox>().0.extend(heard),
                false => app.world_mut().resource_mut::<Network>().outside.extend(heard),
            }
            step(app, steps);
            let now = app.world().resource::<SimClock>().time();
            self.send_mail(app.world_mut(), now, steps);
        }
    }

    /// Waits until every robot outside listens, so that its first tick's mail reaches it
    /// whole, and gives back what else came meanwhile: a robot on a port the OS chose
    /// says where it listens ([`RunCommand::Listening`]), one on a known port is probed.
    fn await_listening(&mut self, watch: &mut dyn FnMut() -> Option<String>) -> std::io::Result<Result<Early, String>> {
        let began = Instant::now();
        let wait = self.lockstep.as_ref().map_or(Duration::ZERO, |l| l.listen_wait);
        let mut early = Vec::new();
        let outside: Vec<usize> = (0..self.outside.len()).filter(|&r| self.outside[r].is_some()).collect();
        for r in outside {
            let listening = match self.socket.robot_address(r) {
                None => self.await_word(r, began, wait, watch, &mut early)?,
                Some(addr) => probe_until_open(r, addr, began, wait, watch),
            };
            if let Err(why) = listening {
                return Ok(Err(why));
            }
        }
        Ok(Ok(early))
    }

    /// Takes what arrives until robot `r` said where it listens (the socket learns it),
    /// keeping the rest in `early`; at most `wait` from `began`.
    fn await_word(
        &mut self,
        r: usize,
        began: Instant,
        wait: Duration,
        watch: &mut dyn FnMut() -> Option<String>,
        early: &mut Early,
    ) -> std::io::Result<Result<(), String>> {
        while self.socket.robot_address(r).is_none() {
            if began.elapsed() > wait {
                return Ok(Err(format!(
                    "robot {} did not say where it listens within {} s (--listen-timeout): a program on port 0 sends its lab run control 5 (listening) until the start (docs/protocol.md)",
                    r + 1,
                    omni_logs::number_text::short(wait.as_secs_f64())
                )));
            }
            if let Some(a) = self.socket.receive_one(Instant::now() + WATCH_EVERY)? {
                early.push(a);
            }
            if let Some(why) = watch() {
                return Ok(Err(why));
            }
        }
        Ok(Ok(()))
    }

    /// The robots outside and on the floor (from 0, in order), with their tick schedules.
    fn outside_schedules(&self, world: &mut World) -> Vec<(usize, u64, u64)> {
        let mut robots: Vec<(usize, u64, u64)> = world
            .query_filtered::<(&RobotIndex, &Controller), Without<Removed>>()
            .iter(world)
            .filter(|(i, _)| matches!(self.outside.get(i.0), Some(Some(_))))
            .map(|(i, c)| (i.0, c.every.max(1), c.phase))
            .collect();
        robots.sort_unstable();
        robots
    }

    /// The robots outside, on the floor, whose controllers tick at `tick`.
    fn due_outside(&self, world: &mut World, tick: u64) -> Vec<usize> {
        self.outside_schedules(world)
            .into_iter()
            .filter(|&(_, every, phase)| ticks_at(every, phase, tick))
            .map(|(r, _, _)| r)
            .collect()
    }

    /// The first tick after `tick` at which a robot outside on the floor is due (the
    /// run's end if none).
    fn next_due_outside(&self, world: &mut World, tick: u64) -> u64 {
        let after = tick + 1;
        self.outside_schedules(world)
            .into_iter()
            .map(|(_, every, phase)| match after <= phase {
                true => phase,
                false => phase + (after - phase).div_ceil(every) * every,
            })
            .min()
            .unwrap_or(u64::MAX)
    }

    /// The `dynamic` camera and network for robots outside: its true pose as it ticks and
    /// every other robot's latest broadcast.
    fn send_ideal_sensing(&mut self, world: &mut World, due: &[usize], tick: u64, t: f64) {
        let latest = world.resource::<Network>().latest.clone();
        for &r in due {
            let Some(truth) = world.get::<TrueState>(self.entities[r]).map(|s| s.0) else {
                continue;
            };
            if let Some(Some(o)) = self.outside.get_mut(r) {
                o.stats.poses_sent += 1;
            }
            self.socket.send_pose(CameraPose {
                robot: r as u16,
                frame: tick.min(u32::MAX as u64) as u32,
                exposed_at: t,
                x: truth.x,
                y: truth.y,
                psi: truth.psi,
                sent_at: t,
            });
            for m in latest.iter().filter(|m| m.robot != r) {
                let (heading, yaw) = self.heading[m.robot];
                self.socket.send_broadcast(r, m.robot, broadcast_of(m, heading, yaw));
            }
        }
    }

    /// A step at run time `t` to each of `due`.
    fn ask(&mut self, due: &[usize], t: f64) {
        let Some(l) = self.lockstep.as_mut() else { return };
        l.at = t;
        for &r in due {
            l.awaiting[r] = true;
            self.socket.send_run(r, RunCommand::Step, t);
        }
    }

    /// Takes what arrives until every robot asked answered; why not, if one did not.
    fn await_answers(
        &mut self,
        world: &mut World,
        t: f64,
        watch: &mut dyn FnMut() -> Option<String>,
    ) -> Result<(), String> {
        let began = Instant::now();
        let timeout = self.lockstep.as_ref().map_or(Duration::ZERO, |l| l.timeout);
        loop {
            let Some(robot) = self.lockstep.as_ref().and_then(Lockstep::waiting_for) else {
                return Ok(());
            };
            if began.elapsed() >= timeout {
                return Err(format!(
                    "robot {} gave no wheel command for its tick at t = {t:.3} s within {:.1} s (--tick-timeout): its controller hangs or is not running",
                    robot + 1,
                    timeout.as_secs_f64()
                ));
            }
            let deadline = (Instant::now() + WATCH_EVERY).min(began + timeout);
            match self.socket.receive_one(deadline) {
                Ok(Some((a, now))) => self.take(world, a, now),
                // Quiet for a while: is a program gone? (Not asked per packet.)
                Ok(None) => {
                    if let Some(why) = watch() {
                        return Err(why);
                    }
                }
                Err(e) => return Err(format!("the world's socket: {e}")),
            }
        }
    }
}

/// `steps` world steps in one update.
fn step(app: &mut App, steps: u64) {
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(steps.min(u32::MAX as u64) as u32));
    app.update();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_command_answers_only_the_step_asked_of_its_robot() {
        let mut l = Lockstep::new(3, 1.0, 60.0);
        assert!(!l.asks(1, 0.0), "nothing asked yet");
        l.at = 0.5;
        l.awaiting[1] = true;
        assert!(l.asks(1, 0.5));
        assert!(!l.asks(1, 0.4) && !l.asks(0, 0.5) && !l.asks(7, 0.5));
        assert_eq!(l.waiting_for(), Some(1));
        l.answered(1);
        l.answered(9);
        assert!(!l.asks(1, 0.5));
        assert_eq!(l.waiting_for(), None);
    }
}
