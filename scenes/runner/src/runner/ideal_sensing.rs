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

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, spawn_robot, steps, thesis_scene};
    use super::*;

    #[test]
    fn a_robot_receives_its_true_pose_only_when_its_controller_ticks() {
        let scene = thesis_scene("4.6.1-ring-square", &[]);
        let mut app = app_for(&scene);
        app.add_plugins(IdealSensingPlugin);
        let robot = spawn_robot(&mut app, &scene, 0, at(1.0, 2.0, 0.5), 2);
        let take = |app: &mut App| app.world_mut().get_mut::<CameraInbox>(robot).unwrap().0.take();
        steps(&mut app, 1);
        let first = take(&mut app).expect("a pose at tick 0");
        assert_eq!((first.pose, first.exposed_at), (Pose2::new(1.0, 2.0, 0.5), 0.0));
        steps(&mut app, 1);
        assert_eq!(take(&mut app), None, "tick 1: the controller does not tick");
        app.world_mut().get_mut::<TrueState>(robot).unwrap().0 = at(-1.0, 0.25, -3.0);
        steps(&mut app, 1);
        let third = take(&mut app).expect("a pose at tick 2");
        assert_eq!(third.pose, Pose2::new(-1.0, 0.25, -3.0));
        assert!((third.exposed_at - 2.0 * scene.step).abs() < 1e-15);
    }
}
