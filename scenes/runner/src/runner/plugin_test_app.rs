//! What the plugins' headless `App` tests share: a shipped scene and an app on the fixed step.

use super::clock::ClockPlugin;
use super::robot::{BaseCommand, CameraInbox, Controller, RobotIndex, TrueState};
use super::run_scene::RunScene;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use omni_scene::{Scene, SceneOverride};
use omni_twin::PlanarState;
use std::path::Path;
use std::sync::Arc;

/// A scene of `scenes/thesis` by its stem, with `faults` (inline tables) added.
pub fn thesis_scene(stem: &str, faults: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../thesis")
        .join(format!("{stem}.toml"));
    let overrides: Vec<SceneOverride> = faults
        .iter()
        .map(|f| SceneOverride::fault(f).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    Scene::load_with(&path, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// Bevy's minimal plugins, the clock of `scene` and the scene as [`RunScene`], primed so
/// that the next [`steps`] call advances the clock at once.
pub fn app_for(scene: &Scene) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(RunScene(Arc::new(scene.clone())))
        .add_plugins(ClockPlugin {
            step: scene.step,
            steps: scene.steps(),
        });
    // As in a run: one update may advance many steps (bevy caps it at 0.25 s otherwise).
    app.world_mut()
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(std::time::Duration::from_secs(3600));
    // Bevy's first update only starts its clock.
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
    app.update();
    app
}

/// Runs `n` world steps.
pub fn steps(app: &mut App, n: u32) {
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(n));
    app.update();
}

/// Spawns robot `i` of `scene` at `state` with its controller (every `every` steps from
/// step 0) and empty inbox and command.
pub fn spawn_robot(app: &mut App, scene: &Scene, i: usize, state: PlanarState, every: u64) -> Entity {
    let pose = omni_controllers::Pose2::new(state.x, state.y, state.psi);
    let mut scene = scene.clone();
    scene.robots[i].pose = pose;
    let robot = super::controlled_robot(&scene, i).expect("a shipped scene's controller");
    app.world_mut()
        .spawn((
            RobotIndex(i),
            TrueState(state),
            Controller {
                robot,
                every,
                phase: 0,
                last: None,
            },
            CameraInbox::default(),
            BaseCommand::default(),
        ))
        .id()
}

/// A state at rest at `(x, y)` (m) with heading `psi` (rad).
pub fn at(x: f64, y: f64, psi: f64) -> PlanarState {
    PlanarState {
        x,
        y,
        psi,
        ..Default::default()
    }
}
