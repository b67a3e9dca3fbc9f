//! The scene a run plays: one shared, read-only resource that every plugin reads.

use bevy::prelude::*;
use omni_scene::Scene;
use std::sync::Arc;

/// The validated scene of the run (shared, never copied per plugin). Insert it before
/// adding a plugin that reads it ([`super::FullFidelityPlugin`], the camera, the faults).
#[derive(Resource, Clone, Debug)]
pub struct RunScene(pub Arc<Scene>);

impl RunScene {
    /// The scene installed in `app`.
    ///
    /// # Panics
    /// When no [`RunScene`] was inserted: a plugin was added out of order (a programming
    /// error, not a user's).
    pub fn of(app: &App) -> Arc<Scene> {
        app.world()
            .get_resource::<RunScene>()
            .expect("insert RunScene before adding the plugins that read the scene")
            .0
            .clone()
    }
}
