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

/// A broadcast is extrapolated for at most this long (s). The sender's command holds only
/// until its next tick, so after a few missed ticks its velocity says nothing more; a
/// robot that fell silent (removed, broken, cut off) stays where it was last expected
/// instead of drifting on in the others' view.
pub const EXTRAPOLATION_LIMIT: f64 = 1.0;

impl AgentMessage {
    /// The sender's position extrapolated to time `t` (s) with its commanded velocity, for
    /// at most [`EXTRAPOLATION_LIMIT`] after the stamp.
    pub fn position_at(&self, t: f64) -> Vec2 {
        let age = (t - self.stamp).clamp(0.0, EXTRAPOLATION_LIMIT);
        Vec2::from(self.position) + Vec2::from(self.velocity) * age
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_silent_robots_last_broadcast_does_not_drift_forever() {
        let m = AgentMessage {
            robot: 2,
            stamp: 10.0,
            position: [1.0, 2.0],
            velocity: [0.1, -0.05],
            mission: None,
        };
        assert_eq!(m.position_at(9.0), Vec2::new(1.0, 2.0));
        assert!((m.position_at(10.5) - Vec2::new(1.05, 1.975)).norm() < 1e-12);
        let held = Vec2::new(1.0 + 0.1 * EXTRAPOLATION_LIMIT, 2.0 - 0.05 * EXTRAPOLATION_LIMIT);
        assert!((m.position_at(10.0 + EXTRAPOLATION_LIMIT) - held).norm() < 1e-12);
        assert_eq!(m.position_at(1000.0), m.position_at(10.0 + EXTRAPOLATION_LIMIT));
    }
}
