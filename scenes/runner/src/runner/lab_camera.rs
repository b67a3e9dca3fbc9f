//! The `full` fidelity's overhead camera: exposes the true scene at its own rate and
//! phase, degrades the frame, drops or delays it, and hands arrived frames to the lab PC.

use super::clock::{SimClock, SimSet};
use super::fault_injector::FaultInjector;
use super::lab_network::LabPcSet;
use super::robot::{RobotIndex, TrueState};
use super::run_scene::RunScene;
use bevy::prelude::*;
use omni_scene::Scene;
use omni_scene::camera_view::frame_scene;
use omni_twin::PlanarState;
use omni_twin::camera_stream::{CameraStream, CapturedFrame, Exposure};
use std::sync::Arc;

/// The camera and its schedule.
#[derive(Resource)]
pub struct LabCamera {
    stream: CameraStream,
    scene: Arc<Scene>,
    rate: f64,
    phase: f64,
    /// Frames exposed so far (dropped ones included).
    pub exposed: u64,
    /// Frames dropped.
    pub dropped: u64,
    /// Wall time spent rendering and degrading (s), for performance reports only.
    pub wall_s: f64,
    /// The lab PC outside the twin (`omnitwin lab`) tracks a camera of its own: this one
    /// exposes nothing.
    pub outside: bool,
}

impl LabCamera {
    /// The camera of `scene` (its `[camera]` section), seeded by the scene's seed.
    pub fn new(scene: Arc<Scene>) -> Self {
        let c = &scene.camera;
        Self {
            stream: CameraStream::new(c.calibration.clone(), c.degradations.clone(), scene.seed),
            rate: c.rate,
            phase: c.phase,
            exposed: 0,
            dropped: 0,
            wall_s: 0.0,
            outside: false,
            scene,
        }
    }

    /// Whether a frame is due in the world step starting at `clock`'s tick: frame k is
    /// exposed at `phase + k / rate`, at the first world step at or after that time.
    fn due(&self, clock: &SimClock) -> bool {
        let next = self.phase + self.exposed as f64 / self.rate;
        next < clock.time() + clock.step - 1e-9
    }
}

/// Frames that reached the lab PC in this step.
#[derive(Resource, Default)]
pub struct ArrivedFrames(pub Vec<CapturedFrame>);

fn expose(
    clock: Res<SimClock>,
    mut faults: Option<ResMut<FaultInjector>>,
    mut camera: ResMut<LabCamera>,
    mut arrived: ResMut<ArrivedFrames>,
    robots: Query<(&RobotIndex, &TrueState, Has<super::robot::Removed>)>,
) {
    if camera.outside {
        return;
    }
    let started = std::time::Instant::now();
    if camera.due(&clock) && faults.as_mut().is_some_and(|f| f.frame_lost()) {
        camera.stream.lose_next();
        camera.exposed += 1;
        camera.dropped += 1;
    } else if camera.due(&clock) {
        let light = faults.as_ref().map_or(1.0, |f| f.light(clock.time()));
        let mut states: Vec<(usize, PlanarState, bool)> = robots.iter().map(|(i, s, r)| (i.0, s.0, r)).collect();
        states.sort_by_key(|s| s.0);
        let gone: Vec<usize> = states.iter().filter(|s| s.2).map(|s| s.0).collect();
        let states: Vec<PlanarState> = states.into_iter().map(|s| s.1).collect();
        let mut view = frame_scene(&camera.scene, &states);
        view.robots.retain(|m| !gone.contains(&m.robot));
        camera.exposed += 1;
        let t = clock.time();
        if camera.stream.expose_lit(t, &view, light) == Exposure::Dropped {
            camera.dropped += 1;
        }
    }
    camera.wall_s += started.elapsed().as_secs_f64();
    arrived.0.clear();
    while let Some(f) = camera.stream.deliver(clock.time()) {
        arrived.0.push(f);
    }
}

/// Installs [`LabCamera`] for the [`RunScene`] (its camera section and what the camera
/// sees) and exposes frames in [`SimSet::Sense`].
pub struct LabCameraPlugin;

impl Plugin for LabCameraPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(LabCamera::new(RunScene::of(app)))
            .init_resource::<ArrivedFrames>()
            .configure_sets(
                FixedUpdate,
                (LabPcSet::Expose, LabPcSet::Track, LabPcSet::Deliver)
                    .chain()
                    .in_set(SimSet::Sense),
            )
            .add_systems(FixedUpdate, expose.in_set(LabPcSet::Expose));
    }
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, steps, thesis_scene};
    use super::super::robot::Removed;
    use super::*;

    /// Steps `n` world steps one at a time and gathers every frame that arrives.
    fn run(app: &mut App, n: u32) -> Vec<CapturedFrame> {
        let mut got = Vec::new();
        for _ in 0..n {
            steps(app, 1);
            got.append(&mut app.world_mut().resource_mut::<ArrivedFrames>().0);
        }
        got
    }

    #[test]
    fn frames_are_exposed_at_the_camera_rate_and_show_the_robots_where_they_are() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        assert_eq!(scene.camera.rate, 4.0);
        let mut app = app_for(&scene);
        app.add_plugins(LabCameraPlugin);
        let robots: Vec<Entity> = scene
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                app.world_mut()
                    .spawn((RobotIndex(i), TrueState(at(r.pose.x, r.pose.y, r.pose.psi))))
                    .id()
            })
            .collect();
        let arrived = run(&mut app, 100); // 1 s: frames at phase + k / 4 Hz
        let camera = app.world().resource::<LabCamera>();
        assert_eq!(camera.exposed, 4);
        assert!(!arrived.is_empty() && arrived.len() as u64 <= camera.exposed - camera.dropped);
        let latency = scene.camera.degradations.latency;
        for shot in &arrived {
            assert!((shot.delivered_at - shot.exposed_at - latency).abs() < 1e-12);
            let f = &shot.frame;
            assert_eq!([f.width, f.height], scene.camera.calibration.image_size);
            assert_eq!(f.robots.len(), 4);
            for m in &f.robots {
                let p = scene.robots[m.index].pose;
                assert!((m.world[0] - p.x).abs() < 1e-12 && (m.world[1] - p.y).abs() < 1e-12);
            }
        }
        // A robot lifted off the floor leaves the camera's view.
        app.world_mut().entity_mut(robots[2]).insert(Removed);
        let later = run(&mut app, 100);
        let last = later.last().expect("frames in the second second");
        assert_eq!(last.frame.robots.iter().map(|m| m.index).collect::<Vec<_>>(), [0, 1, 3]);
        assert_eq!(app.world().resource::<LabCamera>().exposed, 8);
    }
}
