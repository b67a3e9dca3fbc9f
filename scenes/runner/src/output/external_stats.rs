//! What the twin saw of the robots whose controllers ran outside it, for `summary.json`.

use serde::Serialize;

/// One external robot's link to the twin.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ExternalRobotStats {
    /// Robot (from 1).
    pub robot: usize,
    /// Wheel commands the twin's body took from it.
    pub commands: u64,
    /// Its broadcasts that the twin relayed into its network model.
    pub broadcasts: u64,
    /// Camera poses sent to it.
    pub poses_sent: u64,
    /// Run time of its first wheel command (s): a robot started late joins here.
    pub first_command_s: Option<f64>,
    /// Run time at which it had been silent for the body timeout and was taken off the
    /// floor as a `robot-removed` fault (s).
    pub removed_s: Option<f64>,
    /// Its wheel commands older than one already taken (overtaken on the way): not
    /// applied, so that the body never goes back to an earlier command.
    pub out_of_order: u64,
    /// Its wheel commands' travel from its tick to the twin (ms): median, p99, p99.5, max.
    /// Its own report's `pose_transit_ms` is the other half of its round trip.
    pub command_transit_ms: [f64; 4],
    /// Its wheel commands refused for speeds no wheel can take (not finite, beyond the
    /// range): the body kept its last good command.
    pub refused: u64,
    /// Wheel commands in its name that answered no step of its (lockstep: another tick's
    /// stamp): dropped.
    pub unasked: u64,
}

/// What ended a run of the twin as the lab's world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ending {
    /// It ran its duration.
    #[default]
    End,
    /// The lab's stop (an operator's run control).
    Stop,
    /// The lab's reset: the world starts the scene anew as the next episode.
    Reset,
    /// A robot outside failed the run (lockstep: it exited, or gave no answer in time);
    /// the logs hold the run up to then.
    Failed,
}

/// The external robots, the packets that came from outside, and the twin's pacing.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ExternalStats {
    /// The twin's socket (the bodies' and the relay's address; in lockstep the one asked
    /// for, so that two runs' summaries are alike).
    pub listen: String,
    /// Whether the world ran in lockstep with the robots outside (simulated time, each
    /// tick waiting for their answers) rather than on the wall clock.
    pub lockstep: bool,
    /// The episode (from 1): each reset starts the next.
    pub episode: u32,
    /// What ended it.
    pub ended_by: Ending,
    /// Wall time the world waited for the lab's start before its run time 0 (s; 0 unless
    /// held).
    pub held_s: f64,
    /// Run control packets from the lab (an operator) that the world acted on.
    pub run_control: u64,
    /// Poses from a lab PC outside the twin that the world passed into its network model
    /// (0 when the twin's own camera and lab PC run).
    pub lab_pc_poses: u64,
    /// Each external robot, in robot order.
    pub robots: Vec<ExternalRobotStats>,
    /// Packets that arrived at the twin, by what its inbox made of them.
    pub packets: omni_protocol::DropCounts,
    /// Accepted packets that no external robot may send (a wheel command or broadcast in
    /// the name of a robot the twin plays itself, or of a removed one): ignored.
    pub ignored: u64,
    /// How late the twin's steps began against the wall-clock schedule (ms): median, p99,
    /// max.
    pub step_lateness_ms: [f64; 3],
    /// A wheel command's travel from its robot's tick to the twin (ms, the robot's stamp
    /// against the twin's clock, both counted from the start packet): median, p99,
    /// p99.5, max. With the robots' `pose_transit_ms` it bounds the round trip.
    pub command_transit_ms: [f64; 4],
}
