//! What a robot process reports at its end (printed as JSON), and how its run ended.

use omni_protocol::DropCounts;
use serde::Serialize;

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
    /// SIGINT, SIGTERM or SIGHUP: the wheels stopped and the log closed first.
    Signal,
    /// A run in lockstep whose world sent no step for the start wait: it is gone.
    WorldSilent,
}

/// What a robot process reports at its end.
#[derive(Clone, Debug, Serialize)]
pub struct RobotReport {
    /// Robot index (from 0).
    pub robot: usize,
    /// How the run ended.
    pub ending: Ending,
    /// The signal that ended it (`SIGTERM`, ...), when one did.
    pub signal: Option<String>,
    /// Episodes run: each of the lab's resets ends one, and the next start begins the next.
    pub episodes: u32,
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
    /// Packets that arrived while it waited for a start (only a start is acted on then).
    pub before_start: u64,
}

impl RobotReport {
    /// The report of robot `robot` before its run.
    pub fn new(robot: usize) -> Self {
        Self {
            robot,
            ending: Ending::NeverStarted,
            signal: None,
            episodes: 0,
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
        }
    }
}

/// The name of signal `sig` among those a robot process stops on.
pub fn signal_name(sig: i32) -> String {
    match sig {
        1 => "SIGHUP".into(),
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}
