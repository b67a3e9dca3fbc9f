//! The twin's one UDP socket toward the robots outside it: what arrives (wheel commands,
//! broadcasts, a lab PC's poses, an operator's run control) passes an [`Inbox`], on a
//! thread of its own on the wall clock or in the caller in lockstep; what leaves (camera poses, relayed broadcasts, run control, wheel
//! states) is framed here in the lab's name, tagged under its key. The socket lives
//! across episodes: each episode is a new epoch of what it sends.

use omni_protocol::{
    Broadcast, CameraPose, DropCounts, Header, Inbox, InboxLimits, LAB, LabKey, Outgoing, Packet, RunCommand,
    RunControl, SourceRule, WheelCommand, WheelState,
};
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What came in from a robot outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Arrival {
    /// Robot `robot`'s controller commands its body (the twin's), from `from`.
    Command {
        /// Robot (from 0).
        robot: usize,
        /// The command.
        command: WheelCommand,
        /// Where it came from: its wheel state goes back there.
        from: SocketAddr,
    },
    /// Robot `robot` broadcasts to the others, through the twin's network model.
    Broadcast {
        /// Robot (from 0).
        robot: usize,
        /// The broadcast.
        broadcast: Broadcast,
    },
    /// The lab PC's pose of a robot (an `omnitwin lab` outside the twin).
    Pose {
        /// The pose, with its exposure time in run time.
        pose: CameraPose,
    },
    /// Run control from the lab (an operator, or the world for a lab PC).
    Run {
        /// Start, stop or reset.
        control: RunControl,
    },
    /// Robot `robot`'s program is up at `from` (its configured port was 0): the socket
    /// learns its address from it and hands it to no caller.
    Listening {
        /// Robot (from 0).
        robot: usize,
        /// Where it listens.
        from: SocketAddr,
    },
    /// Robot `robot`'s wheel command, authentic but with speeds no wheel can take (not
    /// finite, out of range): refused, and counted by the inbox.
    Refused {
        /// Robot (from 0).
        robot: usize,
    },
}

/// The socket, the robots' addresses, and who receives.
#[derive(Debug)]
pub struct WorldSocket {
    socket: UdpSocket,
    /// Where each robot of the scene listens (from 0).
    robots: Vec<SocketAddr>,
    out: Outgoing,
    receiving: Receiving,
    clock: Arc<Mutex<RunClock>>,
    /// The robots' words that they listen, taken: not the run's packets.
    words: u64,
}

/// Who takes what arrives.
#[derive(Debug)]
enum Receiving {
    /// A thread of its own, timing each arrival as it comes (the wall clock).
    Thread {
        /// What the thread accepted, with its arrival's run time and the episode it came in.
        arrivals: mpsc::Receiver<(Arrival, f64, u32)>,
        /// Arrivals of an episode before this one, taken from the queue after it ended.
        late_arrivals: u64,
        counts: Arc<Mutex<DropCounts>>,
        failure: Arc<Mutex<Option<io::Error>>>,
        stop: Arc<AtomicBool>,
        receiver: Option<JoinHandle<()>>,
    },
    /// The caller, as it waits (lockstep: no arrival is timed on the wall clock, and a
    /// thread between the socket and the world would cost a wake-up per packet).
    Caller {
        inbox: Box<Inbox>,
        /// The episode the inbox's robot epochs are of.
        episode: u32,
    },
}

/// Where a [`WorldSocket`] takes what arrives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReceiveOn {
    /// A thread of its own (with `spare_first_core`, off the first core, which the
    /// world's stepping takes: `super::cpu_share`).
    Thread {
        /// Keep the thread off the first core.
        spare_first_core: bool,
    },
    /// The caller's thread, in [`WorldSocket::receive_one`].
    Caller,
}

/// The run's clock as the receiving side reads it: its zero, and the episode (a new one
/// ends the robots' epochs in the inbox).
#[derive(Clone, Copy, Debug)]
struct RunClock {
    zero: Instant,
    episode: u32,
    /// In lockstep, the simulated run time (s) that arrivals are timed at.
    simulated: Option<f64>,
}

impl RunClock {
    /// The run time (s) of an arrival now.
    fn now(&self) -> f64 {
        self.simulated.unwrap_or_else(|| self.zero.elapsed().as_secs_f64())
    }
}

