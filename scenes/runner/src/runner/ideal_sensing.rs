//! Ideal sensing: each robot receives its true pose at the moment it ticks.

use super::clock::{SimClock, SimSet};
use super::robot::{CameraInbox, ControlSchedule, Controller, ReceivedPose, TrueState};
use bevy::prelude::*;
use omni_controllers::Pose2;

fn sense(
    clock: Res<SimClock>,
    schedule: Option<Res<ControlSchedule>>,
    mut robots: Query<(&TrueState, &Controller, &mut CameraInbox)>,
) {
    if schedule.as_ref().is_some_and(|s| !s.any_due(clock.tick)) {
        return;
    }
    // One period and phase for all (kinematic and dynamic scenes): no controller is asked.
    let all = schedule.as_ref().is_some_and(|s| s.all_due(clock.tick));
    for (truth, controller, mut inbox) in &mut robots {
        if all || controller.due(clock.tick) {
            inbox.0 = Some(ReceivedPose {
                pose: Pose2::new(truth.0.x, truth.0.y, truth.0.psi),
                exposed_at: clock.time(),
            });
        }
    }
}

/// The camera of the `kinematic` and `dynamic` levels: perfect and instantaneous.
pub struct IdealSensingPlugin;

impl Plugin for IdealSensingPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, sense.in_set(SimSet::Sense));
    }
}
