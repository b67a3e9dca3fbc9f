//! The `full` fidelity's overhead camera: exposes the true scene at its own rate and
//! phase, degrades the frame, drops or delays it, and hands arrived frames to the lab PC.

use super::clock::{SimClock, SimSet};
use super::fault_injector::FaultInjector;
use super::lab_network::LabPcSet;
use super::robot::{RobotIndex, TrueState};
use bevy::prelude::*;
use omni_scene::Scene;
use omni_scene::camera_view::frame_scene;
use omni_twin::PlanarState;
use omni_twin::camera_stream::{CameraStream, CapturedFrame, Exposure};

/// The camera and its schedule.
#[derive(Resource)]
pub struct LabCamera {
    stream: CameraStream,
    scene: Scene,
    rate: f64,
    phase: f64,
    /// Frames exposed so far (dropped ones included).
    pub exposed: u64,
    /// Frames dropped.
    pub dropped: u64,
    /// Wall time spent rendering and degrading (s), for performance reports only.
    pub wall_s: f64,
}

impl LabCamera {
    /// The camera of `scene` (its `[camera]` section), seeded by the scene's seed.
    pub fn new(scene: &Scene) -> Self {
        let c = &scene.camera;
        Self {
            stream: CameraStream::new(c.calibration.clone(), c.degradations.clone(), scene.seed),
            scene: scene.clone(),
            rate: c.rate,
            phase: c.phase,
            exposed: 0,
            dropped: 0,
            wall_s: 0.0,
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

/// Installs [`LabCamera`] for the scene and exposes frames in [`SimSet::Sense`].
pub struct LabCameraPlugin {
    /// The scene (its camera section and what the camera sees).
    pub scene: Scene,
}

impl Plugin for LabCameraPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(LabCamera::new(&self.scene))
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