/// How often the receiving thread looks whether it should stop.
const POLL: Duration = Duration::from_millis(50);

impl WorldSocket {
    /// Binds `listen` for a run of `limits.run` whose robots listen at `robots`, of the
    /// lab whose key is `key`, taking each sender's packets only from where `sources`
    /// say; run time counts from `epoch`. On [`ReceiveOn::Thread`] a thread of its own
    /// takes what arrives, so that a packet's arrival is timed when it comes even while
    /// the world is busy stepping.
    pub fn bind(
        listen: SocketAddr,
        robots: Vec<SocketAddr>,
        (limits, key, sources): (InboxLimits, LabKey, Vec<SourceRule>),
        epoch: Instant,
        on: ReceiveOn,
    ) -> io::Result<Self> {
        let socket = UdpSocket::bind(listen)?;
        let clock = Arc::new(Mutex::new(RunClock {
            zero: epoch,
            episode: 1,
            simulated: None,
        }));
        let inbox = Inbox::new(limits, key.clone()).with_sources(sources);
        let receiving = match on {
            ReceiveOn::Caller => {
                socket.set_nonblocking(true)?;
                Receiving::Caller {
                    inbox: Box::new(inbox),
                    episode: 1,
                }
            }
            ReceiveOn::Thread { spare_first_core } => {
                let incoming = socket.try_clone()?;
                incoming.set_read_timeout(Some(POLL))?;
                let (send, arrivals) = mpsc::channel();
                let counts = Arc::new(Mutex::new(DropCounts::default()));
                let failure = Arc::new(Mutex::new(None));
                let stop = Arc::new(AtomicBool::new(false));
                let shared = (counts.clone(), failure.clone(), stop.clone(), clock.clone());
                let receiver = std::thread::Builder::new().name("lab-socket".into()).spawn(move || {
                    if spare_first_core {
                        super::cpu_share::keep_off_the_first_core();
                    }
                    receive(incoming, inbox, send, shared)
                })?;
                Receiving::Thread {
                    arrivals,
                    late_arrivals: 0,
                    counts,
                    failure,
                    stop,
                    receiver: Some(receiver),
                }
            }
        };
        Ok(Self {
            socket,
            robots,
            out: Outgoing::new(limits.run, LAB, key),
            receiving,
            clock,
            words: 0,
        })
    }

    /// The address it is bound to.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Run time counts from `epoch` from now on (a run held for its start, or a lab PC
    /// that joins a run already going): arrivals are timed and checked for sanity
    /// against it.
    pub fn restart_clock(&self, epoch: Instant) {
        self.clock.lock().expect("the receiving thread does not panic").zero = epoch;
    }

    /// Lockstep: arrivals are timed at simulated run time `t` (s) from now on, until the
    /// next call; the wall clock no longer counts.
    pub fn set_simulated_time(&self, t: f64) {
        self.clock
            .lock()
            .expect("the receiving thread does not panic")
            .simulated = Some(t);
    }

    /// A new episode: what the socket sends from now on is of a new epoch, which the
    /// robots take as the lab's after the old one's; what the robots sent in the last one
    /// is refused as of an old epoch (they number anew from their reset); run time counts
    /// from `epoch`.
    pub fn new_episode(&mut self, epoch: Instant) {
        self.out.next_epoch();
        let mut clock = self.clock.lock().expect("the receiving thread does not panic");
        clock.zero = epoch;
        clock.episode += 1;
    }

    /// Packets by what the inbox made of them; the robots' words that they listen are
    /// not counted (how many a robot says before the run depends on how soon the others
    /// are up, and two lockstep runs would differ by it).
    pub fn counts(&self) -> DropCounts {
        let mut c = self.all_counts();
        c.accepted = c.accepted.saturating_sub(self.words);
        c
    }

    fn all_counts(&self) -> DropCounts {
        match &self.receiving {
            Receiving::Caller { inbox, .. } => inbox.counts,
            Receiving::Thread {
                counts, late_arrivals, ..
            } => {
                let mut c = *counts.lock().expect("the receiving thread does not panic");
                // Accepted by the inbox, then found to be of an ended episode.
                c.accepted -= late_arrivals;
                c.old_epoch += late_arrivals;
                c
            }
        }
    }

