//! What the overhead camera sees of a scene at one moment: robots' markers and discs.

use crate::scene::Scene;
use omni_twin::PlanarState;
use omni_twin::frame_renderer::{DiscMarker, FrameScene, RobotMarkers};

/// Height of obstacle tops (m): the scene gives obstacles no height yet.
pub const OBSTACLE_HEIGHT: f64 = 0.1;

/// Radius of a target's disc on the floor (m).
pub const TARGET_RADIUS: f64 = 0.05;

/// The camera's view of `scene` with robots at `states` (robot order).
pub fn frame_scene(scene: &Scene, states: &[PlanarState]) -> FrameScene {
    let p = &scene.profile.physical;
    let robots = states
        .iter()
        .enumerate()
        .map(|(i, s)| RobotMarkers {
            robot: i,
            pose: [s.x, s.y, s.psi],
            height: p.chassis.height,
            colour: scene.robots[i].colour.camera_rgb(),
            centre_size: p.markers.centre_size,
            heading_offset: p.markers.heading_offset,
            heading_diameter: p.markers.heading_diameter,
            heading_colour: crate::scene::Colour::Yellow.camera_rgb(),
            velocity: [s.vx, s.vy, s.r],
        })
        .collect();
    let mut discs: Vec<DiscMarker> = scene
        .obstacles
        .iter()
        .map(|o| DiscMarker {
            centre: [o.position.x, o.position.y],
            radius: o.radius,
            height: OBSTACLE_HEIGHT,
            colour: o.colour.camera_rgb(),
        })
        .collect();
    if let Some(t) = &scene.target {
        discs.push(DiscMarker {
            centre: [t.position.x, t.position.y],
            radius: TARGET_RADIUS,
            height: 0.0,
            colour: t.colour.camera_rgb(),
        });
    }
    FrameScene { robots, discs }
}
