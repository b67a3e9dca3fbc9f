//! Wire messages between robots: each broadcasts its estimate; the leader adds the mission.

use crate::geometry::Vec2;
use crate::mission::MissionState;
use serde::{Deserialize, Serialize};

/// What the leader shares with the group every tick (thesis 5.7, 6.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionBroadcast {
    /// The mission state the leader is in.
    pub state: MissionState,
    /// Index of the formation shape in use.
    pub formation: usize,
    /// The mission velocity `v(t)` (m/s, world frame).
    pub velocity: [f64; 2],
}

/// One robot's broadcast: its estimated position and commanded velocity at `stamp`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentMessage {
    /// Sender (0-based robot index).
    pub robot: usize,
    /// Sender's time when the estimate was made (s).
    pub stamp: f64,
    /// Estimated position (m, world).
    pub position: [f64; 2],
    /// Commanded world velocity until its next tick (m/s), for the receiver to extrapolate.
    pub velocity: [f64; 2],
    /// Present when the sender is the leader.
    pub mission: Option<MissionBroadcast>,
}

impl AgentMessage {
    /// The sender's position extrapolated to time `t` (s) with its commanded velocity.
    pub fn position_at(&self, t: f64) -> Vec2 {
        Vec2::from(self.position) + Vec2::from(self.velocity) * (t - self.stamp).max(0.0)
    }
}