    /// Hands each wheel command and broadcast accepted until `deadline` to `take`, with
    /// the run time it arrived at (s).
    pub fn receive_until(&mut self, deadline: Instant, mut take: impl FnMut(Arrival, f64)) -> io::Result<()> {
        while let Some((a, at)) = self.receive_one(deadline)? {
            take(a, at);
        }
        Ok(())
    }

    /// The next arrival of this episode, with the run time it arrived at (s), as soon as
    /// it comes; `None` once `deadline` passed without one. A robot's word that it
    /// listens is taken here: the robot's address, if it was not known, is where it came
    /// from.
    pub fn receive_one(&mut self, deadline: Instant) -> io::Result<Option<(Arrival, f64)>> {
        loop {
            match self.next_arrival(deadline)? {
                Some((Arrival::Listening { robot, from }, _)) => {
                    self.words += 1;
                    self.learn(robot, from);
                }
                other => return Ok(other),
            }
        }
    }

    /// Robot `robot` listens at `from`, if where it listens was not known (port 0): the
    /// first word stands, so that nothing later moves a robot's packets elsewhere.
    fn learn(&mut self, robot: usize, from: SocketAddr) {
        if let Some(a) = self.robots.get_mut(robot)
            && a.port() == 0
        {
            *a = from;
        }
    }

    fn next_arrival(&mut self, deadline: Instant) -> io::Result<Option<(Arrival, f64)>> {
        let episode_now = self.clock.lock().expect("no panic").episode;
        match &mut self.receiving {
            Receiving::Thread {
                arrivals,
                late_arrivals,
                failure,
                ..
            } => loop {
                let left = deadline.saturating_duration_since(Instant::now());
                match arrivals.recv_timeout(left) {
                    Ok((a, at, episode)) if episode == episode_now => return Ok(Some((a, at))),
                    Ok(_) => *late_arrivals += 1,
                    Err(mpsc::RecvTimeoutError::Timeout) => return Ok(None),
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        let e = failure.lock().expect("no panic").take();
                        return Err(e.unwrap_or_else(|| io::Error::other("the receiving thread stopped")));
                    }
                }
            },
            Receiving::Caller { inbox, episode } => {
                if *episode != episode_now {
                    *episode = episode_now;
                    inbox.end_robot_epochs();
                }
                let mut buf = [0u8; 2048];
                loop {
                    // What is queued first; then a wait on the socket up to the deadline.
                    let (n, from) = match self.socket.recv_from(&mut buf) {
                        Ok(r) => r,
                        Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                            let left = deadline.saturating_duration_since(Instant::now());
                            if left.is_zero() || !readable_within(&self.socket, left)? {
                                return Ok(None);
                            }
                            continue;
                        }
                        Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => continue,
                        Err(e) => return Err(e),
                    };
                    let now = self.clock.lock().expect("no panic").now();
                    if let Some(a) = arrival_of(inbox, &buf[..n], from, now) {
                        return Ok(Some((a, now)));
                    }
                }
            }
        }
    }

    fn send(&self, bytes: &[u8], to: SocketAddr) {
        // A robot not up (yet, or any more) is no reason to stop the world.
        let _ = self.socket.send_to(bytes, to);
    }

    /// The lab PC's pose of robot `pose.robot`, to it.
    pub fn send_pose(&mut self, pose: CameraPose) {
        let Some(to) = self.robot_address(pose.robot as usize) else {
            return;
        };
        let bytes = self.out.frame(Packet::CameraPose(Header::default(), pose));
        self.send(&bytes, to);
    }

    /// Robot `sender`'s broadcast `b`, relayed to robot `to` in the sender's name. Its
    /// sequence number is the broadcast's stamp in tenths of a millisecond: it grows with
    /// the sender's ticks (as receivers' windows expect) and repeats for a repeated
    /// broadcast.
    pub fn send_broadcast(&mut self, to: usize, sender: usize, b: Broadcast) {
        let Some(addr) = self.robot_address(to) else { return };
        let seq = (b.stamp.max(0.0) * 1e4) as u32;
        let bytes = self
            .out
            .frame_as(sender as u16, seq, Packet::Broadcast(Header::default(), b));
        self.send(&bytes, addr);
    }

    /// Where robot `robot` (from 0) listens; `None` while it is not known (its port was
    /// left to the OS and it has not said which yet): nothing is framed or sent to it.
    pub fn robot_address(&self, robot: usize) -> Option<SocketAddr> {
        self.robots.get(robot).copied().filter(|a| a.port() != 0)
    }

    /// Run control `command` at run time `at` (s), to robot `to`.
    pub fn send_run(&mut self, to: usize, command: RunCommand, at: f64) {
        let Some(addr) = self.robot_address(to) else { return };
        self.send_run_to(&[addr], command, at, 1);
    }

    /// Run control `command` at run time `at` (s) to each of `to` (robots, a lab PC),
    /// `repeats` times with one sequence number: UDP may lose one, the receiver acts once.
    pub fn send_run_to(&mut self, to: &[SocketAddr], command: RunCommand, at: f64, repeats: usize) {
        let bytes = self
            .out
            .frame(Packet::RunControl(Header::default(), RunControl { command, at }));
        for _ in 0..repeats {
            to.iter().for_each(|&a| self.send(&bytes, a));
        }
    }

    /// What the wheels of a body did, back to its controller at `to`.
    pub fn send_wheel_state(&mut self, to: SocketAddr, state: WheelState) {
        let bytes = self.out.frame(Packet::WheelState(Header::default(), state));
        self.send(&bytes, to);
    }
}

