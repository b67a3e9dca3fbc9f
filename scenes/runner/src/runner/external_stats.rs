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
    /// Its wheel commands' travel from its tick to the twin (ms): median, p99, p99.5, max.
    /// Its own report's `pose_transit_ms` is the other half of its round trip.
    pub command_transit_ms: [f64; 4],
}

/// The external robots, the packets that came from outside, and the twin's pacing.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ExternalStats {
    /// The twin's socket (the bodies' and the relay's address).
    pub listen: String,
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

/// The [`ExternalStats`] of a run, inserted for its summary, with the mission states an
/// external leader broadcast (entered at, s), which the summary takes instead of the
/// twin's idle copy of its agent.
#[derive(bevy::prelude::Resource, Clone, Debug, Default)]
pub struct ExternalReport(
    pub ExternalStats,
    pub Vec<(omni_controllers::mission::MissionState, f64)>,
);
