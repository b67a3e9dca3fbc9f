//! The messages of the lab, as plain values (units: m, rad, s of run time, rad/s).

/// Sender id of the lab PC (and of the twin's world when it plays the lab PC or a body).
pub const LAB: u16 = 0xFFFF;

/// What a packet carries; its code is the header's byte 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The lab PC's pose of one robot ([`CameraPose`]).
    CameraPose = 1,
    /// A robot's broadcast to the others ([`Broadcast`]).
    Broadcast = 2,
    /// A robot's controller to its body ([`WheelCommand`]).
    WheelCommand = 3,
    /// A robot's body to its controller ([`WheelState`]).
    WheelState = 4,
    /// Start, stop or reset of a run ([`RunControl`]).
    RunControl = 5,
}

impl Kind {
    /// The kind of code `code`, if there is one.
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            1 => Self::CameraPose,
            2 => Self::Broadcast,
            3 => Self::WheelCommand,
            4 => Self::WheelState,
            5 => Self::RunControl,
            _ => return None,
        })
    }

    /// Every kind, in code order.
    pub const ALL: [Self; 5] = [
        Self::CameraPose,
        Self::Broadcast,
        Self::WheelCommand,
        Self::WheelState,
        Self::RunControl,
    ];

    /// Its body's size (bytes), fixed per kind.
    pub fn body_len(self) -> usize {
        match self {
            Self::CameraPose => 48,
            Self::Broadcast => 80,
            Self::WheelCommand | Self::WheelState => 56,
            Self::RunControl => 16,
        }
    }
}

/// The header every packet starts with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Header {
    /// The run it belongs to: a process drops packets of any other run.
    pub run: u32,
    /// Robot index of the sender (from 0), or [`LAB`].
    pub sender: u16,
    /// The sender's sequence epoch: a new one (larger) starts its counters afresh, as a
    /// process does when it starts and the world at each episode (unix seconds).
    pub epoch: u32,
    /// The sender's packet counter for this kind within its epoch (wrapping);
    /// duplicates repeat it.
    pub seq: u32,
}

/// The lab PC's pose of robot `robot` from frame `frame`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// Receiver (robot index from 0).
    pub robot: u16,
    /// Camera frame number.
    pub frame: u32,
    /// When the frame was exposed (s of run time, the lab PC's clock).
    pub exposed_at: f64,
    /// Position (m) and heading (rad) in the floor frame.
    pub x: f64,
    /// See `x`.
    pub y: f64,
    /// See `x`.
    pub psi: f64,
    /// When the lab PC sent it (s of run time).
    pub sent_at: f64,
}

/// The mission part of the leader's broadcast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionFields {
    /// Mission state code (`omni_controllers::mission::MissionState`, in its order from 0).
    pub state: u8,
    /// Formation shape in use (index).
    pub formation: u16,
    /// The mission velocity `v(t)` (m/s, world frame).
    pub velocity: [f64; 2],
}

/// A robot's broadcast: its estimate and commanded velocity at `stamp`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Broadcast {
    /// The sender's run time of the estimate (s).
    pub stamp: f64,
    /// Estimated position (m).
    pub position: [f64; 2],
    /// Estimated heading (rad).
    pub heading: f64,
    /// Commanded velocity (m/s, world frame).
    pub velocity: [f64; 2],
    /// Commanded yaw rate (rad/s).
    pub yaw_rate: f64,
    /// The mission state and `v(t)`, from the leader only.
    pub mission: Option<MissionFields>,
}

/// A robot's controller to its body: the wheels' shaft speeds and the servo commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelCommand {
    /// When it was computed (s of the robot's run time).
    pub stamp: f64,
    /// Shaft speeds (rad/s), wheel 1 to 3.
    pub wheel_speeds: [f64; 3],
    /// The same as servo commands (the servo curve's units).
    pub servo_commands: [f64; 3],
}

/// A robot's body to its controller: what the wheels did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelState {
    /// When it was measured (s of the body's run time).
    pub stamp: f64,
    /// Measured shaft speeds (rad/s).
    pub shaft_speeds: [f64; 3],
    /// Wheel angles since the run started (rad).
    pub angles: [f64; 3],
}

/// What a [`RunControl`] asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunCommand {
    /// Start (or join) the run: it was sent at run time `at`, so that a robot started
    /// late takes the run time of those already going.
    Start = 1,
    /// Stop: wheels to zero, logs closed.
    Stop = 2,
    /// Back to the start pose and the start of the mission.
    Reset = 3,
    /// Lockstep: tick now, at run time `at`, on the world's simulated clock, and answer
    /// with the wheel command stamped `at` (after the tick's broadcast). The first one
    /// starts a run in lockstep; a robot's clock then moves only with them.
    Step = 4,
    /// From a robot to its lab: its program is up and takes packets at the address this
    /// came from. A robot whose configured port is 0 (the OS's choice) sends it until the
    /// run starts, so that a world that started it learns where it listens.
    Listening = 5,
}

/// Start, stop or reset of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunControl {
    /// What to do.
    pub command: RunCommand,
    /// The sender's run time when it was sent (s).
    pub at: f64,
}

impl RunControl {
    /// The sender's run time 0, for a start heard at `heard`: `at` earlier (clamped to
    /// [0, 10^6] s, so a hostile `at` cannot move the clock before the machine's boot).
    /// A process that takes it counts run time as the lab does, however late it joined.
    pub fn run_time_zero(&self, heard: std::time::Instant) -> std::time::Instant {
        heard
            .checked_sub(std::time::Duration::from_secs_f64(self.at.clamp(0.0, 1e6)))
            .unwrap_or(heard)
    }
}

/// One packet: its header and its message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Packet {
    /// See [`CameraPose`].
    CameraPose(Header, CameraPose),
    /// See [`Broadcast`].
    Broadcast(Header, Broadcast),
    /// See [`WheelCommand`].
    WheelCommand(Header, WheelCommand),
    /// See [`WheelState`].
    WheelState(Header, WheelState),
    /// See [`RunControl`].
    RunControl(Header, RunControl),
}

impl Packet {
    /// Its header.
    pub fn header(&self) -> &Header {
        match self {
            Self::CameraPose(h, _)
            | Self::Broadcast(h, _)
            | Self::WheelCommand(h, _)
            | Self::WheelState(h, _)
            | Self::RunControl(h, _) => h,
        }
    }

    /// The same message under header `h`.
    pub fn with_header(self, h: Header) -> Self {
        match self {
            Self::CameraPose(_, m) => Self::CameraPose(h, m),
            Self::Broadcast(_, m) => Self::Broadcast(h, m),
            Self::WheelCommand(_, m) => Self::WheelCommand(h, m),
            Self::WheelState(_, m) => Self::WheelState(h, m),
            Self::RunControl(_, m) => Self::RunControl(h, m),
        }
    }

    /// Its kind.
    pub fn kind(&self) -> Kind {
        match self {
            Self::CameraPose(..) => Kind::CameraPose,
            Self::Broadcast(..) => Kind::Broadcast,
            Self::WheelCommand(..) => Kind::WheelCommand,
            Self::WheelState(..) => Kind::WheelState,
            Self::RunControl(..) => Kind::RunControl,
        }
    }

    /// The sender's time in it (s of run time): exposure for a pose, stamp otherwise.
    pub fn time(&self) -> f64 {
        match self {
            Self::CameraPose(_, p) => p.exposed_at,
            Self::Broadcast(_, b) => b.stamp,
            Self::WheelCommand(_, c) => c.stamp,
            Self::WheelState(_, s) => s.stamp,
            Self::RunControl(_, r) => r.at,
        }
    }
}