impl Drop for WorldSocket {
    fn drop(&mut self) {
        if let Receiving::Thread { stop, receiver, .. } = &mut self.receiving {
            stop.store(true, Ordering::Relaxed);
            // Woken now rather than at its next poll: a datagram to itself.
            if let Ok(mut me) = self.socket.local_addr() {
                if me.ip().is_unspecified() {
                    me.set_ip(match me {
                        SocketAddr::V4(_) => std::net::Ipv4Addr::LOCALHOST.into(),
                        SocketAddr::V6(_) => std::net::Ipv6Addr::LOCALHOST.into(),
                    });
                }
                let _ = self.socket.send_to(&[], me);
            }
            if let Some(r) = receiver.take() {
                let _ = r.join();
            }
        }
    }
}

/// Whether `socket` has a datagram within `wait` (rounded up to a millisecond).
fn readable_within(socket: &UdpSocket, wait: Duration) -> io::Result<bool> {
    use std::os::fd::AsRawFd;
    let mut fd = libc::pollfd {
        fd: socket.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = wait.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    // SAFETY: one valid pollfd for the call's duration; poll only writes its revents.
    let n = unsafe { libc::poll(&mut fd, 1, ms) };
    match n {
        n if n > 0 => Ok(true),
        0 => Ok(false),
        _ => {
            let e = io::Error::last_os_error();
            match e.kind() {
                io::ErrorKind::Interrupted => Ok(true),
                _ => Err(e),
            }
        }
    }
}

/// What the receiving thread shares with the socket: the inbox's counts, why it stopped,
/// whether to stop, the run's clock.
type Shared = (
    Arc<Mutex<DropCounts>>,
    Arc<Mutex<Option<io::Error>>>,
    Arc<AtomicBool>,
    Arc<Mutex<RunClock>>,
);

/// The receiving thread: every datagram through the inbox, timed on arrival; the
/// accepted wheel commands, broadcasts, poses and run control to the world.
fn receive(
    socket: UdpSocket,
    mut inbox: Inbox,
    to_world: mpsc::Sender<(Arrival, f64, u32)>,
    (counts, failure, stop, clock): Shared,
) {
    let mut buf = [0u8; 2048];
    let mut episode = 1;
    while !stop.load(Ordering::Relaxed) {
        let (n, from) = match socket.recv_from(&mut buf) {
            Ok(r) => r,
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => continue,
            // A send to a robot not listening (yet, or any more) surfaces here on Linux.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => continue,
            Err(e) => {
                *failure.lock().expect("no panic") = Some(e);
                return;
            }
        };
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let now_clock = *clock.lock().expect("no panic");
        if now_clock.episode != episode {
            episode = now_clock.episode;
            inbox.end_robot_epochs();
        }
        let now = now_clock.now();
        let arrival = arrival_of(&mut inbox, &buf[..n], from, now);
        *counts.lock().expect("no panic") = inbox.counts;
        if let Some(a) = arrival
            && to_world.send((a, now, episode)).is_err()
        {
            return;
        }
    }
}

/// What the world makes of `datagram` from `from` at run time `now` (s), through `inbox`
/// (which counts whatever it drops).
fn arrival_of(inbox: &mut Inbox, datagram: &[u8], from: SocketAddr, now: f64) -> Option<Arrival> {
    match inbox.accept(datagram, from, now) {
        Some(Packet::WheelCommand(h, command)) if h.sender != LAB => Some(Arrival::Command {
            robot: h.sender as usize,
            command,
            from,
        }),
        Some(Packet::Broadcast(h, broadcast)) if h.sender != LAB => Some(Arrival::Broadcast {
            robot: h.sender as usize,
            broadcast,
        }),
        Some(Packet::CameraPose(h, pose)) if h.sender == LAB => Some(Arrival::Pose { pose }),
        Some(Packet::RunControl(h, control)) if h.sender == LAB => Some(Arrival::Run { control }),
        Some(Packet::RunControl(h, control)) if control.command == RunCommand::Listening => Some(Arrival::Listening {
            robot: h.sender as usize,
            from,
        }),
        // Nothing else is for the world: wheel states come from it, and only the lab
        // sends poses and run control.
        Some(_) => {
            inbox.counts.unknown_robot += 1;
            None
        }
        None => match inbox.take_refused() {
            Some((sender, omni_protocol::Kind::WheelCommand)) if sender != LAB => {
                Some(Arrival::Refused { robot: sender as usize })
            }
            _ => None,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use omni_protocol::{Origin, ValueRanges};

    const RUN: u32 = 7;

    fn key() -> LabKey {
        LabKey::new([7; 32])
    }

    /// A world of two robots on ports of the OS's choice, each taken from loopback only.
    fn world() -> WorldSocket {
        let limits = InboxLimits {
            run: RUN,
            robots: 2,
            max_age_s: 5.0,
            max_ahead_s: 0.5,
            ranges: ValueRanges::LOOSE,
        };
        let here = SocketAddr::from(([127, 0, 0, 1], 0));
        let sources = (0..2)
            .map(|k| SourceRule {
                sender: k,
                kinds: Vec::new(),
                from: vec![Origin::Host(here.ip())],
            })
            .collect();
        WorldSocket::bind(
            here,
            vec![here; 2],
            (limits, key(), sources),
            Instant::now(),
            ReceiveOn::Caller,
        )
        .unwrap()
    }

    fn listening(out: &mut Outgoing) -> Vec<u8> {
        let control = RunControl {
            command: RunCommand::Listening,
            at: 0.0,
        };
        out.frame(Packet::RunControl(Header::default(), control))
    }

    fn soon() -> Instant {
        Instant::now() + Duration::from_millis(200)
    }

    #[test]
    fn a_robot_s_address_is_learned_from_its_word_once_and_never_from_a_stranger() {
        let mut w = world();
        let at = w.local_addr().unwrap();
        assert_eq!(w.robot_address(1), None, "not known before its word");
        let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
        // A stranger's word (another key) teaches nothing.
        let mut stranger = Outgoing::new(RUN, 1, LabKey::new([9; 32]));
        robot.send_to(&listening(&mut stranger), at).unwrap();
        assert_eq!(w.receive_one(soon()).unwrap(), None);
        assert_eq!((w.robot_address(1), w.counts().unauthenticated), (None, 1));
        let mut own = Outgoing::new(RUN, 1, key());
        robot.send_to(&listening(&mut own), at).unwrap();
        assert_eq!(
            w.receive_one(soon()).unwrap(),
            None,
            "taken by the socket, not handed on"
        );
        assert_eq!(w.robot_address(1), Some(robot.local_addr().unwrap()));
        assert_eq!(w.robot_address(0), None);
        // A second word from elsewhere does not move it.
        let other = UdpSocket::bind("127.0.0.1:0").unwrap();
        other.send_to(&listening(&mut own), at).unwrap();
        assert_eq!(w.receive_one(soon()).unwrap(), None);
        assert_eq!(w.robot_address(1), Some(robot.local_addr().unwrap()));
        assert_eq!(w.counts().accepted, 0, "the words are not the run's packets");
        // What the world sends now reaches it.
        w.send_run(1, RunCommand::Start, 0.0);
        let mut buf = [0u8; 256];
        robot.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let n = robot.recv(&mut buf).unwrap();
        assert!(matches!(
            omni_protocol::decode(&buf[..n], &key()),
            Ok(Packet::RunControl(
                _,
                RunControl {
                    command: RunCommand::Start,
                    ..
                }
            ))
        ));
    }
}
